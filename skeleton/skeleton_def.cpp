#include "skeleton/skeleton_def.h"

#include <algorithm>

#include "skeleton/error.h"

namespace t2m {
namespace {

std::vector<int> mirror_map(int n, const std::vector<std::pair<int, int>>& pairs) {
  std::vector<int> m(n);
  for (int i = 0; i < n; ++i) m[i] = i;
  for (auto [a, b] : pairs) {
    m[a] = b;
    m[b] = a;
  }
  return m;
}

SkeletonDef make_t2m() {
  SkeletonDef s;
  s.kind = SkeletonKind::T2M;
  s.name = "t2m";
  s.num_joints = 22;
  s.joint_names = {"pelvis",     "left_hip",       "right_hip",      "spine1",     "left_knee",  "right_knee",
                   "spine2",     "left_ankle",     "right_ankle",    "spine3",     "left_foot",  "right_foot",
                   "neck",       "left_collar",    "right_collar",   "head",       "left_shoulder",
                   "right_shoulder", "left_elbow", "right_elbow",    "left_wrist", "right_wrist"};
  s.parents = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19};
  s.chains = {{0, 2, 5, 8, 11}, {0, 1, 4, 7, 10}, {0, 3, 6, 9, 12, 15}, {9, 14, 17, 19, 21}, {9, 13, 16, 18, 20}};
  s.raw_offsets = {{0, 0, 0},  {1, 0, 0},  {-1, 0, 0}, {0, 1, 0},  {0, -1, 0}, {0, -1, 0}, {0, 1, 0}, {0, -1, 0},
                   {0, -1, 0}, {0, 1, 0},  {0, 0, 1},  {0, 0, 1},  {0, 1, 0},  {1, 0, 0},  {-1, 0, 0}, {0, 0, 1},
                   {0, -1, 0}, {0, -1, 0}, {0, -1, 0}, {0, -1, 0}, {0, -1, 0}, {0, -1, 0}};
  // The official target is frame 0 of HumanML3D joints/000021.npy, which is not distributed. These
  // are the bone offsets of new_joints/012314.npy frame 0 (Skeleton.get_offsets_joints), a file that
  // was made with that target: its bone lengths vary by less than 2e-6 m over its 170 frames, so they
  // are the target's lengths. Same values as shared/reference/fixtures/process_file/012314_target_offsets.npy.
  s.target_offsets = {{0.0f, 0.0f, 0.0f},          {0.103073947f, 0.0f, 0.0f},  {-0.109883353f, 0.0f, 0.0f},
                      {0.0f, 0.131568253f, 0.0f},  {0.0f, -0.393623143f, 0.0f}, {0.0f, -0.390188128f, 0.0f},
                      {0.0f, 0.143190265f, 0.0f},  {0.0f, -0.432432979f, 0.0f}, {0.0f, -0.425643325f, 0.0f},
                      {0.0f, 0.057364706f, 0.0f},  {0.0f, 0.0f, 0.143381745f},  {0.0f, 0.0f, 0.149418667f},
                      {0.0f, 0.219359994f, 0.0f},  {0.13748683f, 0.0f, 0.0f},   {-0.143382832f, 0.0f, 0.0f},
                      {0.0f, 0.0f, 0.103039272f},  {0.0f, -0.131613985f, 0.0f}, {0.0f, -0.122984305f, 0.0f},
                      {0.0f, -0.256839842f, 0.0f}, {0.0f, -0.263091862f, 0.0f}, {0.0f, -0.266011864f, 0.0f},
                      {0.0f, -0.269876301f, 0.0f}};
  s.mirror = mirror_map(22, {{1, 2}, {4, 5}, {7, 8}, {10, 11}, {13, 14}, {16, 17}, {18, 19}, {20, 21}});
  s.l_idx1 = 5;
  s.l_idx2 = 8;
  s.fid_r = {8, 11};
  s.fid_l = {7, 10};
  s.face_joints = {2, 1, 17, 16};
  s.fps = 20.0f;
  s.feet_threshold = 0.002f;
  s.plot_radius = 4.0f;
  return s;
}

SkeletonDef make_kit() {
  SkeletonDef s;
  s.kind = SkeletonKind::KIT;
  s.name = "kit";
  s.num_joints = 21;
  // Sides as the official code uses them: face_joints = (r_hip 11, l_hip 16, r_shoulder 5, l_shoulder 8).
  s.joint_names = {"root",           "torso",          "chest",         "neck",           "head",
                   "right_shoulder", "right_elbow",    "right_wrist",   "left_shoulder",  "left_elbow",
                   "left_wrist",     "right_hip",      "right_knee",    "right_ankle",    "right_toe",
                   "right_foot_tip", "left_hip",       "left_knee",     "left_ankle",     "left_toe",
                   "left_foot_tip"};
  s.parents = {-1, 0, 1, 2, 3, 3, 5, 6, 3, 8, 9, 0, 11, 12, 13, 14, 0, 16, 17, 18, 19};
  s.chains = {{0, 11, 12, 13, 14, 15}, {0, 16, 17, 18, 19, 20}, {0, 1, 2, 3, 4}, {3, 5, 6, 7}, {3, 8, 9, 10}};
  s.raw_offsets = {{0, 0, 0},  {0, 1, 0},  {0, 1, 0},  {0, 1, 0}, {0, 1, 0},  {1, 0, 0},  {0, -1, 0},
                   {0, -1, 0}, {-1, 0, 0}, {0, -1, 0}, {0, -1, 0}, {1, 0, 0}, {0, -1, 0}, {0, -1, 0},
                   {0, 0, 1},  {0, 0, 1},  {-1, 0, 0}, {0, -1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, 1}};
  // KIT's official target is '03950_gt' (millimetres), not distributed either. Without KIT motions to
  // read it from, the target is the raw directions scaled by typical KIT bone lengths in millimetres;
  // kit features made here are self-consistent but not number-for-number with KIT-ML's files.
  const float len[21] = {0,   120, 160, 170, 120, 180, 280, 250, 180, 280, 250,
                         100, 420, 400, 90,  60,  100, 420, 400, 90,  60};
  for (int j = 0; j < 21; ++j) s.target_offsets.push_back(s.raw_offsets[j] * len[j]);
  s.mirror = mirror_map(21, {{5, 8}, {6, 9}, {7, 10}, {11, 16}, {12, 17}, {13, 18}, {14, 19}, {15, 20}});
  s.l_idx1 = 17;
  s.l_idx2 = 18;
  s.fid_r = {14, 15};
  s.fid_l = {19, 20};
  s.face_joints = {11, 16, 5, 8};
  s.fps = 12.5f;
  s.feet_threshold = 0.05f;
  s.plot_radius = 1920.0f;
  return s;
}

}  // namespace

int SkeletonDef::chain_of(int joint) const {
  for (std::size_t c = 0; c < chains.size(); ++c)
    for (std::size_t k = 1; k < chains[c].size(); ++k)
      if (chains[c][k] == joint) return static_cast<int>(c);
  return 0;
}

const SkeletonDef& t2m_skeleton() {
  static const SkeletonDef s = make_t2m();
  return s;
}

const SkeletonDef& kit_skeleton() {
  static const SkeletonDef s = make_kit();
  return s;
}

const SkeletonDef& skeleton_by_name(const std::string& name) {
  if (name == "t2m" || name == "humanml3d") return t2m_skeleton();
  if (name == "kit" || name == "kit-ml") return kit_skeleton();
  fail("", "skeleton", "unknown skeleton '" + name + "' (expected t2m or kit)");
}

const SkeletonDef& skeleton_for_feature_dim(int dim) {
  if (dim == t2m_skeleton().feature_dim()) return t2m_skeleton();
  if (dim == kit_skeleton().feature_dim()) return kit_skeleton();
  fail("", "features", "width " + std::to_string(dim) + " is neither 263 (t2m) nor 251 (kit)");
}

const SkeletonDef& skeleton_for_joint_count(int joints) {
  if (joints == 22) return t2m_skeleton();
  if (joints == 21) return kit_skeleton();
  fail("", "joints", std::to_string(joints) + " joints is neither 22 (t2m) nor 21 (kit)");
}

}  // namespace t2m
