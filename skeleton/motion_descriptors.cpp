#include "skeleton/motion_descriptors.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include "skeleton/error.h"

namespace t2m {
namespace {

// SMPL joint ids (skeleton_def.h order).
constexpr int kPelvis = 0, kLeftHip = 1, kRightHip = 2, kLeftAnkle = 7, kRightAnkle = 8;
constexpr int kLeftFoot = 10, kRightFoot = 11, kHead = 15, kLeftShoulder = 16, kRightShoulder = 17;
constexpr int kLeftWrist = 20, kRightWrist = 21;
constexpr int kJoints = 22;
constexpr float kPi = 3.14159265358979f;
constexpr float kDegrees = 180.0f / kPi;
// Below this pelvis ground speed the way it moves is noise; steps are then measured along the facing.
constexpr float kMovingSpeedMps = 0.2f;

float wrap_angle(float a) {
  while (a > kPi) a -= 2 * kPi;
  while (a < -kPi) a += 2 * kPi;
  return a;
}

// Frames in a window of `seconds`, at least 1.
int window_frames(float seconds, float fps) { return std::max(1, static_cast<int>(std::lround(seconds * fps))); }

// Facing angle of every frame about +Y, unwrapped (continuous across +-180 degrees): 0 faces +Z,
// +90 degrees faces +X, which is the left of a body facing +Z (Y up, right-handed).
std::vector<float> unwrapped_headings(const JointMotion& m) {
  std::vector<float> out(m.num_frames);
  float prev_raw = 0.0f;
  for (int f = 0; f < m.num_frames; ++f) {
    const glm::vec3 across = (m.at(f, kRightHip) - m.at(f, kLeftHip)) + (m.at(f, kRightShoulder) - m.at(f, kLeftShoulder));
    // forward = cross(+Y, across) = (across.z, 0, -across.x), as process_file.
    const glm::vec2 fwd(across.z, -across.x);
    // A degenerate across vector (all four joints on one vertical line) keeps the last facing.
    const float raw = glm::length(fwd) > 1e-6f ? std::atan2(fwd.x, fwd.y) : prev_raw;
    out[f] = f == 0 ? raw : out[f - 1] + wrap_angle(raw - prev_raw);
    prev_raw = raw;
  }
  return out;
}

float mean(const std::vector<float>& v, int begin, int end) {
  double s = 0.0;
  for (int i = begin; i < end; ++i) s += v[i];
  return static_cast<float>(s / (end - begin));
}

// Unit ground vectors of a heading: forward and the body's left (forward turned by +90 degrees).
glm::vec2 forward_of(float heading) { return {std::sin(heading), std::cos(heading)}; }
glm::vec2 left_of(float heading) { return {std::cos(heading), -std::sin(heading)}; }
glm::vec2 ground(const glm::vec3& p) { return {p.x, p.z}; }

// Centred moving average over 2 * half + 1 frames, the window cut at the clip's ends.
template <class T>
std::vector<T> smoothed(const std::vector<T>& v, int half) {
  const int n = static_cast<int>(v.size());
  std::vector<T> out(n);
  for (int i = 0; i < n; ++i) {
    const int b = std::max(0, i - half), e = std::min(n - 1, i + half);
    T s(0.0f);
    for (int k = b; k <= e; ++k) s += v[k];
    out[i] = s / static_cast<float>(e - b + 1);
  }
  return out;
}

// Reversals of a signal that each undo at least `amplitude` of the previous excursion, counted only
// over runs of frames where `active` holds (a new run starts afresh).
int count_reversals(const std::vector<float>& x, const std::vector<char>& active, float amplitude) {
  int count = 0, dir = 0;
  float lo = 0, hi = 0, extreme = 0;
  bool in_run = false;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!active[i]) {
      in_run = false;
      continue;
    }
    const float v = x[i];
    if (!in_run) {
      in_run = true;
      dir = 0;
      lo = hi = v;
      continue;
    }
    if (dir == 0) {  // the first excursion sets the direction; it is not a reversal
      lo = std::min(lo, v);
      hi = std::max(hi, v);
      if (v - lo >= amplitude) dir = +1, extreme = v;
      else if (hi - v >= amplitude) dir = -1, extreme = v;
    } else if (dir > 0) {
      if (v > extreme) extreme = v;
      else if (extreme - v >= amplitude) ++count, dir = -1, extreme = v;
    } else {
      if (v < extreme) extreme = v;
      else if (v - extreme >= amplitude) ++count, dir = +1, extreme = v;
    }
  }
  return count;
}

WristDescriptors describe_wrist(const JointMotion& m, const std::vector<float>& headings, int wrist, int shoulder,
                                const DescriptorSettings& s) {
  WristDescriptors w;
  const int frames = m.num_frames;
  int above_head = 0, above_shoulder = 0, lifted = 0;
  float lo = 1e30f, hi = -1e30f;
  std::vector<char> raised(frames);
  std::vector<float> lateral(frames);  // wrist offset from the shoulder along the body's left
  for (int f = 0; f < frames; ++f) {
    const glm::vec3 p = m.at(f, wrist);
    above_head += p.y > m.at(f, kHead).y;
    above_shoulder += p.y > m.at(f, shoulder).y;
    raised[f] = p.y >= m.at(f, shoulder).y - s.raised_margin_m;
    lifted += raised[f];
    const float h = p.y - m.at(f, kPelvis).y;
    lo = std::min(lo, h);
    hi = std::max(hi, h);
    lateral[f] = glm::dot(ground(p - m.at(f, shoulder)), left_of(headings[f]));
  }
  w.above_head_fraction = static_cast<float>(above_head) / frames;
  w.above_shoulder_fraction = static_cast<float>(above_shoulder) / frames;
  w.raised_fraction = static_cast<float>(lifted) / frames;
  w.height_range_m = hi - lo;
  // About 0.15 s of smoothing removes the jitter of generated motions without flattening a 2-3 Hz wave.
  w.lateral_swings = count_reversals(smoothed(lateral, window_frames(0.05f, m.fps)), raised, s.swing_amplitude_m);
  const float needed = std::min(s.min_raised_fraction * frames, s.min_raised_s * m.fps);
  w.raised = lifted > 0 && static_cast<float>(lifted) >= needed;
  w.waving = w.raised && w.lateral_swings >= s.min_wave_swings;
  return w;
}

}  // namespace

void MotionDescriptorsJob::validate() const {
  if (!joints) fail(source, "joints", "no motion given");
  const JointMotion& m = *joints;
  if (m.num_joints != kJoints)
    fail(source, "joints", "motion descriptors need the 22 SMPL joints of HumanML3D, got " + std::to_string(m.num_joints));
  if (m.num_frames < 2) fail(source, "frames", "need at least 2 frames, got " + std::to_string(m.num_frames));
  if (!std::isfinite(m.fps) || m.fps <= 0.0f) fail(source, "fps", "must be a positive number, got " + std::to_string(m.fps));
  if (m.positions.size() != static_cast<std::size_t>(m.num_frames) * m.num_joints)
    fail(source, "positions", "holds " + std::to_string(m.positions.size()) + " joints, expected frames x joints = " +
                                  std::to_string(static_cast<std::size_t>(m.num_frames) * m.num_joints));
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    const glm::vec3& p = m.positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      fail(source, "positions", "non-finite value at frame " + std::to_string(i / m.num_joints) + ", joint " +
                                    std::to_string(i % m.num_joints));
  }
}

MotionDescriptors MotionDescriptorsJob::run() const {
  validate();
  const JointMotion& m = *joints;
  const DescriptorSettings& s = settings;
  const int frames = m.num_frames;
  MotionDescriptors d;
  d.frames = frames;
  d.fps = m.fps;
  d.duration_s = (frames - 1) / m.fps;

  // Facing: averaged over a short window at each end so that the sway of a step is not a turn.
  const std::vector<float> headings = unwrapped_headings(m);
  const int k = std::min(window_frames(s.facing_window_s, m.fps), std::max(1, frames / 2));
  const float h0 = mean(headings, 0, k), h1 = mean(headings, frames - k, frames);
  d.turn_deg = (h1 - h0) * kDegrees;

  // Pelvis on the ground.
  std::vector<glm::vec2> root(frames);
  for (int f = 0; f < frames; ++f) root[f] = ground(m.at(f, kPelvis));
  const std::vector<glm::vec2> smooth_root = smoothed(root, window_frames(s.speed_window_s, m.fps) / 2);
  for (int f = 1; f < frames; ++f) d.path_length_m += glm::length(smooth_root[f] - smooth_root[f - 1]);
  d.mean_speed_mps = d.path_length_m / d.duration_s;
  const int n = std::min(frames - 1, window_frames(s.speed_window_s, m.fps));
  for (int f = 0; f + n < frames; ++f)
    d.max_speed_mps = std::max(d.max_speed_mps, glm::length(root[f + n] - root[f]) * m.fps / n);
  const glm::vec2 disp = smooth_root[frames - 1] - smooth_root[0];
  d.forward_m = glm::dot(disp, forward_of(h0));
  d.left_m = glm::dot(disp, left_of(h0));

  d.left_wrist = describe_wrist(m, headings, kLeftWrist, kLeftShoulder, s);
  d.right_wrist = describe_wrist(m, headings, kRightWrist, kRightShoulder, s);

  // Feet: heights above each joint's lowest point in the clip (the clip's own floor).
  float ankle_floor = 1e30f, toe_floor = 1e30f;
  for (int f = 0; f < frames; ++f) {
    ankle_floor = std::min({ankle_floor, m.at(f, kLeftAnkle).y, m.at(f, kRightAnkle).y});
    toe_floor = std::min({toe_floor, m.at(f, kLeftFoot).y, m.at(f, kRightFoot).y});
  }
  const auto foot_up = [&](int f, int ankle, int toe) {
    return m.at(f, ankle).y > ankle_floor + s.foot_clearance_m && m.at(f, toe).y > toe_floor + s.foot_clearance_m;
  };
  // Steps: the leading foot along the way the pelvis moves (so that sideways and backward steps
  // count too), or along the facing while it hardly moves.
  const auto travel_direction = [&](int f) {
    const int a = std::max(0, f - 1), b = std::min(frames - 1, f + 1);
    const glm::vec2 v = smooth_root[b] - smooth_root[a];
    const float speed = glm::length(v) * m.fps / (b - a);
    return speed > kMovingSpeedMps ? v / glm::length(v) : forward_of(headings[f]);
  };
  int airborne = 0, steps = 0, leading = 0;  // leading: +1 left foot ahead, -1 right foot ahead
  for (int f = 0; f < frames; ++f) {
    airborne += foot_up(f, kLeftAnkle, kLeftFoot) && foot_up(f, kRightAnkle, kRightFoot);
    const float ahead = glm::dot(ground(m.at(f, kLeftAnkle) - m.at(f, kRightAnkle)), travel_direction(f));
    const int now = ahead > s.step_hysteresis_m / 2 ? 1 : ahead < -s.step_hysteresis_m / 2 ? -1 : 0;
    if (now != 0) {
      steps += leading != 0 && now != leading;
      leading = now;
    }
  }
  d.airborne_fraction = static_cast<float>(airborne) / frames;
  d.cadence_spm = steps / d.duration_s * 60.0f;
  return d;
}

const char* action_label_name(ActionLabel label) {
  switch (label) {
    case ActionLabel::Stand: return "stand";
    case ActionLabel::Walk: return "walk";
    case ActionLabel::Run: return "run";
    case ActionLabel::TurnLeft: return "turn-left";
    case ActionLabel::TurnRight: return "turn-right";
    case ActionLabel::WalkBack: return "walk-back";
    case ActionLabel::WalkLeft: return "walk-left";
    case ActionLabel::WalkRight: return "walk-right";
    case ActionLabel::WaveRight: return "wave-right";
    case ActionLabel::WaveLeft: return "wave-left";
    case ActionLabel::WaveBoth: return "wave-both";
    case ActionLabel::RaiseRight: return "raise-right";
    case ActionLabel::RaiseLeft: return "raise-left";
    case ActionLabel::RaiseBoth: return "raise-both";
  }
  return "stand";
}

ActionLabel mirrored_label(ActionLabel label) {
  switch (label) {
    case ActionLabel::TurnLeft: return ActionLabel::TurnRight;
    case ActionLabel::TurnRight: return ActionLabel::TurnLeft;
    case ActionLabel::WalkLeft: return ActionLabel::WalkRight;
    case ActionLabel::WalkRight: return ActionLabel::WalkLeft;
    case ActionLabel::WaveRight: return ActionLabel::WaveLeft;
    case ActionLabel::WaveLeft: return ActionLabel::WaveRight;
    case ActionLabel::RaiseRight: return ActionLabel::RaiseLeft;
    case ActionLabel::RaiseLeft: return ActionLabel::RaiseRight;
    default: return label;
  }
}

ActionLabel classify_action(const MotionDescriptors& d, const ActionRules& r) {
  const WristDescriptors &lw = d.left_wrist, &rw = d.right_wrist;
  const float travel = std::hypot(d.forward_m, d.left_m);
  if (travel < r.min_travel_m && (lw.raised || rw.raised)) {
    const bool waving = lw.waving || rw.waving;
    if (lw.raised && rw.raised) return waving ? ActionLabel::WaveBoth : ActionLabel::RaiseBoth;
    if (rw.raised) return waving ? ActionLabel::WaveRight : ActionLabel::RaiseRight;
    return waving ? ActionLabel::WaveLeft : ActionLabel::RaiseLeft;
  }
  // Travelling without steps or flight is a glide (a generated motion sliding on the floor): other.
  if (travel >= r.min_travel_m && d.cadence_spm < r.min_cadence_spm && d.airborne_fraction < r.min_run_airborne)
    return ActionLabel::Stand;
  if (std::fabs(d.turn_deg) >= r.min_turn_deg) return d.turn_deg > 0 ? ActionLabel::TurnLeft : ActionLabel::TurnRight;
  if (travel < r.min_travel_m) return ActionLabel::Stand;  // also pacing to and fro (HumanML3D 012314)
  const float direction = std::atan2(d.left_m, d.forward_m) * kDegrees;
  if (std::fabs(direction) > r.min_backwards_deg) return ActionLabel::WalkBack;
  if (std::fabs(direction) > r.min_sideways_deg) return direction > 0 ? ActionLabel::WalkLeft : ActionLabel::WalkRight;
  if (d.airborne_fraction >= r.min_run_airborne || d.mean_speed_mps >= r.min_run_speed_mps) return ActionLabel::Run;
  return ActionLabel::Walk;
}

}  // namespace t2m
