// HumanML3D features <-> joints against the official pipeline's own outputs on sample 012314
// (and 000000): recover_from_ric, recover_from_rot, process_file, foot contacts.
#include "skeleton/features.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "shared_data.h"
#include "skeleton/error.h"
#include "skeleton/npy.h"

namespace t2m {
namespace {

const char* kJoints012314 = "data/humanml3d/new_joints/012314.npy";
const char* kVecs012314 = "data/humanml3d/new_joint_vecs/012314.npy";
const char* kJoints000000 = "data/humanml3d/new_joints/000000.npy";
const char* kVecs000000 = "data/humanml3d/new_joint_vecs/000000.npy";
const char* kProcessFile = "reference/fixtures/process_file/012314_process_file.npy";
const char* kRecoverFromRot = "reference/fixtures/process_file/012314_recover_from_rot.npy";

JointMotion load_joints(const char* rel) { return read_joints_npy(test::shared_path(rel)); }
FeatureMotion load_features(const char* rel) { return read_features_npy(test::shared_path(rel)); }

// A small valid t2m clip: the first frames of a stick figure walking along +Z.
JointMotion synthetic_t2m(int frames) {
  const SkeletonDef& s = t2m_skeleton();
  JointMotion m(frames, s.num_joints);
  for (int f = 0; f < frames; ++f) {
    glm::vec3* p = m.frame(f);
    p[0] = glm::vec3(0.0f, 0.9f, 0.02f * f);
    for (int j = 1; j < s.num_joints; ++j) {
      // Bend each bone slightly away from its rest direction so no rotation is degenerate.
      const glm::vec3 d = s.raw_offsets[j] + glm::vec3(0.05f, 0.03f, 0.04f + 0.001f * f);
      p[j] = p[s.parents[j]] + glm::normalize(d) * std::max(glm::length(s.target_offsets[j]), 0.05f);
    }
  }
  return m;
}

template <class Job>
void expect_error(const Job& job, const std::string& fragment) {
  try {
    (void)job.run();
    ADD_FAILURE() << "no error, expected one mentioning '" << fragment << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

float max_joint_error(const JointMotion& a, const JointMotion& b, int frames) {
  float err = 0.0f;
  for (int f = 0; f < frames; ++f)
    for (int j = 0; j < a.num_joints; ++j) {
      const glm::vec3 d = glm::abs(a.at(f, j) - b.at(f, j));
      err = std::max(err, std::max(d.x, std::max(d.y, d.z)));
    }
  return err;
}

// --- invalid inputs ----------------------------------------------------------------------------

TEST(FeaturesInvalid, RecoverFromRicRejectsBadFeatures) {
  RecoverFromRicJob job;
  expect_error(job, "no input features");

  FeatureMotion wrong_width(10, 100);
  job.features = &wrong_width;
  job.source = "clip.npy";
  expect_error(job, "clip.npy: features: width 100");

  FeatureMotion kit_width(10, 251);
  job.features = &kit_width;
  job.skeleton = &t2m_skeleton();
  expect_error(job, "needs 263");

  FeatureMotion empty(0, 263);
  job.features = &empty;
  expect_error(job, "no frames");

  FeatureMotion short_storage(10, 263);
  short_storage.values.resize(100);
  job.features = &short_storage;
  expect_error(job, "100 values for 10 frames");

  for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                    -std::numeric_limits<float>::infinity()}) {
    FeatureMotion m(5, 263);
    m.row(3)[17] = bad;
    job.features = &m;
    expect_error(job, "frame 3, column 17: value is NaN or infinite");
  }
}

TEST(FeaturesInvalid, RecoverFromRotRejectsBadInput) {
  FeatureMotion zeros(4, 263);  // all-zero 6D columns have no rotation
  RecoverFromRotJob job;
  job.features = &zeros;
  expect_error(job, "frame 0, joint 1: 6D rotation has a zero or parallel column pair");

  FeatureMotion parallel(2, 263);
  const FeatureLayout layout(22);
  for (int t = 0; t < 2; ++t)
    for (int j = 0; j < 21; ++j) {
      float* r = parallel.row(t) + layout.rot6d + 6 * j;
      r[0] = 1.0f;
      r[4] = 1.0f;
    }
  float* r = parallel.row(1) + layout.rot6d + 6 * 4;  // joint 5: both columns along x
  r[3] = 2.0f;
  r[4] = 0.0f;
  job.features = &parallel;
  expect_error(job, "frame 1, joint 5");

  r[3] = 0.0f;
  r[4] = 1.0f;
  std::vector<glm::vec3> few(3);
  job.offsets = &few;
  expect_error(job, "offsets: 3 offsets");
}

TEST(FeaturesInvalid, ProcessFileRejectsBadJoints) {
  ProcessFileJob job;
  expect_error(job, "no input motion");

  JointMotion wrong_count(10, 20);
  job.joints = &wrong_count;
  job.source = "walk.npy";
  expect_error(job, "walk.npy: joints: 20 joints is neither 22");

  JointMotion kit_count(10, 21);
  job.joints = &kit_count;
  job.skeleton = &t2m_skeleton();
  expect_error(job, "21 joints, but the t2m skeleton has 22");

  JointMotion one = synthetic_t2m(1);
  job.joints = &one;
  expect_error(job, "1 frames, at least 2 needed");

  JointMotion bad_storage = synthetic_t2m(4);
  bad_storage.positions.pop_back();
  job.joints = &bad_storage;
  expect_error(job, "87 positions for 4 frames x 22 joints");

  JointMotion nan = synthetic_t2m(4);
  nan.at(2, 7).y = std::numeric_limits<float>::quiet_NaN();
  job.joints = &nan;
  expect_error(job, "frame 2, joint 7: value is NaN or infinite");

  JointMotion inf = synthetic_t2m(4);
  inf.at(3, 21).x = std::numeric_limits<float>::infinity();
  job.joints = &inf;
  expect_error(job, "frame 3, joint 21");

  JointMotion ok = synthetic_t2m(4);
  job.joints = &ok;
  std::vector<glm::vec3> few(5);
  job.target_offsets = &few;
  expect_error(job, "target_offsets: 5 offsets");
  std::vector<glm::vec3> zero_legs(22, glm::vec3(0.0f));
  job.target_offsets = &zero_legs;
  expect_error(job, "target_offsets: the lower-leg bones");
  job.target_offsets = nullptr;

  job.feet_threshold = std::numeric_limits<double>::quiet_NaN();
  expect_error(job, "feet_threshold");
  job.feet_threshold = -1.0;

  JointMotion collapsed = synthetic_t2m(4);
  collapsed.at(0, 5) = collapsed.at(0, 2);  // zero-length right thigh on frame 0
  collapsed.at(0, 8) = collapsed.at(0, 5);
  job.joints = &collapsed;
  expect_error(job, "frame 0: the lower-leg bones");

  JointMotion folded = synthetic_t2m(4);
  folded.at(2, 12) = folded.at(2, 9);  // zero-length neck on frame 2
  job.joints = &folded;
  expect_error(job, "walk.npy: joints: frame 2, joint 12: bone rotation undefined");

  JointMotion upright = synthetic_t2m(4);  // hips and shoulders stacked vertically: no facing
  for (int f = 0; f < 4; ++f)
    for (int j : {1, 2, 16, 17}) upright.at(f, j) = upright.at(f, 0) + glm::vec3(0.0f, j == 1 || j == 17 ? 0.1f : -0.1f, 0.0f);
  job.joints = &upright;
  expect_error(job, "facing direction is undefined");
}

TEST(FeaturesInvalid, FootContactsRejectBadInput) {
  FootContactsJob job;
  expect_error(job, "no input motion");
  JointMotion one = synthetic_t2m(1);
  job.joints = &one;
  expect_error(job, "at least 2 needed");
  JointMotion ok = synthetic_t2m(3);
  job.joints = &ok;
  job.feet_threshold = std::numeric_limits<double>::infinity();
  expect_error(job, "feet_threshold: must be a finite number");
}

// --- golden data -------------------------------------------------------------------------------

struct RicCase {
  const char* features;
  const char* joints;
};

class RecoverFromRicGolden : public ::testing::TestWithParam<RicCase> {};

TEST_P(RecoverFromRicGolden, ReproducesNewJoints) {
  T2M_REQUIRE_SHARED(GetParam().features);
  T2M_REQUIRE_SHARED(GetParam().joints);
  const FeatureMotion feats = load_features(GetParam().features);  // 000000 is <f8: read, then narrowed
  const JointMotion want = load_joints(GetParam().joints);
  RecoverFromRicJob job;
  job.features = &feats;
  const JointMotion got = job.run();
  ASSERT_EQ(got.num_frames, want.num_frames);
  ASSERT_EQ(got.num_joints, 22);
  const float err = max_joint_error(got, want, got.num_frames);
  EXPECT_LT(err, 1e-5f);
  std::printf("[ measure ] recover_from_ric(%s) max abs error %.3g m\n", GetParam().features, err);
}

INSTANTIATE_TEST_SUITE_P(Samples, RecoverFromRicGolden,
                         ::testing::Values(RicCase{kVecs012314, kJoints012314}, RicCase{kVecs000000, kJoints000000}));

TEST(FeaturesGolden, ProcessFileMatchesOfficialOnEveryFrame) {
  T2M_REQUIRE_SHARED(kJoints012314);
  T2M_REQUIRE_SHARED(kProcessFile);
  const JointMotion joints = load_joints(kJoints012314);
  const NpyArray want = read_npy(test::shared_path(kProcessFile));
  ProcessFileJob job;
  job.joints = &joints;
  job.feet_threshold = 0.002;
  const FeatureMotion got = job.run();
  ASSERT_EQ(got.num_frames, joints.num_frames - 1);
  ASSERT_EQ(want.shape, (std::vector<std::size_t>{169, 263}));
  ASSERT_EQ(got.num_frames, 169);
  ASSERT_EQ(got.dim, 263);

  double err = 0.0;
  int worst_t = 0, worst_c = 0;
  for (int t = 0; t < got.num_frames; ++t)
    for (int c = 0; c < got.dim; ++c) {
      const double e = std::abs(static_cast<double>(got.row(t)[c]) - want.at(static_cast<std::size_t>(t) * 263 + c));
      if (e > err) err = e, worst_t = t, worst_c = c;
    }
  EXPECT_LT(err, 1e-4) << "worst at frame " << worst_t << ", column " << worst_c;
  std::printf("[ measure ] process_file vs official fixture: max abs error %.3g (frame %d, column %d)\n", err,
              worst_t, worst_c);
}

// The dataset's features were made from the raw clip, one frame longer than new_joints; the
// smoothing radius is 80 frames, so frames up to about F - 80 cannot see the missing frame.
struct DatasetCase {
  const char* joints;
  const char* features;
  int last_exact_frame;
};

class ProcessFileDataset : public ::testing::TestWithParam<DatasetCase> {};

TEST_P(ProcessFileDataset, MatchesTheDatasetAwayFromTheEnd) {
  T2M_REQUIRE_SHARED(GetParam().joints);
  T2M_REQUIRE_SHARED(GetParam().features);
  const JointMotion joints = load_joints(GetParam().joints);
  const FeatureMotion dataset = load_features(GetParam().features);
  ProcessFileJob job;
  job.joints = &joints;
  const FeatureMotion got = job.run();
  ASSERT_EQ(got.num_frames, dataset.num_frames - 1);
  double err = 0.0;
  for (int t = 0; t <= GetParam().last_exact_frame; ++t)
    for (int c = 0; c < got.dim; ++c)
      err = std::max(err, static_cast<double>(std::abs(got.row(t)[c] - dataset.row(t)[c])));
  EXPECT_LT(err, 1e-4);
  std::printf("[ measure ] process_file(%s) vs dataset, frames 0-%d: max abs error %.3g\n", GetParam().joints,
              GetParam().last_exact_frame, err);
}

INSTANTIATE_TEST_SUITE_P(Samples, ProcessFileDataset,
                         ::testing::Values(DatasetCase{kJoints012314, kVecs012314, 100},
                                           DatasetCase{kJoints000000, kVecs000000, 35}));

TEST(FeaturesGolden, RecoverFromRotMatchesOfficial) {
  T2M_REQUIRE_SHARED(kVecs012314);
  T2M_REQUIRE_SHARED(kRecoverFromRot);
  const FeatureMotion feats = load_features(kVecs012314);
  const JointMotion want = load_joints(kRecoverFromRot);
  RecoverFromRotJob job;
  job.features = &feats;
  const JointMotion got = job.run();
  ASSERT_EQ(got.num_frames, 170);
  const float err = max_joint_error(got, want, got.num_frames);
  EXPECT_LT(err, 1e-5f);
  std::printf("[ measure ] recover_from_rot vs official fixture: max abs error %.3g m\n", err);
}

TEST(FeaturesGolden, FootContactsFromJointsMatchTheFile) {
  T2M_REQUIRE_SHARED(kJoints012314);
  T2M_REQUIRE_SHARED(kVecs012314);
  const JointMotion joints = load_joints(kJoints012314);
  const FeatureMotion feats = load_features(kVecs012314);
  FootContactsJob job;
  job.joints = &joints;  // default threshold: the skeleton's 0.002
  const std::vector<float> contacts = job.run();
  ASSERT_EQ(contacts.size(), static_cast<std::size_t>(169 * 4));
  const FeatureLayout layout(22);
  int mismatches = 0, ones = 0;
  for (int t = 0; t < 169; ++t)
    for (int k = 0; k < 4; ++k) {
      mismatches += contacts[t * 4 + k] != feats.row(t)[layout.contacts + k];
      ones += contacts[t * 4 + k] == 1.0f;
    }
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(ones, 0);
  EXPECT_LT(ones, 676);
}

// --- edge cases --------------------------------------------------------------------------------

// recover_from_ric(process_file(J)) must give back the official global positions (frames 0..F-2)
// for every clip length, including clips much shorter than the 80-frame smoothing radius.
class ProcessFileLengths : public ::testing::TestWithParam<int> {};

TEST_P(ProcessFileLengths, RoundTripsThroughRecoverFromRic) {
  T2M_REQUIRE_SHARED(kJoints012314);
  const JointMotion all = load_joints(kJoints012314);
  const int F = GetParam();
  JointMotion clip(F, 22);
  std::copy_n(all.positions.begin(), static_cast<std::size_t>(F) * 22, clip.positions.begin());

  JointMotion global;
  ProcessFileJob job;
  job.joints = &clip;
  job.global_positions = &global;
  const FeatureMotion feats = job.run();
  ASSERT_EQ(feats.num_frames, F - 1);
  ASSERT_EQ(global.num_frames, F);
  for (float v : feats.values) ASSERT_TRUE(std::isfinite(v));

  // Frame 0 sits at the XZ origin facing +Z; the floor is at y = 0.
  EXPECT_NEAR(global.at(0, 0).x, 0.0f, 1e-6f);
  EXPECT_NEAR(global.at(0, 0).z, 0.0f, 1e-6f);
  float floor_y = 1e9f;
  for (const glm::vec3& p : global.positions) floor_y = std::min(floor_y, p.y);
  EXPECT_NEAR(floor_y, 0.0f, 1e-6f);

  RecoverFromRicJob back;
  back.features = &feats;
  const JointMotion rec = back.run();
  EXPECT_LT(max_joint_error(rec, global, F - 1), 1e-5f);
}

INSTANTIATE_TEST_SUITE_P(ClipLengths, ProcessFileLengths, ::testing::Values(2, 3, 10, 80, 81, 161, 162, 171 - 1));

struct ThresholdCase {
  double threshold;
  bool all_contact;
  bool no_contact;
};

class FootContactThresholds : public ::testing::TestWithParam<ThresholdCase> {};

TEST_P(FootContactThresholds, Extremes) {
  const JointMotion m = synthetic_t2m(6);  // moves 0.02 per frame: squared speed 4e-4 (+ tiny drift)
  FootContactsJob job;
  job.joints = &m;
  job.feet_threshold = GetParam().threshold;
  const std::vector<float> c = job.run();
  ASSERT_EQ(c.size(), 20u);
  const bool all = std::all_of(c.begin(), c.end(), [](float v) { return v == 1.0f; });
  const bool none = std::all_of(c.begin(), c.end(), [](float v) { return v == 0.0f; });
  EXPECT_EQ(all, GetParam().all_contact);
  EXPECT_EQ(none, GetParam().no_contact);
}

INSTANTIATE_TEST_SUITE_P(Thresholds, FootContactThresholds,
                         ::testing::Values(ThresholdCase{0.0, false, true},      // strict '<': never below 0
                                           ThresholdCase{1e-4, false, true},     // below the squared speed
                                           ThresholdCase{1e-3, true, false},     // above it
                                           ThresholdCase{0.002, true, false}));  // the t2m default

TEST(FeaturesEdges, RecoverFromRicSingleFrameIsTheRicPose) {
  FeatureMotion one(1, 263);
  float* row = one.row(0);
  row[0] = 0.3f;  // rotation velocity of the last frame is never used
  row[1] = 5.0f;  // nor its linear velocity
  row[3] = 0.9f;
  for (int j = 0; j < 21; ++j) row[4 + 3 * j] = 0.01f * j, row[5 + 3 * j] = 0.5f, row[6 + 3 * j] = -0.02f * j;
  RecoverFromRicJob job;
  job.features = &one;
  const JointMotion m = job.run();
  ASSERT_EQ(m.num_frames, 1);
  EXPECT_EQ(m.at(0, 0), glm::vec3(0.0f, 0.9f, 0.0f));
  for (int j = 1; j < 22; ++j) EXPECT_EQ(m.at(0, j), glm::vec3(0.01f * (j - 1), 0.5f, -0.02f * (j - 1)));
}

TEST(FeaturesEdges, KitSkeletonRoundTrips) {
  // A synthetic KIT clip (millimetres): process_file then recover_from_ric returns the global positions.
  const SkeletonDef& s = kit_skeleton();
  JointMotion m(12, s.num_joints, 12.5f);
  for (int f = 0; f < m.num_frames; ++f) {
    glm::vec3* p = m.frame(f);
    p[0] = glm::vec3(3.0f * f, 950.0f, 10.0f * f);
    for (int j = 1; j < s.num_joints; ++j) {
      const glm::vec3 d = s.raw_offsets[j] + glm::vec3(0.04f, 0.02f, 0.05f + 0.002f * f);
      p[j] = p[s.parents[j]] + glm::normalize(d) * glm::length(s.target_offsets[j]);
    }
  }
  JointMotion global;
  ProcessFileJob job;
  job.joints = &m;
  job.global_positions = &global;
  const FeatureMotion feats = job.run();
  ASSERT_EQ(feats.dim, 251);
  ASSERT_EQ(feats.num_frames, 11);
  RecoverFromRicJob back;
  back.features = &feats;
  const JointMotion rec = back.run();
  EXPECT_LT(max_joint_error(rec, global, 11), 1e-2f);  // millimetres
}

}  // namespace
}  // namespace t2m
