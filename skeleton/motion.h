// The two in-memory forms of a motion that everything passes around.
// Conventions: metres, Y up, right-handed, frame-major storage, float32 like the official data.
#pragma once

#include <cstddef>
#include <vector>

#include <glm/vec3.hpp>

namespace t2m {

// Joint positions, (frames, joints, 3) as in HumanML3D new_joints/*.npy.
struct JointMotion {
  int num_frames = 0;
  int num_joints = 0;
  float fps = 20.0f;
  std::vector<glm::vec3> positions;  // size num_frames * num_joints, frame-major

  JointMotion() = default;
  JointMotion(int frames, int joints, float fps_ = 20.0f)
      : num_frames(frames), num_joints(joints), fps(fps_),
        positions(static_cast<std::size_t>(frames) * joints, glm::vec3(0.0f)) {}
  glm::vec3& at(int frame, int joint) { return positions[static_cast<std::size_t>(frame) * num_joints + joint]; }
  const glm::vec3& at(int frame, int joint) const {
    return positions[static_cast<std::size_t>(frame) * num_joints + joint];
  }
  const glm::vec3* frame(int f) const { return positions.data() + static_cast<std::size_t>(f) * num_joints; }
  glm::vec3* frame(int f) { return positions.data() + static_cast<std::size_t>(f) * num_joints; }
};

// HumanML3D pose features, (frames, dim) as in new_joint_vecs/*.npy (263 for t2m, 251 for kit).
struct FeatureMotion {
  int num_frames = 0;
  int dim = 0;
  float fps = 20.0f;
  std::vector<float> values;  // size num_frames * dim, frame-major

  FeatureMotion() = default;
  FeatureMotion(int frames, int dim_, float fps_ = 20.0f)
      : num_frames(frames), dim(dim_), fps(fps_), values(static_cast<std::size_t>(frames) * dim_, 0.0f) {}
  float* row(int f) { return values.data() + static_cast<std::size_t>(f) * dim; }
  const float* row(int f) const { return values.data() + static_cast<std::size_t>(f) * dim; }
};

}  // namespace t2m
