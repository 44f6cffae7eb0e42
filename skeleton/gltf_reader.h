// Reading a glTF 2.0 motion (.glb, or .gltf with embedded or side-by-side buffers) back as the 22
// t2m joints: the nodes named as t2m_skeleton()'s joints are found by name, the first animation is
// evaluated at a fixed rate (LINEAR: lerp / slerp, STEP, CUBICSPLINE: the key values) and the node
// hierarchy is composed (translation, rotation, scale or matrix) to world positions. So the files
// of gltf_writer.h, and any rig whose joints carry the SMPL names, are motions the project reads.
#pragma once

#include <filesystem>

#include "skeleton/motion.h"

namespace t2m {

// The joints at `fps` (frames at k / fps from the animation's first key to its last, the last
// clamped to it). Throws t2m::Error naming the file for anything unreadable or missing.
JointMotion read_gltf_joints(const std::filesystem::path& path, double fps = 20.0);

// The animation's own key rate: (keys - 1) / (last - first key time) of its longest input.
double gltf_animation_fps(const std::filesystem::path& path);

}  // namespace t2m
