#include "render/playback.h"

#include <algorithm>
#include <cmath>

namespace t2m::render {

PlaybackClock::PlaybackClock(int num_frames, float fps)
    : num_frames_(std::max(num_frames, 1)), fps_(fps > 0.0f ? fps : 20.0f) {}

void PlaybackClock::advance(double seconds) {
  if (!playing_ || seconds <= 0.0) return;
  const float last = static_cast<float>(num_frames_ - 1);
  if (last <= 0.0f) return;
  double p = position_ + seconds * fps_ * speed_;
  if (p > last) {
    if (loop_) {
      // The clip's period includes the step from the last frame back to the first.
      p = std::fmod(p, static_cast<double>(num_frames_));
      if (p > last) p = last;  // between last and first: hold the last frame until the wrap
    } else {
      p = last;
      playing_ = false;
    }
  }
  position_ = static_cast<float>(p);
}

void PlaybackClock::toggle() {
  if (!playing_ && !loop_ && frame() >= num_frames_ - 1) position_ = 0.0f;
  playing_ = !playing_;
}

void PlaybackClock::step(int frames) {
  playing_ = false;
  int f = frame() + frames;
  if (loop_) {
    f %= num_frames_;
    if (f < 0) f += num_frames_;
  } else {
    f = std::clamp(f, 0, num_frames_ - 1);
  }
  position_ = static_cast<float>(f);
}

void PlaybackClock::seek(float frame) {
  position_ = std::clamp(frame, 0.0f, static_cast<float>(num_frames_ - 1));
}

void PlaybackClock::set_speed(float speed) { speed_ = std::clamp(speed, kMinSpeed, kMaxSpeed); }

void PlaybackClock::set_num_frames(int num_frames) {
  num_frames_ = std::max(num_frames, 1);
  seek(position_);
}

int PlaybackClock::frame() const {
  return std::clamp(static_cast<int>(std::floor(position_ + 1e-4f)), 0, num_frames_ - 1);
}

}  // namespace t2m::render
