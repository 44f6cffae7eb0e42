// Changing a rig animation's frame rate (engines and editors work at 30 or 60 fps; the model makes
// 20): every node's local rotation is interpolated by slerp and the root's translation linearly
// between the two nearest source frames, so bone lengths stay exact and joints move on arcs.
// The duration is kept: frames are at k / fps for k = 0 .. ceil(duration * fps), the last clamped
// to the source's last frame, so the result begins on the source's first pose, ends on its last,
// and lasts its duration to within one output frame (exactly where duration * fps is whole).
#pragma once

#include <string>

#include "skeleton/rig_animation.h"

namespace t2m {

constexpr double kMaxExportFps = 240.0;

// Throws t2m::Error (field `field`, file `source`) unless 0 < fps <= kMaxExportFps and finite.
void check_export_fps(double fps, const std::string& source, const std::string& field = "--fps");

struct ResampleJob {
  const RigAnimation* rig = nullptr;  // >= 2 frames
  double fps = 0.0;                   // target rate, (0, 240]
  std::string source;                 // file name for error messages (optional)

  void validate() const;              // throws t2m::Error
  RigAnimation run() const;           // the rig itself (a copy) when fps equals rig->fps
};

}  // namespace t2m
