// Motion descriptors and the action classifier: every bad input, then the sign conventions on
// synthetic bodies (left, right, turning, waving, mirrored, other frame rates), then real data —
// HumanML3D 012314 and Bandai-Namco clips of every content the bundled model is trained on, whose
// labels the classifier must reproduce (and swap for the mirrored clips).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "expect_error.h"
#include "shared_data.h"
#include "skeleton/features.h"
#include "skeleton/motion_descriptors.h"
#include "skeleton/motion_file.h"
#include "skeleton/skeleton_def.h"

namespace t2m {
namespace {

namespace fs = std::filesystem;
using test::expect_error_with;

constexpr float kPi = 3.14159265358979f;
constexpr int kRightWrist = 21, kLeftWrist = 20;

// A standing body facing +Z (its left is +X, Y up), metres, in skeleton_def.h joint order.
std::vector<glm::vec3> rest_pose() {
  return {{0, 0.95f, 0},        {0.09f, 0.90f, 0},   {-0.09f, 0.90f, 0},   {0, 1.05f, 0},        {0.10f, 0.50f, 0},
          {-0.10f, 0.50f, 0},   {0, 1.18f, 0},       {0.10f, 0.08f, -0.02f}, {-0.10f, 0.08f, -0.02f}, {0, 1.30f, 0},
          {0.10f, 0.02f, 0.12f}, {-0.10f, 0.02f, 0.12f}, {0, 1.50f, 0},    {0.07f, 1.42f, 0},    {-0.07f, 1.42f, 0},
          {0, 1.62f, 0.02f},    {0.18f, 1.42f, 0},   {-0.18f, 1.42f, 0},   {0.20f, 1.15f, 0},    {-0.20f, 1.15f, 0},
          {0.21f, 0.90f, 0.02f}, {-0.21f, 0.90f, 0.02f}};
}

// One frame of a synthetic motion: where the pelvis is on the ground, which way the body faces,
// how high it is lifted, and optional wrist positions in the body's own frame.
struct SynthFrame {
  glm::vec2 root{0.0f};  // ground (x, z) of the pelvis
  float yaw_deg = 0;     // + = turned left (towards +X from +Z)
  float lift = 0;        // whole body raised (a hop)
  float stride_hz = 0;   // legs swinging +-0.3 m forward and back at this rate (0: gliding)
  const glm::vec3* right_wrist = nullptr;
  const glm::vec3* left_wrist = nullptr;
  glm::vec3 right_value{0.0f}, left_value{0.0f};
};

JointMotion synth(float seconds, float fps, const std::function<SynthFrame(float t)>& at) {
  const int frames = static_cast<int>(std::lround(seconds * fps)) + 1;
  JointMotion m(frames, 22, fps);
  const std::vector<glm::vec3> rest = rest_pose();
  for (int f = 0; f < frames; ++f) {
    const SynthFrame s = at(f / fps);
    std::vector<glm::vec3> body = rest;
    if (s.right_wrist) body[kRightWrist] = *s.right_wrist;
    if (s.left_wrist) body[kLeftWrist] = *s.left_wrist;
    if (s.stride_hz > 0) {  // left knee, ankle, toe forward while the right ones go back
      const float swing = 0.3f * std::sin(2 * kPi * s.stride_hz * (f / fps));
      for (const auto& [joint, share] : {std::pair{4, 0.5f}, {7, 1.0f}, {10, 1.0f}}) body[joint].z += share * swing;
      for (const auto& [joint, share] : {std::pair{5, 0.5f}, {8, 1.0f}, {11, 1.0f}}) body[joint].z -= share * swing;
    }
    const float a = s.yaw_deg * kPi / 180.0f;
    for (int j = 0; j < 22; ++j) {
      const glm::vec3 p = body[j];
      // Rotation about +Y by a: +Z turns towards +X.
      m.at(f, j) = {p.x * std::cos(a) + p.z * std::sin(a) + s.root.x, p.y + s.lift, -p.x * std::sin(a) + p.z * std::cos(a) + s.root.y};
    }
  }
  return m;
}

MotionDescriptors describe(const JointMotion& m, const std::string& source = "") {
  MotionDescriptorsJob job;
  job.joints = &m;
  job.source = source;
  return job.run();
}

ActionLabel label_of(const JointMotion& m) { return classify_action(describe(m)); }

// The form the model learns and outputs: process_file (uniform skeleton, floor, facing +Z) to
// features, then recover_from_ric back to joints.
JointMotion through_features(const JointMotion& m) {
  ProcessFileJob process;
  process.joints = &m;
  const FeatureMotion features = process.run();
  RecoverFromRicJob recover;
  recover.features = &features;
  return recover.run();
}

JointMotion mirrored(const JointMotion& m) {
  MirrorJointsJob job;
  job.joints = &m;
  job.skeleton = &t2m_skeleton();
  return job.run();
}

// ---------------------------------------------------------------------------------------------
// Invalid input.

TEST(MotionDescriptors, RejectsEveryBadInput) {
  MotionDescriptorsJob job;
  job.source = "clip.npy";
  expect_error_with([&] { job.run(); }, {"clip.npy", "joints", "no motion"});

  const JointMotion empty;
  job.joints = &empty;
  expect_error_with([&] { job.run(); }, {"clip.npy", "joints", "22 SMPL joints"});

  const JointMotion no_frames(0, 22);
  job.joints = &no_frames;
  expect_error_with([&] { job.run(); }, {"clip.npy", "frames", "at least 2"});

  const JointMotion one_frame(1, 22);
  job.joints = &one_frame;
  expect_error_with([&] { job.run(); }, {"clip.npy", "frames", "got 1"});

  const JointMotion kit(10, 21);
  job.joints = &kit;
  expect_error_with([&] { job.run(); }, {"clip.npy", "joints", "got 21"});

  for (const float fps : {0.0f, -20.0f, std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    const JointMotion bad_fps(10, 22, fps);
    job.joints = &bad_fps;
    expect_error_with([&] { job.run(); }, {"clip.npy", "fps", "positive"});
  }

  JointMotion short_array(10, 22);
  short_array.positions.pop_back();
  job.joints = &short_array;
  expect_error_with([&] { job.run(); }, {"clip.npy", "positions", "frames x joints"});

  for (const float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    JointMotion nan = synth(1.0f, 20.0f, [](float) { return SynthFrame{}; });
    nan.at(3, 20).y = bad;
    job.joints = &nan;
    expect_error_with([&] { job.run(); }, {"clip.npy", "positions", "frame 3, joint 20"});
  }
}

// ---------------------------------------------------------------------------------------------
// Synthetic bodies: the conventions, exactly.

struct SynthCase {
  const char* name;
  std::function<SynthFrame(float t)> at;
  float seconds;
  ActionLabel expected;
};

// Holds still for 0.5 s at both ends so that the facing windows see the start and end exactly.
float ramp(float t, float seconds) { return std::clamp((t - 0.5f) / (seconds - 1.0f), 0.0f, 1.0f); }

std::vector<SynthCase> synth_cases() {
  static const glm::vec3 kRightUp{-0.25f, 1.85f, 0.05f}, kLeftUp{0.25f, 1.85f, 0.05f};
  std::vector<SynthCase> cases;
  cases.push_back({"stand", [](float) { return SynthFrame{}; }, 4.0f, ActionLabel::Stand});
  cases.push_back({"walk", [](float t) { SynthFrame s; s.root = {0, 1.2f * t}; s.stride_hz = 1; return s; }, 4.0f,
                   ActionLabel::Walk});
  cases.push_back({"glide", [](float t) { SynthFrame s; s.root = {0, 1.2f * t}; return s; }, 4.0f, ActionLabel::Stand});
  cases.push_back({"run by speed", [](float t) { SynthFrame s; s.root = {0, 3.0f * t}; s.stride_hz = 1.5f; return s; }, 3.0f,
                   ActionLabel::Run});
  // Hops: the whole body 15 cm up for 0.15 s of every 0.5 s (30 % flight) at a jogging pace.
  cases.push_back({"run by flight", [](float t) {
                     SynthFrame s;
                     s.root = {0, 1.3f * t};
                     s.stride_hz = 1;
                     s.lift = std::fmod(t, 0.5f) < 0.15f ? 0.15f : 0.0f;
                     return s;
                   }, 4.0f, ActionLabel::Run});
  cases.push_back({"walk back", [](float t) { SynthFrame s; s.root = {0, -1.0f * t}; s.stride_hz = 1; return s; }, 4.0f,
                   ActionLabel::WalkBack});
  // Diagonally forward-left: +X is the left of a body facing +Z.
  cases.push_back({"walk left", [](float t) { SynthFrame s; s.root = {0.7f * t, 0.7f * t}; s.stride_hz = 1; return s; }, 4.0f,
                   ActionLabel::WalkLeft});
  cases.push_back({"walk right", [](float t) { SynthFrame s; s.root = {-0.7f * t, 0.7f * t}; s.stride_hz = 1; return s; }, 4.0f,
                   ActionLabel::WalkRight});
  // Walks forward, turning 90 degrees to the left (counter-clockwise from above) on the way.
  cases.push_back({"turn left", [](float t) { SynthFrame s; s.root = {0, 1.0f * t}; s.stride_hz = 1; s.yaw_deg = 90.0f * ramp(t, 5.0f); return s; },
                   5.0f, ActionLabel::TurnLeft});
  cases.push_back({"turn right", [](float t) { SynthFrame s; s.root = {0, 1.0f * t}; s.stride_hz = 1; s.yaw_deg = -90.0f * ramp(t, 5.0f); return s; },
                   5.0f, ActionLabel::TurnRight});
  cases.push_back({"turn on the spot", [](float t) { SynthFrame s; s.yaw_deg = 180.0f * ramp(t, 4.0f); return s; }, 4.0f,
                   ActionLabel::TurnLeft});
  cases.push_back({"raise right", [](float t) {
                     SynthFrame s;
                     if (t > 0.5f) s.right_wrist = &kRightUp;
                     return s;
                   }, 3.0f, ActionLabel::RaiseRight});
  cases.push_back({"raise left", [](float t) {
                     SynthFrame s;
                     if (t > 0.5f) s.left_wrist = &kLeftUp;
                     return s;
                   }, 3.0f, ActionLabel::RaiseLeft});
  cases.push_back({"raise both", [](float t) {
                     SynthFrame s;
                     if (t > 0.5f) s.left_wrist = &kLeftUp, s.right_wrist = &kRightUp;
                     return s;
                   }, 3.0f, ActionLabel::RaiseBoth});
  // Waving: the raised right wrist sweeps +-15 cm sideways at 2 Hz.
  cases.push_back({"wave right", [](float t) {
                     static thread_local glm::vec3 w;
                     SynthFrame s;
                     if (t > 0.5f) {
                       w = kRightUp + glm::vec3(0.15f * std::sin(2 * kPi * 2.0f * t), 0, 0);
                       s.right_wrist = &w;
                     }
                     return s;
                   }, 4.0f, ActionLabel::WaveRight});
  cases.push_back({"wave both", [](float t) {
                     static thread_local glm::vec3 r, l;
                     SynthFrame s;
                     if (t > 0.5f) {
                       r = kRightUp + glm::vec3(0.15f * std::sin(2 * kPi * 2.0f * t), 0, 0);
                       l = kLeftUp + glm::vec3(0.15f * std::sin(2 * kPi * 2.0f * t), 0, 0);
                       s.right_wrist = &r, s.left_wrist = &l;
                     }
                     return s;
                   }, 4.0f, ActionLabel::WaveBoth});
  return cases;
}

TEST(MotionDescriptors, SyntheticMotionsGetTheirLabelsAtAnyRateAndMirrored) {
  for (const SynthCase& c : synth_cases()) {
    for (const float fps : {20.0f, 12.5f, 60.0f}) {
      SCOPED_TRACE(std::string(c.name) + " at " + std::to_string(fps) + " fps");
      const JointMotion m = synth(c.seconds, fps, c.at);
      EXPECT_STREQ(action_label_name(label_of(m)), action_label_name(c.expected));
      EXPECT_STREQ(action_label_name(label_of(mirrored(m))), action_label_name(mirrored_label(c.expected)));
    }
  }
}

TEST(MotionDescriptors, SyntheticNumbersFollowTheConventions) {
  // Straight walk at 1.2 m/s for 4 s: 4.8 m, less the smoothing at the two ends (1 frame each).
  // The legs swing at 1 Hz: two steps a second, the first lead not counted.
  const MotionDescriptors walk =
      describe(synth(4.0f, 20.0f, [](float t) { SynthFrame s; s.root = {0, 1.2f * t}; s.stride_hz = 1; return s; }));
  EXPECT_EQ(walk.frames, 81);
  EXPECT_FLOAT_EQ(walk.duration_s, 4.0f);
  EXPECT_NEAR(walk.forward_m, 4.8f, 0.15f);
  EXPECT_NEAR(walk.left_m, 0.0f, 1e-4f);
  EXPECT_NEAR(walk.max_speed_mps, 1.2f, 1e-3f);
  EXPECT_NEAR(walk.mean_speed_mps, 1.2f, 0.05f);
  EXPECT_NEAR(walk.turn_deg, 0.0f, 1e-3f);
  EXPECT_EQ(walk.airborne_fraction, 0.0f);
  EXPECT_GE(walk.cadence_spm, 105.0f);
  EXPECT_LE(walk.cadence_spm, 120.0f);
  const MotionDescriptors glide = describe(synth(4.0f, 20.0f, [](float t) { SynthFrame s; s.root = {0, 1.2f * t}; return s; }));
  EXPECT_EQ(glide.cadence_spm, 0.0f);  // the feet never swap: gliding, not stepping
  EXPECT_NEAR(glide.forward_m, walk.forward_m, 1e-4f);

  // +X is the left of a body facing +Z.
  const MotionDescriptors left = describe(synth(4.0f, 20.0f, [](float t) { SynthFrame s; s.root = {1.0f * t, 0}; return s; }));
  EXPECT_NEAR(left.left_m, 4.0f, 0.15f);
  EXPECT_NEAR(left.forward_m, 0.0f, 1e-4f);

  // Turning left is positive and exact once the facing windows see still poses.
  const MotionDescriptors turn = describe(synth(5.0f, 20.0f, [](float t) { SynthFrame s; s.yaw_deg = 120.0f * ramp(t, 5.0f); return s; }));
  EXPECT_NEAR(turn.turn_deg, 120.0f, 0.01f);
  // Past 180 degrees the facing is unwrapped, not folded back.
  const MotionDescriptors spin = describe(synth(6.0f, 20.0f, [](float t) { SynthFrame s; s.yaw_deg = -400.0f * ramp(t, 6.0f); return s; }));
  EXPECT_NEAR(spin.turn_deg, -400.0f, 0.01f);

  // Both feet 15 cm up for 0.15 s of every 0.5 s: 3 of every 10 frames at 20 fps.
  const MotionDescriptors hop = describe(synth(4.0f, 20.0f, [](float t) {
    SynthFrame s;
    s.lift = std::fmod(t + 1e-4f, 0.5f) < 0.15f ? 0.15f : 0.0f;
    return s;
  }));
  EXPECT_NEAR(hop.airborne_fraction, 0.3f, 0.02f);

  // A hand held over the head from 0.5 s on, and the same hand waving.
  static const glm::vec3 up{-0.25f, 1.85f, 0.05f};
  const MotionDescriptors raise = describe(synth(3.0f, 20.0f, [](float t) {
    SynthFrame s;
    if (t > 0.5f) s.right_wrist = &up;
    return s;
  }));
  EXPECT_NEAR(raise.right_wrist.above_head_fraction, 50.0f / 61.0f, 1e-4f);
  EXPECT_NEAR(raise.right_wrist.above_shoulder_fraction, 50.0f / 61.0f, 1e-4f);
  EXPECT_NEAR(raise.right_wrist.height_range_m, 0.95f, 1e-4f);
  EXPECT_EQ(raise.right_wrist.lateral_swings, 0);
  EXPECT_TRUE(raise.right_wrist.raised);
  EXPECT_FALSE(raise.right_wrist.waving);
  EXPECT_FALSE(raise.left_wrist.raised);
  EXPECT_EQ(raise.left_wrist.above_shoulder_fraction, 0.0f);

  const MotionDescriptors wave = describe(synth(4.0f, 20.0f, [](float t) {
    static thread_local glm::vec3 w;
    SynthFrame s;
    if (t > 0.5f) {
      w = up + glm::vec3(0.15f * std::sin(2 * kPi * 2.0f * t), 0, 0);
      s.right_wrist = &w;
    }
    return s;
  }));
  // 3.5 s at 2 Hz: 14 reversals, the first excursion of each raise not counted.
  EXPECT_GE(wave.right_wrist.lateral_swings, 12);
  EXPECT_LE(wave.right_wrist.lateral_swings, 14);
  EXPECT_TRUE(wave.right_wrist.waving);
}

TEST(MotionDescriptors, LabelNamesAndMirrorsAreConsistent) {
  for (int i = 0; i <= static_cast<int>(ActionLabel::RaiseBoth); ++i) {
    const auto label = static_cast<ActionLabel>(i);
    EXPECT_EQ(mirrored_label(mirrored_label(label)), label);
    std::string name = action_label_name(label), swapped = action_label_name(mirrored_label(label));
    const auto swap = [](std::string s) {
      if (const auto p = s.find("left"); p != std::string::npos) return s.replace(p, 4, "right");
      if (const auto p = s.find("right"); p != std::string::npos) return s.replace(p, 5, "left");
      return s;
    };
    EXPECT_EQ(swap(name), swapped);
  }
}

// ---------------------------------------------------------------------------------------------
// Real data.

TEST(MotionDescriptors, HumanML3D012314IsATennisServeNotALocomotion) {
  T2M_REQUIRE_SHARED("data/humanml3d/new_joints/012314.npy");
  // Eyes Japan 'tennis first service': steps 2.3 m sideways and back, then serves with both arms
  // over the head (the toss and the racket) for a moment.
  for (const char* file : {"data/humanml3d/new_joints/012314.npy", "data/humanml3d/new_joint_vecs/012314.npy"}) {
    SCOPED_TRACE(file);
    const LoadedMotion m = load_motion(test::shared_path(file));
    const MotionDescriptors d = describe(m.joints, file);
    EXPECT_GT(d.path_length_m, 4.0f);
    EXPECT_LT(std::hypot(d.forward_m, d.left_m), 0.2f);
    EXPECT_GT(d.left_wrist.above_head_fraction, 0.0f);
    EXPECT_GT(d.right_wrist.above_head_fraction, 0.0f);
    EXPECT_GT(d.right_wrist.height_range_m, 1.0f);
    EXPECT_FALSE(d.left_wrist.waving || d.right_wrist.waving);
    EXPECT_STREQ(action_label_name(classify_action(d)), "stand");
  }
}

// Bandai-Namco content -> the label the classifier must give (contents with no label of ours,
// bow, kick, punch, dance, ..., are left out).
const std::map<std::string, ActionLabel>& expected_labels() {
  static const std::map<std::string, ActionLabel> m = {
      {"walk", ActionLabel::Walk},
      {"run", ActionLabel::Run},
      {"dash", ActionLabel::Run},
      {"walk-back", ActionLabel::WalkBack},
      {"walk-left", ActionLabel::WalkLeft},
      {"walk-right", ActionLabel::WalkRight},
      {"walk-turn-left", ActionLabel::TurnLeft},
      {"walk-turn-right", ActionLabel::TurnRight},
      {"wave-right-hand", ActionLabel::WaveRight},
      {"wave-left-hand", ActionLabel::WaveLeft},
      {"wave-both-hands", ActionLabel::WaveBoth},
      {"raise-up-right-hand", ActionLabel::RaiseRight},
      {"raise-up-left-hand", ActionLabel::RaiseLeft},
      {"raise-up-both-hands", ActionLabel::RaiseBoth},
  };
  return m;
}

// "dataset-2_wave-left-hand_feminine_022.bvh.gz" -> "wave-left-hand" (contents have no '_').
std::string content_of(const fs::path& file) {
  const std::string name = file.filename().string();
  const auto a = name.find('_'), b = name.find('_', a + 1);
  return a == std::string::npos || b == std::string::npos ? "" : name.substr(a + 1, b - a - 1);
}

// The minimum fraction of clips the classifier must label as their content. Measured over all
// 2,706 clips of these contents: 0.99-1.00 for raises, turns, walks and walk-back/right, 0.93 for
// run, 0.73 for walk-left (15 clips; four drift only 10-20 degrees off the facing), 0.87 for waves
// (every "feminine" wave holds the wrist still at the shoulder and waves the hand alone, which
// the 22 joints do not see: it reads as a raise).
float required_accuracy(const std::string& content) {
  if (content == "walk-left") return 0.6f;
  if (content.rfind("wave-", 0) == 0) return 0.8f;
  return 0.9f;
}

TEST(MotionDescriptors, BandaiNamcoClipsGetTheirContentLabelAndMirrorsSwapSides) {
  T2M_REQUIRE_SHARED("data/bandai-namco/dataset-2/data");
  T2M_REQUIRE_SHARED("data/bandai-namco/dataset-1/data");
  // Every clip of these contents (2,706; about 8 s on 2 loaded cores).
  std::map<std::string, std::vector<fs::path>> by_content;
  for (const char* dir : {"data/bandai-namco/dataset-1/data", "data/bandai-namco/dataset-2/data"})
    for (const auto& e : fs::directory_iterator(test::shared_path(dir)))
      if (is_bvh_path(e.path()) && expected_labels().count(content_of(e.path())))
        by_content[content_of(e.path())].push_back(e.path());
  ASSERT_EQ(by_content.size(), expected_labels().size());

  int total = 0, correct = 0, mirror_total = 0, mirror_consistent = 0, processed = 0, processed_same = 0;
  std::printf("%-22s %6s %8s %8s  most common wrong label\n", "content", "clips", "correct", "mirror");
  for (auto& [content, files] : by_content) {
    std::sort(files.begin(), files.end());
    const ActionLabel expected = expected_labels().at(content);
    int n = 0, ok = 0, mirror_ok = 0;
    std::map<std::string, int> wrong;
    for (std::size_t i = 0; i < files.size(); ++i) {
      const LoadedMotion m = load_motion(files[i]);
      const ActionLabel got = label_of(m.joints);
      if (i % 8 == 0) {  // every 8th clip also as the model sees it
        ++processed;
        processed_same += label_of(through_features(m.joints)) == got;
      }
      const ActionLabel got_mirror = label_of(mirrored(m.joints));
      ++n;
      ok += got == expected;
      if (got != expected) ++wrong[action_label_name(got)];
      // The mirror gets the mirrored label of the original, right or wrong: the rules are exactly
      // symmetric; and it is correct as often as the original.
      mirror_consistent += got_mirror == mirrored_label(got);
      mirror_ok += got_mirror == mirrored_label(expected);
      ++mirror_total;
    }
    std::string worst = "-";
    int worst_n = 0;
    for (const auto& [label, count] : wrong)
      if (count > worst_n) worst = label, worst_n = count;
    std::printf("%-22s %6d %7.1f%% %7.1f%%  %s%s\n", content.c_str(), n, 100.0 * ok / n, 100.0 * mirror_ok / n,
                worst.c_str(), worst_n ? (" (" + std::to_string(worst_n) + ")").c_str() : "");
    EXPECT_GE(static_cast<float>(ok) / n, required_accuracy(content)) << content;
    EXPECT_GE(static_cast<float>(mirror_ok) / n, required_accuracy(content)) << content << " mirrored";
    total += n;
    correct += ok;
  }
  std::printf("overall: %d of %d clips (%.1f %%); mirrors consistent: %d of %d\n", correct, total,
              100.0 * correct / total, mirror_consistent, mirror_total);
  EXPECT_GE(static_cast<float>(correct) / total, 0.9f);
  EXPECT_EQ(mirror_consistent, mirror_total);
  std::printf("same label through process_file + recover_from_ric: %d of %d\n", processed_same, processed);
  EXPECT_GE(static_cast<float>(processed_same) / processed, 0.97f);
}

}  // namespace
}  // namespace t2m
