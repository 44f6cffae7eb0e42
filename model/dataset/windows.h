// Cutting a clip into the windows HumanML3D keeps: features have one frame fewer than the joints
// (process_file drops the last frame), and a motion is used only with 40 <= frames < 200; the
// generator pads to 196. A clip whose features would exceed 196 frames (9.8 s at 20 fps) is cut
// into the fewest near-equal windows of at most 196 feature frames; consecutive windows share
// one joint frame, so together they cover every feature frame of the clip exactly once.
#pragma once

#include <vector>

namespace t2m::dataset {

struct WindowConfig {
  int max_feature_frames = 196;
  int min_feature_frames = 40;
};

struct Window {
  int begin = 0;  // joint frames [begin, end); the window's features have end - begin - 1 frames
  int end = 0;
};

// Empty when the clip is too short (fewer than min_feature_frames + 1 joint frames).
std::vector<Window> plan_windows(int num_joint_frames, const WindowConfig& config = {});

}  // namespace t2m::dataset
