// The viewer's playback clock: motion time runs at the motion's rate (20 fps for HumanML3D) times
// the speed, whatever the display's refresh rate; play/pause, frame steps, scrubbing and looping.
// Pure logic, unit-tested without a window.
#pragma once

namespace t2m::render {

class PlaybackClock {
 public:
  static constexpr float kMinSpeed = 0.25f;
  static constexpr float kMaxSpeed = 2.0f;

  explicit PlaybackClock(int num_frames = 1, float fps = 20.0f);

  // Advances by `seconds` of wall time when playing. At the end: wraps when looping, else stops on
  // the last frame and pauses.
  void advance(double seconds);
  void play() { playing_ = true; }
  void pause() { playing_ = false; }
  void toggle();            // play/pause; playing again from the end of a non-looping clip restarts it
  void step(int frames);    // pauses and moves by whole frames (clamped, or wrapped when looping)
  void seek(float frame);   // scrubbing: clamped to [0, last]
  void set_speed(float speed);  // clamped to [kMinSpeed, kMaxSpeed]
  void set_loop(bool loop) { loop_ = loop; }
  void set_num_frames(int num_frames);  // keeps the position when it still fits

  bool playing() const { return playing_; }
  bool loop() const { return loop_; }
  float speed() const { return speed_; }
  float fps() const { return fps_; }
  int num_frames() const { return num_frames_; }
  float position() const { return position_; }  // fractional frame, for interpolated drawing
  int frame() const;                             // the frame shown (rounded down)
  float seconds() const { return position_ / fps_; }
  float duration() const { return static_cast<float>(num_frames_ - 1) / fps_; }

 private:
  int num_frames_;
  float fps_;
  float position_ = 0.0f;
  float speed_ = 1.0f;
  bool playing_ = true;
  bool loop_ = true;
};

}  // namespace t2m::render
