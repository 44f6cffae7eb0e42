// Inverse and forward kinematics exactly as the official HumanML3D Skeleton class
// (common/skeleton.py: inverse_kinematics_np, forward_kinematics_np, get_offsets_joints).
// Rotations are t2m quaternions (w,x,y,z semantics, Hamilton product; see quaternion.h),
// stored frame-major: index f * num_joints + j.
#pragma once

#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include "skeleton/motion.h"
#include "skeleton/skeleton_def.h"

namespace t2m {

// Official inverse_kinematics_np: per-frame local rotations (frames*joints, frame-major; index 0 = root quat,
// frame 0's root quat overwritten with identity), with the face-joint quirk and optional Gaussian smoothing
// (sigma 20, mode 'nearest', truncate 4.0) of the forward direction.
std::vector<glm::quat> inverse_kinematics(const JointMotion& joints, const SkeletonDef& skel, bool smooth_forward);

// Official forward_kinematics_np / get_offsets: positions from local rotations, root positions and bone offsets
// (for every chain R starts at the root quat).
JointMotion forward_kinematics(const std::vector<glm::quat>& local_rotations, const std::vector<glm::vec3>& root_positions,
                               const std::vector<glm::vec3>& offsets, const SkeletonDef& skel, float fps);

// The same two, writing into caller-owned storage (resized), so repeated calls need not allocate.
void inverse_kinematics(const JointMotion& joints, const SkeletonDef& skel, bool smooth_forward,
                        std::vector<glm::quat>& out);
void forward_kinematics(const std::vector<glm::quat>& local_rotations, const std::vector<glm::vec3>& root_positions,
                        const std::vector<glm::vec3>& offsets, const SkeletonDef& skel, float fps, JointMotion& out);

// Global rotation of every joint as FK composes them (what a BVH writer needs), same indexing.
std::vector<glm::quat> global_rotations(const std::vector<glm::quat>& local_rotations, const SkeletonDef& skel);

// raw_dir_j * |p_j - p_parent(j)| on one frame.
std::vector<glm::vec3> offsets_from_frame(const JointMotion& joints, int frame, const SkeletonDef& skel);

}  // namespace t2m
