// render/playback: the viewer's clock. Motion time runs at the motion's fps times the speed whatever
// the display rate; stepping, scrubbing, looping and the speed range.
#include "render/playback.h"

#include <gtest/gtest.h>

using t2m::render::PlaybackClock;

TEST(PlaybackClock, DegenerateInputsAreClamped) {
  PlaybackClock none(0, 0.0f);  // no frames, no rate: one frame at 20 fps
  EXPECT_EQ(none.num_frames(), 1);
  EXPECT_FLOAT_EQ(none.fps(), 20.0f);
  none.advance(10.0);
  EXPECT_EQ(none.frame(), 0);
  PlaybackClock c(100);
  c.advance(-1.0);
  EXPECT_EQ(c.frame(), 0);
  c.set_speed(0.0f);
  EXPECT_FLOAT_EQ(c.speed(), 0.25f);
  c.set_speed(10.0f);
  EXPECT_FLOAT_EQ(c.speed(), 2.0f);
  c.seek(-5.0f);
  EXPECT_EQ(c.frame(), 0);
  c.seek(1e6f);
  EXPECT_EQ(c.frame(), 99);
}

TEST(PlaybackClock, MotionTimeIsIndependentOfTheDisplayRate) {
  // One second of wall time is 20 motion frames, whether drawn at 144, 60 or 7 Hz.
  for (int hz : {144, 60, 7}) {
    PlaybackClock c(200, 20.0f);
    for (int i = 0; i < hz; ++i) c.advance(1.0 / hz);
    EXPECT_NEAR(c.position(), 20.0f, 1e-3f) << hz << " Hz";
    EXPECT_NEAR(c.seconds(), 1.0f, 1e-4f);
  }
  for (float speed : {0.25f, 0.5f, 2.0f}) {
    PlaybackClock c(200, 20.0f);
    c.set_speed(speed);
    c.advance(2.0);
    EXPECT_NEAR(c.position(), 40.0f * speed, 1e-3f);
  }
  PlaybackClock kit(100, 12.5f);
  kit.advance(2.0);
  EXPECT_NEAR(kit.position(), 25.0f, 1e-3f);
}

TEST(PlaybackClock, LoopsOrStopsAtTheEnd) {
  PlaybackClock c(10, 20.0f);  // frames 0..9, a period of 10 frames when looping
  c.advance(0.6);              // 12 frames
  EXPECT_TRUE(c.playing());
  EXPECT_EQ(c.frame(), 2);
  c.set_loop(false);
  c.seek(0.0f);
  c.advance(0.6);
  EXPECT_EQ(c.frame(), 9);
  EXPECT_FALSE(c.playing());
  c.toggle();  // playing again from the end restarts
  EXPECT_TRUE(c.playing());
  EXPECT_EQ(c.frame(), 0);
  EXPECT_NEAR(c.duration(), 0.45f, 1e-6f);
}

TEST(PlaybackClock, StepsPauseAndWrapOrClamp) {
  PlaybackClock c(10);
  c.step(1);
  EXPECT_FALSE(c.playing());
  EXPECT_EQ(c.frame(), 1);
  c.step(-3);  // looping: wraps to the end
  EXPECT_EQ(c.frame(), 8);
  c.set_loop(false);
  c.step(5);
  EXPECT_EQ(c.frame(), 9);
  c.step(-20);
  EXPECT_EQ(c.frame(), 0);
  c.toggle();
  EXPECT_TRUE(c.playing());
  c.toggle();
  EXPECT_FALSE(c.playing());
  c.advance(1.0);  // paused: time stands still
  EXPECT_EQ(c.frame(), 0);
}

TEST(PlaybackClock, ScrubbingAndResizing) {
  PlaybackClock c(50);
  c.seek(12.5f);
  EXPECT_FLOAT_EQ(c.position(), 12.5f);
  EXPECT_EQ(c.frame(), 12);
  c.set_num_frames(10);  // a shorter clip: the position is clamped
  EXPECT_EQ(c.frame(), 9);
  c.set_num_frames(100);
  EXPECT_EQ(c.frame(), 9);
}
