// The two skeletons of the official pipeline (paramUtil.py): HumanML3D's 22 SMPL joints and
// KIT-ML's 21 joints, with everything process_file and the viewer need to know about them.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

namespace t2m {

enum class SkeletonKind { T2M, KIT };

struct SkeletonDef {
  SkeletonKind kind;
  std::string name;                        // "t2m" or "kit"
  int num_joints;
  std::vector<std::string> joint_names;
  std::vector<int> parents;                // -1 for the root
  std::vector<std::vector<int>> chains;    // kinematic chains, each from its start joint outwards
  std::vector<glm::vec3> raw_offsets;      // unit bone directions in the rest pose
  std::vector<glm::vec3> target_offsets;   // bone offsets of the "uniform skeleton" target (metres for t2m)
  std::vector<int> mirror;                 // joint -> its left/right counterpart (itself on the midline)
  int l_idx1, l_idx2;                      // lower-leg joints used for the scale
  std::array<int, 2> fid_r, fid_l;         // right and left foot joints (ankle, toe)
  std::array<int, 4> face_joints;          // r_hip, l_hip, r_shoulder, l_shoulder
  float fps;                               // 20 for t2m, 12.5 for kit
  float feet_threshold;                    // squared velocity threshold for contacts
  float plot_radius;                       // 4 m (t2m) or 1920 mm (kit), as the official plots

  // 4 + 9(J-1) + 3J + 4: 263 for t2m, 251 for kit.
  int feature_dim() const { return 4 + 9 * (num_joints - 1) + 3 * num_joints + 4; }
  // Which chain a joint is drawn with (the chain that contains it as a non-start joint; 0 for the root).
  int chain_of(int joint) const;
};

const SkeletonDef& t2m_skeleton();
const SkeletonDef& kit_skeleton();
const SkeletonDef& skeleton_by_name(const std::string& name);  // throws t2m::Error for unknown names
// Guesses the skeleton from a feature width (263/251) or joint count (22/21); throws otherwise.
const SkeletonDef& skeleton_for_feature_dim(int dim);
const SkeletonDef& skeleton_for_joint_count(int joints);

// Feature layout (docs/official_t2m.md §6.4) as offsets into one feature row.
struct FeatureLayout {
  int root_rot_vel = 0;  // 1
  int root_lin_vel = 1;  // 2 (x, z)
  int root_y = 3;        // 1
  int ric;               // 3 (J-1)
  int rot6d;             // 6 (J-1)
  int local_vel;         // 3 J
  int contacts;          // 4: left ankle, left toe, right ankle, right toe
  int dim;
  explicit FeatureLayout(int num_joints)
      : ric(4), rot6d(4 + 3 * (num_joints - 1)), local_vel(4 + 9 * (num_joints - 1)),
        contacts(4 + 9 * (num_joints - 1) + 3 * num_joints), dim(contacts + 4) {}
};

}  // namespace t2m
