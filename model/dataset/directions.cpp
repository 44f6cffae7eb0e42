#include "model/dataset/directions.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include "skeleton/error.h"

namespace t2m::dataset {
namespace {

// SMPL joint ids (docs/official_t2m.md §6.2).
constexpr int kPelvis = 0, kLeftHip = 1, kRightHip = 2, kLeftShoulder = 16, kRightShoulder = 17;
constexpr int kLeftWrist = 20, kRightWrist = 21;
constexpr float kPi = 3.14159265358979f;

// Unit vector on the ground towards the body's left at one frame.
glm::vec2 left_axis(const JointMotion& m, int f) {
  const glm::vec3 across = (m.at(f, kLeftHip) - m.at(f, kRightHip)) + (m.at(f, kLeftShoulder) - m.at(f, kRightShoulder));
  glm::vec2 v(across.x, across.z);
  const float n = glm::length(v);
  return n > 1e-8f ? v / n : glm::vec2(1, 0);
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

}  // namespace

MotionDirections probe_directions(const JointMotion& m) {
  if (m.num_joints != 22) fail("", "joints", "direction probe needs 22 SMPL joints, got " + std::to_string(m.num_joints));
  if (m.num_frames < 1) fail("", "joints", "no frames");
  MotionDirections d;
  const glm::vec2 left0 = left_axis(m, 0);
  // Y up: facing = up x across; on the ground that is the left axis turned by -90 degrees.
  const glm::vec2 fwd0(-left0.y, left0.x);
  const glm::vec3 disp = m.at(m.num_frames - 1, kPelvis) - m.at(0, kPelvis);
  const glm::vec2 g(disp.x, disp.z);
  d.forward_m = glm::dot(g, fwd0);
  d.left_m = glm::dot(g, left0);
  // Facing of frame f as an angle in the frame-0 axes: positive when it has turned towards the
  // frame-0 left.
  const auto heading = [&](int f) {
    const glm::vec2 l = left_axis(m, f);
    return std::atan2(glm::dot(glm::vec2(-l.y, l.x), left0), glm::dot(glm::vec2(-l.y, l.x), fwd0));
  };
  float prev = heading(0), total = 0;
  for (int f = 1; f < m.num_frames; ++f) {
    const float h = heading(f);
    float delta = h - prev;
    while (delta > kPi) delta -= 2 * kPi;
    while (delta < -kPi) delta += 2 * kPi;
    total += delta;
    prev = h;
  }
  d.turn_deg = total * 180.0f / kPi;
  const auto rise = [&](int wrist) {
    float lo = 1e9f, hi = -1e9f;
    for (int f = 0; f < m.num_frames; ++f) {
      const float y = m.at(f, wrist).y - m.at(f, kPelvis).y;
      lo = std::min(lo, y);
      hi = std::max(hi, y);
    }
    return hi - lo;
  };
  d.left_hand_rise_m = rise(kLeftWrist);
  d.right_hand_rise_m = rise(kRightWrist);
  return d;
}

std::string content_from_motion(const std::string& label, const MotionDirections& d, const DirectionThresholds& t) {
  if (label == "walk-left" || label == "walk-right") {
    if (std::fabs(d.left_m) < t.min_drift_m) return "walk";
    return d.left_m > 0 ? "walk-left" : "walk-right";
  }
  if (label == "walk-turn-left" || label == "walk-turn-right") {
    if (std::fabs(d.turn_deg) < t.min_turn_deg) return "walk";
    return d.turn_deg > 0 ? "walk-turn-left" : "walk-turn-right";
  }
  for (const std::string stem : {"wave-", "raise-up-"}) {
    if (label.compare(0, stem.size(), stem) != 0) continue;
    if (!(ends_with(label, "left-hand") || ends_with(label, "right-hand") || ends_with(label, "both-hands"))) continue;
    const float l = d.left_hand_rise_m, r = d.right_hand_rise_m;
    if (std::max(l, r) < t.min_hand_rise_m) return label;  // too small to tell: trust the label
    if (l > t.dominance * r) return stem + "left-hand";
    if (r > t.dominance * l) return stem + "right-hand";
    return stem + "both-hands";
  }
  return label;
}

}  // namespace t2m::dataset
