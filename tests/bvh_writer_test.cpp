// skeleton/bvh_writer: motions that cannot be written first (errors name the file and the problem,
// nothing is left behind), then the rig and Euler edges, then round trips of real motions:
// motion -> BVH file -> parse -> FK -> 22 joints == FK(IK(motion), target offsets).
#include "skeleton/bvh_writer.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "expect_error.h"
#include <unistd.h>

#include "shared_data.h"
#include "skeleton/error.h"
#include "skeleton/kinematics.h"
#include "skeleton/npy.h"
#include "skeleton/rig_map.h"
#include "skeleton/skeleton_def.h"

namespace fs = std::filesystem;

namespace {

const char* const kBandaiWalk = "data/bandai-namco/dataset-1/data/dataset-1_walk_normal_001.bvh.gz";
const char* const kJoints012314 = "data/humanml3d/new_joints/012314.npy";
const char* const kJoints000000 = "data/humanml3d/new_joints/000000.npy";
constexpr float kMillimetre = 1e-3f;

class BvhWriterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("t2m_bvh_writer_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // motion -> file -> parse -> t2m-smpl22 map.
  t2m::JointMotion round_trip(const t2m::JointMotion& m) {
    const fs::path p = dir_ / "motion.bvh";
    t2m::write_t2m_bvh(p, m);
    const t2m::BvhMotion b = t2m::read_bvh(p);
    EXPECT_EQ(t2m::detect_rig(b).name, "t2m-smpl22");
    t2m::RigMapOptions keep;
    keep.fps = 0.0;  // keep the file's rate, whatever it is
    return t2m::bvh_to_t2m_joints(b, keep);
  }
  fs::path dir_;
};

float max_distance(const t2m::JointMotion& a, const t2m::JointMotion& b) {
  EXPECT_EQ(a.num_frames, b.num_frames);
  EXPECT_EQ(a.num_joints, b.num_joints);
  if (a.positions.size() != b.positions.size()) return std::numeric_limits<float>::infinity();
  float d = 0.0f;
  for (std::size_t i = 0; i < a.positions.size(); ++i) d = std::max(d, glm::length(a.positions[i] - b.positions[i]));
  return d;
}

// What the BVH can hold exactly: the official FK of the official IK with the target offsets.
t2m::JointMotion on_target_skeleton(const t2m::JointMotion& m) {
  const t2m::SkeletonDef& s = t2m::t2m_skeleton();
  std::vector<glm::vec3> roots;
  for (int f = 0; f < m.num_frames; ++f) roots.push_back(m.at(f, 0));
  return t2m::forward_kinematics(t2m::inverse_kinematics(m, s, false), roots, s.target_offsets, s, m.fps);
}

// A pose from per-joint local rotations (official FK, target offsets), root at (0, 0.9, 0).
t2m::JointMotion posed(const std::vector<std::vector<glm::quat>>& frames, float fps = 20.0f) {
  const t2m::SkeletonDef& s = t2m::t2m_skeleton();
  std::vector<glm::quat> rot;
  std::vector<glm::vec3> roots;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    rot.insert(rot.end(), frames[f].begin(), frames[f].end());
    roots.emplace_back(0.1f * f, 0.9f, 0.0f);
  }
  return t2m::forward_kinematics(rot, roots, s.target_offsets, s, fps);
}

std::vector<glm::quat> rest() { return std::vector<glm::quat>(22, glm::quat(1, 0, 0, 0)); }

void expect_error(const std::function<void()>& fn, const fs::path& path, const std::string& problem) {
  t2m::test::expect_error_with(fn, {path.string(), problem});
}

// ---------------------------------------------------------------------------------------------
// Invalid inputs

TEST_F(BvhWriterTest, UnwritableMotionsAreErrorsAndLeaveNoFile) {
  const fs::path p = dir_ / "out.bvh";
  expect_error([&] { t2m::write_t2m_bvh(p, t2m::JointMotion(3, 21)); }, p, "needs the 22 t2m joints");
  expect_error([&] { t2m::write_t2m_bvh(p, t2m::JointMotion(0, 22)); }, p, "no frames");
  t2m::JointMotion good = posed({rest(), rest()});
  t2m::JointMotion nan = good;
  nan.at(1, 3).y = std::numeric_limits<float>::quiet_NaN();
  expect_error([&] { t2m::write_t2m_bvh(p, nan); }, p, "non-finite position at frame 1, joint 3");
  t2m::JointMotion short_positions = good;
  short_positions.positions.pop_back();
  expect_error([&] { t2m::write_t2m_bvh(p, short_positions); }, p, "does not match frames x joints");
  t2m::JointMotion no_fps = good;
  no_fps.fps = 0.0f;
  expect_error([&] { t2m::write_t2m_bvh(p, no_fps); }, p, "fps must be positive");
  t2m::JointMotion collapsed = good;
  collapsed.at(1, 4) = collapsed.at(1, 1);  // zero-length thigh
  expect_error([&] { t2m::write_t2m_bvh(p, collapsed); }, p, "frame 1, joint 4");
  EXPECT_FALSE(fs::exists(p));
  const fs::path nowhere = dir_ / "missing" / "out.bvh";
  expect_error([&] { t2m::write_t2m_bvh(nowhere, good); }, nowhere, "output folder does not exist");
  EXPECT_EQ(fs::directory_iterator(dir_), fs::directory_iterator()) << "files left behind";
}

// ---------------------------------------------------------------------------------------------
// Edges

TEST_F(BvhWriterTest, RigIsTheSmplSkeletonWithChainJointsAndEndSites) {
  const t2m::SkeletonDef& s = t2m::t2m_skeleton();
  const t2m::BvhMotion b = t2m::t2m_joints_to_bvh(posed({rest()}));
  EXPECT_EQ(b.joints.size(), 22u + 5u + 5u);  // SMPL joints, chain-start joints, end sites
  EXPECT_EQ(b.channels_per_frame, 6 + 26 * 3);
  EXPECT_DOUBLE_EQ(b.frame_time, 0.05);
  ASSERT_EQ(b.joints[0].name, "pelvis");
  EXPECT_EQ(b.joints[0].channels,
            (std::vector<t2m::BvhChannel>{t2m::BvhChannel::Xposition, t2m::BvhChannel::Yposition,
                                          t2m::BvhChannel::Zposition, t2m::BvhChannel::Zrotation,
                                          t2m::BvhChannel::Xrotation, t2m::BvhChannel::Yrotation}));
  for (int j = 0; j < 22; ++j) {
    const int n = b.find(s.joint_names[static_cast<std::size_t>(j)]);
    ASSERT_GE(n, 0) << s.joint_names[static_cast<std::size_t>(j)];
    const t2m::BvhJoint& jt = b.joints[static_cast<std::size_t>(n)];
    for (int k = 0; k < 3; ++k) EXPECT_FLOAT_EQ(static_cast<float>(jt.offset[k]), s.target_offsets[j][k]) << j;
    if (j > 0) {
      EXPECT_EQ(jt.channels.size(), 3u);
      // The SMPL parent is the BVH parent, or the parent of a zero-length chain joint.
      int p = jt.parent;
      if (b.joints[static_cast<std::size_t>(p)].name.find("_to_") != std::string::npos) {
        EXPECT_EQ(b.joints[static_cast<std::size_t>(p)].offset, glm::dvec3(0.0));
        p = b.joints[static_cast<std::size_t>(p)].parent;
      }
      EXPECT_EQ(b.joints[static_cast<std::size_t>(p)].name, s.joint_names[static_cast<std::size_t>(s.parents[j])]);
    }
  }
  for (const char* chain : {"pelvis_to_right_hip", "pelvis_to_left_hip", "pelvis_to_spine1",
                            "spine3_to_right_collar", "spine3_to_left_collar"})
    EXPECT_GE(b.find(chain), 0) << chain;
  for (const char* leaf : {"right_foot_End", "left_foot_End", "head_End", "right_wrist_End", "left_wrist_End"}) {
    const int n = b.find(leaf);
    ASSERT_GE(n, 0) << leaf;
    EXPECT_TRUE(b.joints[static_cast<std::size_t>(n)].is_end_site);
  }
  // The text has the layout Blender's importer expects: one keyword per line, '{' on its own line.
  const std::string text = t2m::format_bvh(b);
  EXPECT_EQ(text.rfind("HIERARCHY\nROOT pelvis\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition", 0), 0u);
  std::size_t end_sites = 0;
  for (std::size_t at = text.find(" End Site\n"); at != std::string::npos; at = text.find(" End Site\n", at + 1)) ++end_sites;
  EXPECT_EQ(end_sites, 5u);
  EXPECT_NE(text.find("\nMOTION\nFrames: 1\nFrame Time: 0.05\n"), std::string::npos);
  // The rest pose has zero angles everywhere.
  for (int c = 3; c < b.channels_per_frame; ++c) EXPECT_NEAR(b.frame(0)[c], 0.0, 1e-4) << c;
  // Frame Time follows the motion's fps.
  EXPECT_DOUBLE_EQ(t2m::t2m_joints_to_bvh(posed({rest()}, 12.5f)).frame_time, 0.08);
}

TEST_F(BvhWriterTest, PosesAtEulerEdgesRoundTrip) {
  std::mt19937 rng(1234);
  std::normal_distribution<float> n01(0.0f, 1.0f);
  auto random_rotations = [&] {
    std::vector<glm::quat> q(22);
    for (auto& r : q) r = glm::normalize(glm::quat(2.0f + n01(rng), n01(rng), n01(rng), n01(rng)));
    q[0] = glm::quat(1, 0, 0, 0);
    return q;
  };
  auto one = [](int joint, float degrees, glm::vec3 axis) {
    std::vector<glm::quat> q = rest();
    q[static_cast<std::size_t>(joint)] = glm::angleAxis(glm::radians(degrees), glm::normalize(axis));
    return q;
  };
  struct Case {
    const char* name;
    std::vector<std::vector<glm::quat>> frames;
  };
  std::vector<Case> cases = {
      {"rest", {rest(), rest()}},
      {"knee +90 about x (gimbal lock of Z X Y)", {rest(), one(4, 90.0f, {1, 0, 0})}},
      {"knee -90 about x", {one(4, -90.0f, {1, 0, 0}), rest()}},
      {"elbow 179 about z", {one(18, 179.0f, {0, 0, 1})}},
      {"spine 180 about y", {one(3, 180.0f, {0, 1, 0})}},
      {"collar 120 about (1,1,1)", {one(13, 120.0f, {1, 1, 1})}},
      {"random", {random_rotations(), random_rotations(), random_rotations()}},
  };
  // The whole body turning 50 degrees per frame for 2.5 turns.
  std::vector<std::vector<glm::quat>> spin;
  for (int f = 0; f < 18; ++f) {
    std::vector<glm::quat> q = rest();
    q[0] = glm::angleAxis(glm::radians(50.0f * f), glm::vec3(0, 1, 0));
    spin.push_back(q);
  }
  cases.push_back({"spinning", spin});
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const t2m::JointMotion m = posed(c.frames);
    EXPECT_LT(max_distance(round_trip(m), on_target_skeleton(m)), 1e-4f);
    EXPECT_LT(max_distance(on_target_skeleton(m), m), 1e-5f);  // bone lengths are the target's
  }
  // Spinning: the root yaw channel is unwrapped (no jump over 180 degrees between frames) and
  // follows the body: 50 degrees per frame.
  const t2m::BvhMotion b = t2m::t2m_joints_to_bvh(posed(spin));
  const int yaw = b.joints[0].first_channel + 5;
  for (int f = 1; f < b.num_frames; ++f) {
    EXPECT_NEAR(b.frame(f)[yaw] - b.frame(f - 1)[yaw], 50.0, 1e-3) << f;
  }
  EXPECT_NEAR(b.frame(b.num_frames - 1)[yaw], 850.0, 1e-2);
}

TEST_F(BvhWriterTest, GenericWriterRoundTripsAParsedClip) {
  T2M_REQUIRE_SHARED(kBandaiWalk);
  const t2m::BvhMotion m = t2m::read_bvh(t2m::test::shared_path(kBandaiWalk));
  const fs::path p = dir_ / "copy.bvh";
  t2m::write_bvh(p, m);
  const t2m::BvhMotion back = t2m::read_bvh(p);
  ASSERT_EQ(back.joints.size(), m.joints.size());
  for (std::size_t j = 0; j < m.joints.size(); ++j) {
    EXPECT_EQ(back.joints[j].name, m.joints[j].name);
    EXPECT_EQ(back.joints[j].parent, m.joints[j].parent);
    EXPECT_EQ(back.joints[j].channels, m.joints[j].channels);
    EXPECT_EQ(back.joints[j].offset, m.joints[j].offset);  // 9 significant digits cover the file's 6
  }
  EXPECT_EQ(back.num_frames, m.num_frames);
  EXPECT_DOUBLE_EQ(back.frame_time, m.frame_time);
  ASSERT_EQ(back.values.size(), m.values.size());
  EXPECT_EQ(back.values, m.values);  // the file's 6-7 digits survive 9-digit printing
}

// ---------------------------------------------------------------------------------------------
// Real motions

TEST_F(BvhWriterTest, HumanML3DMotionsComeBackWithinAMillimetre) {
  for (const char* rel : {kJoints012314, kJoints000000}) {
    SCOPED_TRACE(rel);
    if (!fs::exists(t2m::test::shared_path(rel))) GTEST_SKIP() << "golden data absent: " << rel;
    const t2m::JointMotion m = t2m::read_joints_npy(t2m::test::shared_path(rel));
    const t2m::JointMotion back = round_trip(m);
    EXPECT_FLOAT_EQ(back.fps, 20.0f);
    // new_joints already have the target bone lengths, so the BVH holds them exactly.
    EXPECT_LT(max_distance(back, m), kMillimetre);
    EXPECT_LT(max_distance(back, on_target_skeleton(m)), 0.05f * kMillimetre);
  }
}

TEST_F(BvhWriterTest, BandaiNamcoClipMappedToSmplRoundTripsOnTheTargetSkeleton) {
  T2M_REQUIRE_SHARED(kBandaiWalk);
  const t2m::JointMotion mapped = t2m::bvh_to_t2m_joints(t2m::read_bvh(t2m::test::shared_path(kBandaiWalk)));
  const t2m::JointMotion expected = on_target_skeleton(mapped);
  const t2m::JointMotion back = round_trip(mapped);
  EXPECT_LT(max_distance(back, expected), kMillimetre);
  // Bone directions are the mapped motion's; lengths are the target's.
  const t2m::SkeletonDef& s = t2m::t2m_skeleton();
  for (int f = 0; f < back.num_frames; f += 13)
    for (int j = 1; j < 22; ++j) {
      const glm::vec3 bone = back.at(f, j) - back.at(f, s.parents[static_cast<std::size_t>(j)]);
      const glm::vec3 src = mapped.at(f, j) - mapped.at(f, s.parents[static_cast<std::size_t>(j)]);
      EXPECT_NEAR(glm::length(bone), glm::length(s.target_offsets[static_cast<std::size_t>(j)]), 1e-4f);
      EXPECT_GT(glm::dot(glm::normalize(bone), glm::normalize(src)), 0.9999f) << f << " " << j;
    }
}

}  // namespace
