// Frame-rate changes of a rig animation (skeleton/resample.h): bad input first, then the table of
// rates (frame counts, duration kept, first/last/coinciding frames), slerp and lerp in between,
// the short way round, bone lengths kept.
#include "skeleton/resample.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>
#include <glm/gtc/quaternion.hpp>

#include "expect_error.h"
#include "skeleton/bvh_writer.h"
#include "skeleton/kinematics.h"
#include "skeleton/skeleton_def.h"

namespace {

constexpr double kPi = 3.14159265358979323846;

// A two-node rig: the root turning about +Y by `angles` (radians), walking along +Z.
t2m::RigAnimation turning(const std::vector<double>& angles, double fps = 20.0) {
  t2m::RigAnimation r;
  r.nodes = {{"root", -1, glm::dvec3(0.0), false, 0}, {"tip", 0, glm::dvec3(1, 0, 0), true, -1}};
  r.fps = fps;
  r.num_frames = static_cast<int>(angles.size());
  for (std::size_t f = 0; f < angles.size(); ++f) {
    r.local.push_back(glm::angleAxis(angles[f], glm::dvec3(0, 1, 0)));
    r.local.push_back(glm::dquat(1, 0, 0, 0));
    r.root.emplace_back(0.0, 1.0, static_cast<double>(f));
  }
  return r;
}

t2m::RigAnimation run(const t2m::RigAnimation& rig, double fps) {
  t2m::ResampleJob job;
  job.rig = &rig;
  job.fps = fps;
  job.source = "m.glb";
  return job.run();
}

double angle_of(const glm::dquat& q) { return 2.0 * std::atan2(q.y, q.w); }  // about +Y

// The t2m rig of a motion with every joint swinging.
t2m::RigAnimation smpl_rig(int frames) {
  const t2m::SkeletonDef& s = t2m::t2m_skeleton();
  std::vector<glm::quat> rot;
  std::vector<glm::vec3> roots;
  for (int f = 0; f < frames; ++f) {
    for (int j = 0; j < 22; ++j)
      rot.push_back(glm::angleAxis(0.8f * std::sin(0.3f * f + j), glm::normalize(glm::vec3(1.0f, j % 3, 0.5f))));
    roots.emplace_back(0.0f, 0.9f, 0.05f * f);
  }
  return t2m::t2m_rig_animation(t2m::forward_kinematics(rot, roots, s.target_offsets, s, 20.0f));
}

// ---------------------------------------------------------------------------------------------
// Invalid inputs

TEST(Resample, InvalidInputsAreErrors) {
  using t2m::test::expect_error_with;
  t2m::ResampleJob job;
  job.source = "m.glb";
  job.fps = 30.0;
  expect_error_with([&] { job.run(); }, {"m.glb", "no motion"});
  const t2m::RigAnimation rig = turning({0.0, 0.5, 1.0});
  job.rig = &rig;
  for (double fps : {0.0, -30.0, 240.5, 1000.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    job.fps = fps;
    expect_error_with([&] { job.run(); }, {"m.glb", "--fps", "out of range"});
  }
  job.fps = 30.0;
  for (int frames : {0, 1}) {
    t2m::RigAnimation r = turning(std::vector<double>(static_cast<std::size_t>(frames), 0.0));
    job.rig = &r;
    expect_error_with([&] { job.run(); }, {"m.glb", "frames", std::to_string(frames) + " frame(s)"});
  }
  t2m::RigAnimation r = rig;
  r.root.pop_back();
  job.rig = &r;
  expect_error_with([&] { job.run(); }, {"do not match"});
  r = rig;
  r.fps = 0.0;
  expect_error_with([&] { job.run(); }, {"not positive"});
  expect_error_with([] { t2m::check_export_fps(0.0, "", "--fps"); }, {"--fps", "0 fps"});
  EXPECT_NO_THROW(t2m::check_export_fps(240.0, ""));
  EXPECT_NO_THROW(t2m::check_export_fps(0.5, ""));
}

// ---------------------------------------------------------------------------------------------
// Rates

TEST(Resample, SameRateIsTheMotionItself) {
  const t2m::RigAnimation rig = turning({0.0, 0.3, 0.9, 1.0});
  const t2m::RigAnimation out = run(rig, 20.0);
  EXPECT_EQ(out.num_frames, rig.num_frames);
  EXPECT_EQ(out.local, rig.local);
  EXPECT_EQ(out.root, rig.root);
}

TEST(Resample, FrameCountsKeepTheDurationAndTheEnds) {
  const t2m::RigAnimation rig = smpl_rig(50);  // 2.45 s
  struct Case { double fps; int frames; };
  for (const Case c : {Case{30.0, 75}, Case{60.0, 148}, Case{24.0, 60}, Case{25.0, 63}, Case{8.0, 21}, Case{240.0, 589},
                       Case{12.5, 32}}) {
    SCOPED_TRACE(c.fps);
    const t2m::RigAnimation out = run(rig, c.fps);
    EXPECT_EQ(out.num_frames, c.frames);
    EXPECT_EQ(out.fps, c.fps);
    EXPECT_GE(out.duration(), rig.duration() - 1e-9);
    EXPECT_LT(out.duration() - rig.duration(), 1.0 / c.fps);
    EXPECT_EQ(out.nodes.size(), rig.nodes.size());
    // First frame is the source's first; the last is the source's last.
    for (std::size_t n = 0; n < rig.num_nodes(); ++n) {
      EXPECT_LT(glm::length(glm::dvec4(out.frame(0)[n].x - rig.frame(0)[n].x, out.frame(0)[n].y - rig.frame(0)[n].y,
                                       out.frame(0)[n].z - rig.frame(0)[n].z, out.frame(0)[n].w - rig.frame(0)[n].w)), 1e-12);
      const glm::dquat a = out.frame(out.num_frames - 1)[n], b = rig.frame(rig.num_frames - 1)[n];
      EXPECT_NEAR(std::abs(glm::dot(a, b)), 1.0, 1e-9);
    }
    EXPECT_EQ(out.root.front(), rig.root.front());
    EXPECT_LT(glm::length(out.root.back() - rig.root.back()), 1e-9);
  }
}

TEST(Resample, CoincidingFramesAreTheSourceFrames) {
  const t2m::RigAnimation rig = smpl_rig(30);
  const t2m::RigAnimation out = run(rig, 60.0);  // every 3rd output frame is a source frame
  for (int f = 0; f < rig.num_frames; ++f) {
    for (std::size_t n = 0; n < rig.num_nodes(); ++n)
      EXPECT_NEAR(std::abs(glm::dot(out.frame(3 * f)[n], rig.frame(f)[n])), 1.0, 1e-12) << f << " " << n;
    EXPECT_EQ(out.root[static_cast<std::size_t>(3 * f)], rig.root[static_cast<std::size_t>(f)]);
  }
}

TEST(Resample, SlerpBetweenFramesLerpOfTheRoot) {
  // 0 -> 90 degrees about Y in one source frame; at 80 fps the in-between frames are at 1/4, 1/2, 3/4.
  const t2m::RigAnimation rig = turning({0.0, kPi / 2});
  const t2m::RigAnimation out = run(rig, 80.0);
  ASSERT_EQ(out.num_frames, 5);
  for (int k = 0; k < 5; ++k) {
    EXPECT_NEAR(angle_of(out.frame(k)[0]), kPi / 8 * k, 1e-9) << k;
    EXPECT_NEAR(glm::length(out.frame(k)[0]), 1.0, 1e-12);
    EXPECT_NEAR(out.root[static_cast<std::size_t>(k)].z, 0.25 * k, 1e-12);
  }
}

TEST(Resample, InterpolationTakesTheShortWay) {
  // 170 -> -170 degrees is 20 degrees the short way, and q and -q are the same rotation.
  t2m::RigAnimation rig = turning({170.0 * kPi / 180, -170.0 * kPi / 180});
  rig.frame(1)[0] = -rig.frame(1)[0];
  const t2m::RigAnimation out = run(rig, 40.0);
  ASSERT_EQ(out.num_frames, 3);
  const double mid = angle_of(out.frame(1)[0]);
  EXPECT_NEAR(std::cos(mid), -1.0, 1e-9);  // 180 degrees, not 0
  for (int k = 1; k < 3; ++k) EXPECT_GE(glm::dot(out.frame(k - 1)[0], out.frame(k)[0]), 0.0);  // sign-continuous
}

TEST(Resample, BoneLengthsAreKept) {
  const t2m::SkeletonDef& s = t2m::t2m_skeleton();
  const t2m::JointMotion j = t2m::rig_joints(run(smpl_rig(20), 47.0));
  for (int f = 0; f < j.num_frames; ++f)
    for (int c = 1; c < 22; ++c)
      ASSERT_NEAR(glm::length(j.at(f, c) - j.at(f, s.parents[static_cast<std::size_t>(c)])),
                  glm::length(s.target_offsets[static_cast<std::size_t>(c)]), 1e-5) << f << " " << c;
}

}  // namespace
