// skeleton/transitions.h: every invalid input of each job first, then the measures on motions whose
// values are known by hand (a cubic's constant jerk, a one-frame step's 1-2-1 jerk pattern, the
// nearest-rank quantile, a pose turned and moved, a jump and a snap back to rest at a boundary).
#include "skeleton/transitions.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "expect_error.h"
#include "skeleton/error.h"

namespace t2m {
namespace {

using test::expect_error_with;

// A standing body of the t2m skeleton facing +Z: every joint at a distinct place, the hips and
// shoulders so that cross(+Y, (r_hip - l_hip) + (r_shoulder - l_shoulder)) is +Z.
std::vector<glm::vec3> standing() {
  const SkeletonDef& s = t2m_skeleton();
  std::vector<glm::vec3> p(static_cast<std::size_t>(s.num_joints));
  for (int j = 0; j < s.num_joints; ++j) p[static_cast<std::size_t>(j)] = glm::vec3(0.01f * j, 0.05f * j, 0.02f * (j % 3));
  p[0] = glm::vec3(0.0f, 0.9f, 0.0f);
  const auto& f = s.face_joints;  // r_hip, l_hip, r_shoulder, l_shoulder
  p[static_cast<std::size_t>(f[0])] = glm::vec3(-0.1f, 0.9f, 0.0f);
  p[static_cast<std::size_t>(f[1])] = glm::vec3(0.1f, 0.9f, 0.0f);
  p[static_cast<std::size_t>(f[2])] = glm::vec3(-0.2f, 1.4f, 0.0f);
  p[static_cast<std::size_t>(f[3])] = glm::vec3(0.2f, 1.4f, 0.0f);
  return p;
}

// frames of `pose` moved by offset(t) (the same for every joint).
template <typename Offset>
JointMotion moving(int frames, const std::vector<glm::vec3>& pose, Offset offset) {
  JointMotion m(frames, static_cast<int>(pose.size()));
  for (int t = 0; t < frames; ++t)
    for (int j = 0; j < m.num_joints; ++j) m.at(t, j) = pose[static_cast<std::size_t>(j)] + offset(t);
  return m;
}

JointMotion still(int frames) {
  return moving(frames, standing(), [](int) { return glm::vec3(0.0f); });
}

// A 1 m step along X between frames b - 1 and b.
JointMotion stepped(int frames, int b) {
  return moving(frames, standing(), [b](int t) { return glm::vec3(t >= b ? 1.0f : 0.0f, 0.0f, 0.0f); });
}

// ---- invalid input ----------------------------------------------------------------------------------

TEST(TransitionJerkJob, InvalidInputs) {
  const JointMotion m = still(100);
  JointMotion bad = still(10);
  bad.positions.pop_back();
  JointMotion nan = still(100);
  nan.at(3, 2).y = std::numeric_limits<float>::quiet_NaN();
  auto job = [&](std::vector<TransitionWindow> w, int window = 60, double real = 0.0) {
    TransitionJerkJob j;
    j.windows = std::move(w);
    j.window = window;
    j.real_jerk = real;
    j.source = "test";
    return j;
  };
  expect_error_with([&] { job({}).validate(); }, {"test: windows: no boundary to measure"});
  expect_error_with([&] { job({{&m, 50}}, 0).validate(); }, {"test: window: 0 frames"});
  expect_error_with([&] { job({{&m, 50}}, 7).validate(); }, {"test: window: 7 frames"});
  expect_error_with([&] { job({{&m, 50}}, 60, -1.0).validate(); }, {"real_jerk"});
  expect_error_with([&] { job({{&m, 50}}, 60, std::nan("")).validate(); }, {"real_jerk"});
  expect_error_with([&] { job({{nullptr, 50}}).validate(); }, {"windows[0]: no motion"});
  expect_error_with([&] { job({{&m, 50}, {&bad, 5}}).validate(); }, {"windows[1]", "frames x joints"});
  expect_error_with([&] { job({{&nan, 50}}).validate(); }, {"not finite"});
  expect_error_with([&] { job({{&m, 29}}).validate(); }, {"around frame 29 does not fit a motion of 100 frames"});
  expect_error_with([&] { job({{&m, 68}}).validate(); }, {"around frame 68"});
  EXPECT_NO_THROW(job({{&m, 30}}).validate());
  EXPECT_NO_THROW(job({{&m, 67}}).validate());
}

TEST(MeanJerkJob, InvalidInputs) {
  const JointMotion short_one = still(3);
  MeanJerkJob j;
  j.source = "real";
  expect_error_with([&] { j.validate(); }, {"real: motions: no motion"});
  j.motions = {nullptr};
  expect_error_with([&] { j.validate(); }, {"motions[0]: no motion"});
  j.motions = {&short_one};
  expect_error_with([&] { j.validate(); }, {"the 4 frames a jerk needs"});
}

TEST(FrameStepLimitsJob, InvalidInputs) {
  const JointMotion m = still(10), one = still(1);
  const JointMotion few(10, 5);
  FrameStepLimitsJob j;
  j.source = "real";
  j.motions = {&m};
  expect_error_with([&] { j.validate(); }, {"real: skeleton: no skeleton"});
  j.skeleton = &t2m_skeleton();
  for (double q : {0.0, -0.5, 1.5, std::nan("")}) {
    j.quantile = q;
    expect_error_with([&] { j.validate(); }, {"quantile"});
  }
  j.quantile = 0.99;
  j.motions = {};
  expect_error_with([&] { j.validate(); }, {"motions: no motion"});
  j.motions = {&m, &few};
  expect_error_with([&] { j.validate(); }, {"motions[1]: 5 joints for a skeleton of 22"});
  j.motions = {&one};
  expect_error_with([&] { j.validate(); }, {"no motion has 2 frames"});
}

TEST(BoundaryContinuityJob, InvalidInputs) {
  const JointMotion m = still(20);
  FrameStepLimits limits;
  limits.joint.assign(22, 0.1);
  limits.pose = 0.05;
  const std::vector<glm::vec3> rest = standing();
  BoundaryContinuityJob j;
  j.source = "timeline";
  j.joints = &m;
  j.limits = &limits;
  j.rest_pose = &rest;
  j.boundaries = {10};
  expect_error_with([&] { j.validate(); }, {"timeline: skeleton: no skeleton"});
  j.skeleton = &t2m_skeleton();
  EXPECT_NO_THROW(j.validate());
  j.joints = nullptr;
  expect_error_with([&] { j.validate(); }, {"joints: no motion"});
  j.joints = &m;
  FrameStepLimits few = limits;
  few.joint.pop_back();
  j.limits = &few;
  expect_error_with([&] { j.validate(); }, {"limits: one limit per joint"});
  FrameStepLimits zero = limits;
  zero.joint[3] = 0.0;
  j.limits = &zero;
  expect_error_with([&] { j.validate(); }, {"every joint limit must be positive"});
  FrameStepLimits no_pose = limits;
  no_pose.pose = 0.0;
  j.limits = &no_pose;
  expect_error_with([&] { j.validate(); }, {"the pose limit must be positive"});
  j.limits = &limits;
  const std::vector<glm::vec3> short_rest(3);
  j.rest_pose = &short_rest;
  expect_error_with([&] { j.validate(); }, {"rest_pose"});
  j.rest_pose = &rest;
  for (int b : {0, 20, -3}) {
    j.boundaries = {5, b};
    expect_error_with([&] { j.validate(); }, {"boundaries: frame " + std::to_string(b) + " is not inside 1..19"});
  }
}

// ---- values -----------------------------------------------------------------------------------------

TEST(FrameJerk, KnownValues) {
  EXPECT_TRUE(frame_jerk(still(3)).empty());
  // Standing and moving at constant velocity: no jerk.
  for (double v : frame_jerk(moving(10, standing(), [](int t) { return glm::vec3(0.1f * t, 0, 0); })))
    EXPECT_NEAR(v, 0.0, 1e-6);
  // p = (t/10)^3 along Z for every joint: the third difference is 6/1000 everywhere.
  const auto cubic = frame_jerk(moving(12, standing(), [](int t) { return glm::vec3(0, 0, std::pow(t / 10.0f, 3.0f)); }));
  ASSERT_EQ(cubic.size(), 9u);
  for (double v : cubic) EXPECT_NEAR(v, 0.006, 1e-5);
  // The largest joint wins: one joint jumps.
  JointMotion one = still(6);
  one.at(3, 7).y += 0.5f;
  const auto j = frame_jerk(one);
  EXPECT_NEAR(j[0], 0.5, 1e-6);  // d - 3c + 3b - a with d = frame 3
  EXPECT_NEAR(j[1], 1.5, 1e-6);
  EXPECT_NEAR(j[2], 1.5, 1e-6);
}

TEST(TransitionJerkJob, StepAtTheBoundaryAveragedFrameByFrame) {
  // A 1 m step at frame 10 gives jerks 1, 2, 1 at frames 7, 8, 9; averaged with a still motion:
  // 0.5, 1, 0.5. A window of 6 frames around frame 10 covers frames 7..12.
  const JointMotion s = stepped(20, 10), q = still(20);
  TransitionJerkJob job;
  job.windows = {{&s, 10}, {&q, 10}};
  job.window = 6;
  job.real_jerk = 0.25;
  const TransitionJerk r = job.run();
  const std::vector<double> want = {0.5, 1.0, 0.5, 0.0, 0.0, 0.0};
  ASSERT_EQ(r.curve.size(), want.size());
  for (std::size_t k = 0; k < want.size(); ++k) EXPECT_NEAR(r.curve[k], want[k], 1e-6) << k;
  EXPECT_NEAR(r.peak_jerk, 1.0, 1e-6);
  EXPECT_NEAR(r.area_under_jerk, 0.25 + 0.75 + 0.25 + 3 * 0.25, 1e-6);
  // J_real = 0 and only the still motion: PJ 0, AUJ 0.
  job.windows = {{&q, 10}};
  job.real_jerk = 0.0;
  EXPECT_NEAR(job.run().area_under_jerk, 0.0, 1e-9);
}

TEST(MeanJerkJob, MeanOverEveryFrame) {
  const JointMotion s = stepped(20, 10), q = still(20), short_one = still(2);
  MeanJerkJob j;
  j.motions = {&s, &q, &short_one};  // 17 + 17 jerk frames; the step contributes 1 + 2 + 1
  EXPECT_NEAR(j.run(), 4.0 / 34.0, 1e-7);
}

TEST(FrameStepLimitsJob, NearestRankQuantilePerJoint) {
  // The pelvis moves t mm at frame t (steps 1..100 mm): the 99th percentile is 99 mm; the other
  // joints move with it. The pose itself never changes.
  const JointMotion m = moving(101, standing(), [](int t) { return glm::vec3(0.0005f * t * (t + 1), 0, 0); });
  FrameStepLimitsJob j;
  j.motions = {&m};
  j.skeleton = &t2m_skeleton();
  const FrameStepLimits l = j.run();
  ASSERT_EQ(l.joint.size(), 22u);
  for (double v : l.joint) EXPECT_NEAR(v, 0.099, 2e-5);
  EXPECT_NEAR(l.pose, 0.0, 1e-5);
  j.quantile = 1.0;
  EXPECT_NEAR(j.run().joint[0], 0.100, 2e-5);
  j.quantile = 0.5;
  EXPECT_NEAR(j.run().joint[0], 0.050, 2e-5);
}

TEST(PoseInBodyFrame, IndependentOfPositionAndHeading) {
  const std::vector<glm::vec3> pose = standing();
  JointMotion m(2, 22);
  for (int j = 0; j < 22; ++j) {
    m.at(0, j) = pose[static_cast<std::size_t>(j)];
    // Turned 90 degrees left (+Z -> +X) and moved.
    const glm::vec3 p = pose[static_cast<std::size_t>(j)];
    m.at(1, j) = glm::vec3(p.z, p.y, -p.x) + glm::vec3(3.0f, 0.0f, -2.0f);
  }
  const auto a = pose_in_body_frame(m, 0, t2m_skeleton()), b = pose_in_body_frame(m, 1, t2m_skeleton());
  for (int j = 0; j < 22; ++j) {
    EXPECT_NEAR(a[j].x, b[j].x, 1e-5) << j;
    EXPECT_NEAR(a[j].y, b[j].y, 1e-5) << j;
    EXPECT_NEAR(a[j].z, b[j].z, 1e-5) << j;
  }
  // Pelvis on the ground origin, height kept.
  EXPECT_NEAR(a[0].x, 0.0, 1e-6);
  EXPECT_NEAR(a[0].y, 0.9, 1e-6);
}

TEST(BoundaryContinuityJob, JumpsAndSnapsBackToRest) {
  FrameStepLimits limits;
  limits.joint.assign(22, 0.1);
  limits.pose = 0.05;
  const std::vector<glm::vec3> rest = standing();
  std::vector<glm::vec3> raised = rest;
  for (std::size_t j = 12; j < 22; ++j) raised[j].y += 0.6f;  // arms and head up

  struct Case {
    const char* name;
    JointMotion motion;
    bool jump, snap;
  };
  std::vector<Case> cases;
  cases.push_back({"still", still(20), false, false});
  cases.push_back({"walks on smoothly", moving(20, rest, [](int t) { return glm::vec3(0, 0, 0.05f * t); }), false, false});
  cases.push_back({"jumps 1 m", stepped(20, 10), true, false});
  // Raised arms dropped to the rest pose in one frame: both a jump and a snap.
  JointMotion drop(20, 22);
  for (int t = 0; t < 20; ++t)
    for (int j = 0; j < 22; ++j) drop.at(t, j) = (t < 10 ? raised : rest)[static_cast<std::size_t>(j)];
  cases.push_back({"drops to rest", drop, true, true});
  // Lowered over ten frames: neither.
  JointMotion slow(20, 22);
  for (int t = 0; t < 20; ++t) {
    const float w = std::clamp((t - 5) / 10.0f, 0.0f, 1.0f);
    for (int j = 0; j < 22; ++j)
      slow.at(t, j) = (1.0f - w) * raised[static_cast<std::size_t>(j)] + w * rest[static_cast<std::size_t>(j)];
  }
  cases.push_back({"lowers slowly", slow, false, false});

  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    BoundaryContinuityJob job;
    job.joints = &c.motion;
    job.boundaries = {10};
    job.limits = &limits;
    job.rest_pose = &rest;
    job.skeleton = &t2m_skeleton();
    const auto r = job.run();
    ASSERT_EQ(r.size(), 1u);
    EXPECT_EQ(r[0].boundary, 10);
    EXPECT_EQ(r[0].jump, c.jump) << r[0].worst_ratio;
    EXPECT_EQ(r[0].snap, c.snap) << r[0].towards_rest;
  }
}

}  // namespace
}  // namespace t2m
