// Left/right mirroring of joints and of features: involutions, and the feature mirror agrees with
// mirroring the joints and processing them again.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "shared_data.h"
#include "skeleton/error.h"
#include "skeleton/features.h"
#include "skeleton/kinematics.h"
#include "skeleton/npy.h"

namespace t2m {
namespace {

const char* kJoints012314 = "data/humanml3d/new_joints/012314.npy";
const char* kVecs012314 = "data/humanml3d/new_joint_vecs/012314.npy";
const char* kVecs000000 = "data/humanml3d/new_joint_vecs/000000.npy";

template <class Job>
void expect_error(const Job& job, const std::string& fragment) {
  try {
    (void)job.run();
    ADD_FAILURE() << "no error, expected one mentioning '" << fragment << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

JointMotion mirror(const JointMotion& m) {
  MirrorJointsJob job;
  job.joints = &m;
  return job.run();
}

FeatureMotion mirror(const FeatureMotion& m) {
  MirrorFeaturesJob job;
  job.features = &m;
  return job.run();
}

FeatureMotion process(const JointMotion& m, const std::vector<glm::vec3>* target = nullptr) {
  ProcessFileJob job;
  job.joints = &m;
  job.target_offsets = target;
  return job.run();
}

JointMotion recover(const FeatureMotion& m) {
  RecoverFromRicJob job;
  job.features = &m;
  return job.run();
}

float max_error(const JointMotion& a, const JointMotion& b) {
  float err = 0.0f;
  for (std::size_t i = 0; i < a.positions.size(); ++i) {
    const glm::vec3 d = a.positions[i] - b.positions[i];
    err = std::max(err, std::max(std::abs(d.x), std::max(std::abs(d.y), std::abs(d.z))));
  }
  return err;
}

// Max abs difference over columns [begin, end) of every frame.
float max_error(const FeatureMotion& a, const FeatureMotion& b, int begin, int end) {
  float err = 0.0f;
  for (int t = 0; t < a.num_frames; ++t)
    for (int c = begin; c < end; ++c) err = std::max(err, std::abs(a.row(t)[c] - b.row(t)[c]));
  return err;
}

// The target bone lengths with each left/right pair replaced by its mean.
std::vector<glm::vec3> symmetric_offsets(const SkeletonDef& s) {
  std::vector<glm::vec3> out(s.num_joints);
  for (int j = 0; j < s.num_joints; ++j)
    out[j] = s.raw_offsets[j] *
             (0.5f * (glm::length(s.target_offsets[j]) + glm::length(s.target_offsets[s.mirror[j]])));
  return out;
}

// --- invalid inputs ----------------------------------------------------------------------------

TEST(MirrorInvalid, Joints) {
  MirrorJointsJob job;
  expect_error(job, "no input motion");
  JointMotion wrong(3, 19);
  job.joints = &wrong;
  job.source = "m.npy";
  expect_error(job, "m.npy: joints: 19 joints is neither");
  JointMotion empty(0, 22);
  job.joints = &empty;
  expect_error(job, "0 frames, at least 1 needed");
  JointMotion nan(2, 22);
  nan.at(1, 3).z = std::numeric_limits<float>::quiet_NaN();
  job.joints = &nan;
  expect_error(job, "frame 1, joint 3: value is NaN or infinite");
  JointMotion kit(2, 21);
  job.joints = &kit;
  job.skeleton = &t2m_skeleton();
  expect_error(job, "21 joints, but the t2m skeleton has 22");
}

TEST(MirrorInvalid, Features) {
  MirrorFeaturesJob job;
  expect_error(job, "no input features");
  FeatureMotion wrong(3, 262);
  job.features = &wrong;
  expect_error(job, "features: width 262");
  FeatureMotion empty(0, 251);
  job.features = &empty;
  expect_error(job, "no frames");
  FeatureMotion inf(2, 263);
  inf.row(0)[262] = std::numeric_limits<float>::infinity();
  job.features = &inf;
  expect_error(job, "frame 0, column 262");
}

// --- involution ----------------------------------------------------------------------------------

TEST(Mirror, JointsAndFeaturesAreExactInvolutions) {
  T2M_REQUIRE_SHARED(kJoints012314);
  T2M_REQUIRE_SHARED(kVecs012314);
  const JointMotion joints = read_joints_npy(test::shared_path(kJoints012314));
  const FeatureMotion feats = read_features_npy(test::shared_path(kVecs012314));
  const JointMotion mj = mirror(joints);
  EXPECT_NE(mj.positions, joints.positions);
  EXPECT_EQ(mirror(mj).positions, joints.positions);
  const FeatureMotion mf = mirror(feats);
  EXPECT_NE(mf.values, feats.values);
  EXPECT_EQ(mirror(mf).values, feats.values);
  // Midline joints only get x negated; paired joints swap.
  EXPECT_EQ(mj.at(5, 0), glm::vec3(-joints.at(5, 0).x, joints.at(5, 0).y, joints.at(5, 0).z));
  EXPECT_EQ(mj.at(5, 7), glm::vec3(-joints.at(5, 8).x, joints.at(5, 8).y, joints.at(5, 8).z));
}

TEST(Mirror, KitInvolution) {
  const SkeletonDef& s = kit_skeleton();
  JointMotion m(3, 21, 12.5f);
  FeatureMotion f(3, 251, 12.5f);
  for (std::size_t i = 0; i < m.positions.size(); ++i) m.positions[i] = glm::vec3(i * 1.5f, i * 0.5f - 3, 7.0f - i);
  for (std::size_t i = 0; i < f.values.size(); ++i) f.values[i] = std::sin(0.37f * i);
  EXPECT_EQ(mirror(mirror(m)).positions, m.positions);
  EXPECT_EQ(mirror(mirror(f)).values, f.values);
  EXPECT_EQ(mirror(m).fps, 12.5f);
  const JointMotion mm = mirror(m);
  EXPECT_EQ(mm.at(1, 14).x, -m.at(1, s.mirror[14]).x);
}

// --- mirroring features == mirroring joints ------------------------------------------------------

// recover_from_ric reads root velocities and RIC positions, which mirror exactly whatever the skeleton.
class MirrorCommutesWithRecover : public ::testing::TestWithParam<const char*> {};

TEST_P(MirrorCommutesWithRecover, OnDatasetFeatures) {
  T2M_REQUIRE_SHARED(GetParam());
  const FeatureMotion feats = read_features_npy(test::shared_path(GetParam()));
  const float err = max_error(recover(mirror(feats)), mirror(recover(feats)));
  EXPECT_LT(err, 1e-6f);
  std::printf("[ measure ] |ric(mirror(x)) - mirror(ric(x))| on %s: %.3g m\n", GetParam(), err);
}

INSTANTIATE_TEST_SUITE_P(Samples, MirrorCommutesWithRecover, ::testing::Values(kVecs012314, kVecs000000));

// With left and right bone lengths equal in the source and in the target, every step of
// process_file is mirror symmetric, so mirror_features(process_file(J)) == process_file(mirror(J)),
// group by group, for clips of any length.
struct GroupCase {
  const char* name;
  int begin, end;
  float tol;
};

class MirrorCommutesWithProcessFile : public ::testing::TestWithParam<int> {};

TEST_P(MirrorCommutesWithProcessFile, OnASymmetricSkeleton) {
  T2M_REQUIRE_SHARED(kJoints012314);
  const SkeletonDef& s = t2m_skeleton();
  const JointMotion all = read_joints_npy(test::shared_path(kJoints012314));
  const int F = GetParam();
  JointMotion clip(F, 22);
  std::copy_n(all.positions.begin(), static_cast<std::size_t>(F) * 22, clip.positions.begin());

  // The real clip retargeted onto a left/right symmetric skeleton.
  const std::vector<glm::vec3> sym = symmetric_offsets(s);
  std::vector<glm::vec3> roots(F);
  for (int f = 0; f < F; ++f) roots[f] = clip.at(f, 0);
  const JointMotion sym_clip = forward_kinematics(inverse_kinematics(clip, s, false), roots, sym, s, 20.0f);

  const FeatureMotion a = mirror(process(sym_clip, &sym));
  const FeatureMotion b = process(mirror(sym_clip), &sym);
  ASSERT_EQ(a.num_frames, F - 1);
  ASSERT_EQ(b.num_frames, F - 1);
  const FeatureLayout L(22);
  const GroupCase groups[] = {{"rot vel", 0, 1, 1e-6f},
                              {"lin vel", L.root_lin_vel, L.root_y, 1e-6f},
                              {"root y", L.root_y, L.ric, 1e-6f},
                              {"ric", L.ric, L.rot6d, 1e-5f},
                              {"6d rot", L.rot6d, L.local_vel, 1e-5f},
                              {"local vel", L.local_vel, L.contacts, 1e-6f},
                              {"contacts", L.contacts, L.dim, 0.0f}};
  for (const GroupCase& g : groups) {
    const float err = max_error(a, b, g.begin, g.end);
    EXPECT_LE(err, g.tol) << g.name;
    if (F == 170) std::printf("[ measure ] symmetric skeleton, %s: %.3g\n", g.name, err);
  }
}

INSTANTIATE_TEST_SUITE_P(ClipLengths, MirrorCommutesWithProcessFile, ::testing::Values(2, 7, 90, 170));

TEST(Mirror, AsymmetricTargetDiffersOnlyByBoneLengths) {
  // On the real (slightly asymmetric) target the two paths differ where bone lengths matter;
  // this measures by how much, and checks the gap stays at the scale of the length asymmetry.
  T2M_REQUIRE_SHARED(kJoints012314);
  const JointMotion joints = read_joints_npy(test::shared_path(kJoints012314));
  const FeatureMotion a = mirror(process(joints));
  const FeatureMotion b = process(mirror(joints));
  const FeatureLayout L(22);
  const float ric = max_error(a, b, L.ric, L.rot6d);
  const float rot = max_error(a, b, L.rot6d, L.local_vel);
  std::printf("[ measure ] real target: mirror_features vs process_file(mirror): ric %.3g m, 6d %.3g\n", ric, rot);
  // Left/right target bones differ by up to 7 mm, the scale comes from the other leg (1.2 %) and
  // the facing from differently weighted hip/shoulder vectors: centimetres, not a wrong sign or swap
  // (which would show as errors near 1).
  EXPECT_LT(ric, 0.15f);
  EXPECT_LT(rot, 0.3f);
}

}  // namespace
}  // namespace t2m
