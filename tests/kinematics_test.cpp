// Official inverse/forward kinematics (common/skeleton.py) on the real 012314 clip and on edge cases.
#include "skeleton/kinematics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "shared_data.h"
#include "skeleton/error.h"
#include "skeleton/npy.h"
#include "skeleton/quaternion.h"

namespace t2m {
namespace {

const char* kJoints012314 = "data/humanml3d/new_joints/012314.npy";
const char* kTargetOffsets = "reference/fixtures/process_file/012314_target_offsets.npy";

template <class Fn>
void expect_error(Fn&& fn, const std::string& fragment) {
  try {
    fn();
    ADD_FAILURE() << "no error, expected one mentioning '" << fragment << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

JointMotion first_frames(const JointMotion& m, int frames) {
  JointMotion out(frames, m.num_joints, m.fps);
  std::copy_n(m.positions.begin(), static_cast<std::size_t>(frames) * m.num_joints, out.positions.begin());
  return out;
}

std::vector<glm::vec3> roots_of(const JointMotion& m) {
  std::vector<glm::vec3> r(m.num_frames);
  for (int f = 0; f < m.num_frames; ++f) r[f] = m.at(f, 0);
  return r;
}

float max_error(const JointMotion& a, const JointMotion& b) {
  float err = 0.0f;
  for (std::size_t i = 0; i < a.positions.size(); ++i) {
    const glm::vec3 d = glm::abs(a.positions[i] - b.positions[i]);
    err = std::max(err, std::max(d.x, std::max(d.y, d.z)));
  }
  return err;
}

// --- invalid inputs ----------------------------------------------------------------------------

TEST(KinematicsInvalid, InverseKinematics) {
  const SkeletonDef& s = t2m_skeleton();
  expect_error([&] { inverse_kinematics(JointMotion(5, 21), s, false); }, "21 joints, but the t2m skeleton has 22");
  expect_error([&] { inverse_kinematics(JointMotion(0, 22), s, false); }, "no frames");
  JointMotion short_storage(3, 22);
  short_storage.positions.resize(10);
  expect_error([&] { inverse_kinematics(short_storage, s, false); }, "position count");
  // All joints at the origin: every bone has zero length (frame 0's facing is overridden by identity,
  // so the first failure is the first bone).
  expect_error([&] { inverse_kinematics(JointMotion(2, 22), s, false); }, "frame 0, joint 2: bone rotation undefined");
}

TEST(KinematicsInvalid, ForwardKinematicsAndHelpers) {
  const SkeletonDef& s = t2m_skeleton();
  std::vector<glm::quat> q(2 * 22, quat_identity());
  std::vector<glm::vec3> roots(2, glm::vec3(0.0f));
  expect_error([&] { forward_kinematics(q, std::vector<glm::vec3>(3), s.target_offsets, s, 20.0f); },
               "44 rotations for 3 frames x 22 joints");
  expect_error([&] { forward_kinematics(q, roots, std::vector<glm::vec3>(21), s, 20.0f); }, "21 offsets for 22 joints");
  expect_error([&] { global_rotations(std::vector<glm::quat>(23), s); }, "not a multiple of 22");
  expect_error([&] { offsets_from_frame(JointMotion(2, 22), 2, s); }, "frame: 2 is outside 0..1");
  expect_error([&] { offsets_from_frame(JointMotion(2, 22), -1, s); }, "outside");
  expect_error([&] { offsets_from_frame(JointMotion(2, 21), 0, s); }, "21 joints");
}

// --- real data -----------------------------------------------------------------------------------

TEST(Kinematics, OffsetsOfFrame0AreTheTargetOffsets) {
  T2M_REQUIRE_SHARED(kJoints012314);
  T2M_REQUIRE_SHARED(kTargetOffsets);
  const JointMotion joints = read_joints_npy(test::shared_path(kJoints012314));
  const NpyArray want = read_npy(test::shared_path(kTargetOffsets));
  ASSERT_EQ(want.shape, (std::vector<std::size_t>{22, 3}));
  const std::vector<glm::vec3> got = offsets_from_frame(joints, 0, t2m_skeleton());
  for (int j = 0; j < 22; ++j)
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(got[j][c], want.at(j * 3 + c), 1e-7) << "joint " << j;
      EXPECT_NEAR(got[j][c], t2m_skeleton().target_offsets[j][c], 1e-7) << "joint " << j;
    }
}

class IkFkRoundTrip : public ::testing::TestWithParam<std::tuple<int, bool>> {};

// FK(IK(J)) with J's own bone lengths gives J back, whatever the root rotation (the locals
// compensate), for full clips and clips shorter than the smoothing radius.
TEST_P(IkFkRoundTrip, ReproducesThePositions) {
  T2M_REQUIRE_SHARED(kJoints012314);
  const auto [frames, smooth] = GetParam();
  const SkeletonDef& s = t2m_skeleton();
  const JointMotion joints = first_frames(read_joints_npy(test::shared_path(kJoints012314)), frames);
  const std::vector<glm::quat> q = inverse_kinematics(joints, s, smooth);
  ASSERT_EQ(q.size(), static_cast<std::size_t>(frames) * 22);
  for (const glm::quat& r : q) ASSERT_NEAR(r.w * r.w + r.x * r.x + r.y * r.y + r.z * r.z, 1.0f, 1e-5f);

  // Frame 0's root is the identity; every root is a pure Y rotation.
  EXPECT_EQ(q[0], quat_identity());
  for (int f = 0; f < frames; ++f) {
    EXPECT_EQ(q[f * 22].x, 0.0f);
    EXPECT_EQ(q[f * 22].z, 0.0f);
  }
  const JointMotion back = forward_kinematics(q, roots_of(joints), offsets_from_frame(joints, 0, s), s, 20.0f);
  // Bone lengths of new_joints vary by < 2e-6 m over the clip.
  EXPECT_LT(max_error(back, joints), 1e-5f);
}

INSTANTIATE_TEST_SUITE_P(Lengths, IkFkRoundTrip,
                         ::testing::Combine(::testing::Values(1, 2, 5, 79, 170), ::testing::Bool()));

TEST(Kinematics, GlobalRotationsPlaceEveryBone) {
  T2M_REQUIRE_SHARED(kJoints012314);
  const SkeletonDef& s = t2m_skeleton();
  const JointMotion joints = read_joints_npy(test::shared_path(kJoints012314));
  const std::vector<glm::quat> q = inverse_kinematics(joints, s, true);
  const std::vector<glm::quat> g = global_rotations(q, s);
  const std::vector<glm::vec3> off = offsets_from_frame(joints, 0, s);
  const JointMotion fk = forward_kinematics(q, roots_of(joints), off, s, 20.0f);
  for (int f = 0; f < joints.num_frames; f += 13) {
    EXPECT_EQ(g[f * 22], q[f * 22]);
    for (int j = 1; j < 22; ++j) {
      const glm::vec3 bone = fk.at(f, j) - fk.at(f, s.parents[j]);
      const glm::vec3 want = qrot(g[f * 22 + j], off[j]);
      EXPECT_NEAR(glm::length(bone - want), 0.0f, 1e-6f) << "frame " << f << " joint " << j;
    }
  }
  // Quirk kept: the collars (13, 14) start new chains at the spine joint 9, so their global
  // rotation is root * local, not global(9) * local.
  for (int j : {13, 14}) {
    const glm::quat want = qmul(q[22 * 7], q[22 * 7 + j]);
    EXPECT_NEAR(std::abs(glm::dot(g[22 * 7 + j], want)), 1.0f, 1e-6f);
  }
}

TEST(Kinematics, SmoothingChangesOnlyTheRootSplit) {
  T2M_REQUIRE_SHARED(kJoints012314);
  const SkeletonDef& s = t2m_skeleton();
  const JointMotion joints = read_joints_npy(test::shared_path(kJoints012314));
  const std::vector<glm::quat> raw = inverse_kinematics(joints, s, false);
  const std::vector<glm::quat> smooth = inverse_kinematics(joints, s, true);
  // The root rotations differ (the forward direction is smoothed)...
  float root_diff = 0.0f;
  for (int f = 1; f < joints.num_frames; ++f) root_diff = std::max(root_diff, std::abs(raw[f * 22].y - smooth[f * 22].y));
  EXPECT_GT(root_diff, 1e-3f);
  // ...but joints whose chain starts at the root keep the same global rotation.
  const std::vector<glm::quat> g_raw = global_rotations(raw, s), g_smooth = global_rotations(smooth, s);
  for (int f = 0; f < joints.num_frames; ++f)
    for (int j = 1; j < 22; ++j)
      EXPECT_NEAR(std::abs(glm::dot(g_raw[f * 22 + j], g_smooth[f * 22 + j])), 1.0f, 1e-5f);
}

// --- edge cases ----------------------------------------------------------------------------------

// A rest pose from the raw directions (bent slightly forward so no bone is exactly at rest), the
// collars longer than the hips as on a real body: the IK's quirky across vector (hip vector minus
// shoulder vector) then gives forward +Z. Each offset is mapped by `xform`.
template <class Xform>
JointMotion rest_pose(int frames, Xform xform) {
  const SkeletonDef& s = t2m_skeleton();
  JointMotion m(frames, 22);
  for (int f = 0; f < frames; ++f) {
    m.at(f, 0) = glm::vec3(0.0f, 1.0f, 0.0f);
    for (int j = 1; j < 22; ++j) {
      const float len = (j == 13 || j == 14) ? 0.4f : 0.2f;
      m.at(f, j) = m.at(f, s.parents[j]) + xform(glm::normalize(s.raw_offsets[j] + glm::vec3(0, 0, 0.01f)) * len);
    }
  }
  return m;
}

class IkFacing : public ::testing::TestWithParam<float> {};

// The root rotation brings the body's forward direction onto +Z, from any heading except exactly -Z.
TEST_P(IkFacing, RootTurnsForwardOntoPlusZ) {
  const SkeletonDef& s = t2m_skeleton();
  const float yaw = GetParam();
  const glm::quat turn = quat_wxyz(std::cos(yaw / 2), 0.0f, std::sin(yaw / 2), 0.0f);
  const JointMotion m = rest_pose(3, [&](const glm::vec3& d) { return qrot(turn, d); });
  for (bool smooth : {false, true}) {
    const std::vector<glm::quat> q = inverse_kinematics(m, s, smooth);
    for (int f = 1; f < 3; ++f) {
      // The body's forward in the rest pose is +Z, so the root undoes the turn.
      const glm::vec3 fwd = qrot(q[f * 22], qrot(turn, glm::vec3(0, 0, 1)));
      EXPECT_NEAR(fwd.x, 0.0f, 1e-5f);
      EXPECT_NEAR(fwd.z, 1.0f, 1e-5f);
      EXPECT_GE(q[f * 22].w, 0.0f);
    }
    EXPECT_EQ(q[0], quat_identity());
  }
}

INSTANTIATE_TEST_SUITE_P(Headings, IkFacing, ::testing::Values(0.0f, 0.5f, -1.5f, 3.0f, -3.1f));

TEST(KinematicsEdges, BackwardsFacingFramesFailClearly) {
  const SkeletonDef& s = t2m_skeleton();
  // Facing exactly -Z (yaw pi, built exactly): qbetween(-Z, +Z) is undefined, as officially.
  // The common x shift keeps the z-pointing feet away from exactly opposite their rest direction;
  // it cancels in the hip and shoulder differences, so forward stays exactly -Z.
  const JointMotion m = rest_pose(2, [](const glm::vec3& d) { return glm::vec3(-d.x + 0.01f, d.y, -d.z); });
  expect_error([&] { inverse_kinematics(m, s, false); }, "frame 1, joint 0: the facing direction is undefined");
}

TEST(KinematicsEdges, KitSkeleton) {
  const SkeletonDef& s = kit_skeleton();
  JointMotion m(4, 21, 12.5f);
  for (int f = 0; f < 4; ++f) {
    m.at(f, 0) = glm::vec3(10.0f * f, 1000.0f, 5.0f * f);
    for (int j = 1; j < 21; ++j)
      m.at(f, j) = m.at(f, s.parents[j]) +
                   glm::normalize(s.raw_offsets[j] + glm::vec3(0.03f * f, 0.02f, 0.05f)) * glm::length(s.target_offsets[j]);
  }
  const std::vector<glm::quat> q = inverse_kinematics(m, s, true);
  const JointMotion back = forward_kinematics(q, roots_of(m), s.target_offsets, s, 12.5f);
  EXPECT_LT(max_error(back, m), 1e-3f);  // millimetres
  EXPECT_EQ(back.fps, 12.5f);
}

}  // namespace
}  // namespace t2m
