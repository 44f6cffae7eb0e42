// The HumanML3D motion representation (docs/official_t2m.md §6), number-for-number with the official
// scripts/motion_process.py: joints -> features (process_file), features -> joints (recover_from_ric,
// recover_from_rot), foot contacts, and left/right mirroring of joints and of features.
//
// Jobs in the ozz-animation style: fill the plain input fields, then run(). run() calls validate(),
// which throws t2m::Error naming the source (when given), the field and the problem; run() never
// returns NaN for finite input. Everything is float32 like the official data.
#pragma once

#include <string>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include "skeleton/motion.h"
#include "skeleton/skeleton_def.h"

namespace t2m {

// features (F, D) -> joints (F, J, 3): the official recover_from_ric, the inverse used everywhere.
// Only the root velocities, root height and RIC positions are read.
struct RecoverFromRicJob {
  const FeatureMotion* features = nullptr;
  const SkeletonDef* skeleton = nullptr;  // null: chosen from the feature width (263 t2m, 251 kit)
  std::string source;                     // file name for error messages (optional)

  void validate() const;
  JointMotion run() const;
  void run(JointMotion& out) const;  // same, reusing out's storage
};

// features (F, D) -> joints (F, J, 3) by forward kinematics of the 6D rotations (official
// recover_from_rot): root from the velocities, bones of `offsets`.
struct RecoverFromRotJob {
  const FeatureMotion* features = nullptr;
  const SkeletonDef* skeleton = nullptr;            // null: from the feature width
  const std::vector<glm::vec3>* offsets = nullptr;  // null: skeleton->target_offsets
  std::string source;

  void validate() const;
  JointMotion run() const;
  void run(JointMotion& out) const;  // same, reusing out's storage
};

// Scratch buffers of ProcessFileJob. Give each thread one and pass it to repeated runs so that
// converting many clips does not reallocate (and re-fault) the buffers every time.
struct ProcessFileWorkspace {
  std::vector<glm::quat> rotations;
  std::vector<glm::vec3> roots;
  JointMotion positions;
  std::vector<float> contacts;
};

// joints (F, J, 3) -> features (F-1, D): the whole official process_file(positions, feet_thre) —
// uniform skeleton (IK, then FK on the target offsets with the root scaled by the lower-leg ratio),
// floor, XZ origin, face +Z, foot contacts, smoothed-forward IK to 6D, root velocities, RIC
// positions, local velocities. The official quirks are kept (identity root at frame 0, the IK
// face-joint order, velocities rotated by r_rot[t+1] vs r_rot[t]), so the output matches
// HumanML3D's new_joint_vecs.
struct ProcessFileJob {
  const JointMotion* joints = nullptr;
  const SkeletonDef* skeleton = nullptr;                   // null: from the joint count (22 t2m, 21 kit)
  const std::vector<glm::vec3>* target_offsets = nullptr;  // null: skeleton->target_offsets
  double feet_threshold = -1.0;  // squared displacement per frame; < 0: the skeleton's (t2m 0.002, kit 0.05)
  JointMotion* global_positions = nullptr;  // optional output: the official global_positions (F frames)
  ProcessFileWorkspace* workspace = nullptr;  // optional scratch, reused across runs
  std::string source;

  void validate() const;
  FeatureMotion run() const;
  void run(FeatureMotion& out) const;  // same, reusing out's storage
};

// Official foot_detect: for t = 0..F-2, contact[t] = |p[t+1] - p[t]|^2 < threshold for the left
// ankle, left toe, right ankle, right toe (fid_l then fid_r). Output (F-1) x 4, values 0 or 1.
struct FootContactsJob {
  const JointMotion* joints = nullptr;
  const SkeletonDef* skeleton = nullptr;  // null: from the joint count
  double feet_threshold = -1.0;           // < 0: the skeleton's
  std::string source;

  void validate() const;
  std::vector<float> run() const;
};

// Left/right mirror of joint positions: x -> -x and every joint swapped with SkeletonDef::mirror
// (the official 'M' files). Exact and an involution.
struct MirrorJointsJob {
  const JointMotion* joints = nullptr;
  const SkeletonDef* skeleton = nullptr;  // null: from the joint count
  std::string source;

  void validate() const;
  JointMotion run() const;
};

// The same mirror applied to features directly, group by group: rot vel -> -rot vel, lin vel
// (x, z) -> (-x, z), root y kept, RIC and local velocities of joint j -> (-x, y, z) of mirror(j),
// 6D rotation of joint j -> M R M of mirror(j) (columns (c0x, -c0y, -c0z), (-c1x, c1y, c1z)),
// contacts (l_ankle, l_toe, r_ankle, r_toe) -> (r_ankle, r_toe, l_ankle, l_toe).
// Equals process_file(mirrored joints) whenever the uniform-skeleton step is itself mirror
// symmetric (left and right bone lengths equal in the source and in the target).
struct MirrorFeaturesJob {
  const FeatureMotion* features = nullptr;
  const SkeletonDef* skeleton = nullptr;  // null: from the feature width
  std::string source;

  void validate() const;
  FeatureMotion run() const;
};

}  // namespace t2m
