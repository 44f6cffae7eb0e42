#include "skeleton/transitions.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include "skeleton/error.h"

namespace t2m {

namespace {

void check_motion(const JointMotion* m, const std::string& source, const std::string& field) {
  if (m == nullptr) fail(source, field, "no motion");
  if (m->num_joints < 1 || m->num_frames < 0 ||
      m->positions.size() != static_cast<std::size_t>(m->num_frames) * static_cast<std::size_t>(m->num_joints))
    fail(source, field, "positions do not hold frames x joints values");
  for (const glm::vec3& p : m->positions)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) fail(source, field, "a position is not finite");
}

}  // namespace

std::vector<double> frame_jerk(const JointMotion& m) {
  std::vector<double> out;
  for (int t = 0; t + 3 < m.num_frames; ++t) {
    double worst = 0.0;
    for (int j = 0; j < m.num_joints; ++j) {
      const glm::dvec3 a(m.at(t, j)), b(m.at(t + 1, j)), c(m.at(t + 2, j)), d(m.at(t + 3, j));
      worst = std::max(worst, glm::length(d - 3.0 * c + 3.0 * b - a));
    }
    out.push_back(worst);
  }
  return out;
}

void TransitionJerkJob::validate() const {
  if (windows.empty()) fail(source, "windows", "no boundary to measure");
  if (window < 2 || window % 2 != 0) fail(source, "window", std::to_string(window) + " frames: give an even number >= 2");
  if (!std::isfinite(real_jerk) || real_jerk < 0.0) fail(source, "real_jerk", "must be finite and >= 0");
  for (std::size_t i = 0; i < windows.size(); ++i) {
    const std::string field = "windows[" + std::to_string(i) + "]";
    check_motion(windows[i].joints, source, field);
    const int b = windows[i].boundary, frames = windows[i].joints->num_frames;
    if (b - window / 2 < 0 || b + window / 2 + 3 > frames)
      fail(source, field, "a window of " + std::to_string(window) + " frames around frame " + std::to_string(b) +
                              " does not fit a motion of " + std::to_string(frames) + " frames");
  }
}

TransitionJerk TransitionJerkJob::run() const {
  validate();
  TransitionJerk r;
  r.curve.assign(static_cast<std::size_t>(window), 0.0);
  for (const TransitionWindow& w : windows) {
    const std::vector<double> jerk = frame_jerk(*w.joints);
    for (int k = 0; k < window; ++k) r.curve[static_cast<std::size_t>(k)] += jerk[static_cast<std::size_t>(w.boundary - window / 2 + k)];
  }
  for (double& v : r.curve) v /= static_cast<double>(windows.size());
  r.peak_jerk = *std::max_element(r.curve.begin(), r.curve.end());
  for (double v : r.curve) r.area_under_jerk += std::abs(v - real_jerk);
  return r;
}

void MeanJerkJob::validate() const {
  if (motions.empty()) fail(source, "motions", "no motion");
  bool any = false;
  for (std::size_t i = 0; i < motions.size(); ++i) {
    check_motion(motions[i], source, "motions[" + std::to_string(i) + "]");
    any = any || motions[i]->num_frames >= 4;
  }
  if (!any) fail(source, "motions", "no motion has the 4 frames a jerk needs");
}

double MeanJerkJob::run() const {
  validate();
  double sum = 0.0;
  std::size_t count = 0;
  for (const JointMotion* m : motions)
    for (double v : frame_jerk(*m)) {
      sum += v;
      ++count;
    }
  return sum / static_cast<double>(count);
}

std::vector<glm::vec3> pose_in_body_frame(const JointMotion& m, int frame, const SkeletonDef& skeleton) {
  const auto& f = skeleton.face_joints;  // r_hip, l_hip, r_shoulder, l_shoulder
  const glm::vec3 across = (m.at(frame, f[0]) - m.at(frame, f[1])) + (m.at(frame, f[2]) - m.at(frame, f[3]));
  glm::vec2 fwd(across.z, -across.x);  // cross(+Y, across), as process_file
  const float len = glm::length(fwd);
  fwd = len > 1e-8f ? fwd / len : glm::vec2(0.0f, 1.0f);
  // Rotation about +Y taking fwd (x, z) to +Z.
  const float c = fwd.y, s = fwd.x;
  const glm::vec3 root = m.at(frame, 0);
  std::vector<glm::vec3> out(static_cast<std::size_t>(m.num_joints));
  for (int j = 0; j < m.num_joints; ++j) {
    const glm::vec3 d = m.at(frame, j) - glm::vec3(root.x, 0.0f, root.z);
    out[static_cast<std::size_t>(j)] = glm::vec3(c * d.x - s * d.z, d.y, s * d.x + c * d.z);
  }
  return out;
}

namespace {

double mean_distance(const std::vector<glm::vec3>& a, const std::vector<glm::vec3>& b) {
  double sum = 0.0;
  for (std::size_t j = 0; j < a.size(); ++j) sum += glm::length(glm::dvec3(a[j]) - glm::dvec3(b[j]));
  return sum / static_cast<double>(a.size());
}

double quantile_of(std::vector<double>& v, double q) {
  const std::size_t rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  const std::size_t at = std::min(v.size() - 1, rank == 0 ? 0 : rank - 1);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(at), v.end());
  return v[at];
}

}  // namespace

void FrameStepLimitsJob::validate() const {
  if (skeleton == nullptr) fail(source, "skeleton", "no skeleton");
  if (!(quantile > 0.0 && quantile <= 1.0)) fail(source, "quantile", "must lie in (0, 1]");
  if (motions.empty()) fail(source, "motions", "no motion");
  bool any = false;
  for (std::size_t i = 0; i < motions.size(); ++i) {
    const std::string field = "motions[" + std::to_string(i) + "]";
    check_motion(motions[i], source, field);
    if (motions[i]->num_joints != skeleton->num_joints)
      fail(source, field, std::to_string(motions[i]->num_joints) + " joints for a skeleton of " +
                              std::to_string(skeleton->num_joints));
    any = any || motions[i]->num_frames >= 2;
  }
  if (!any) fail(source, "motions", "no motion has 2 frames");
}

FrameStepLimits FrameStepLimitsJob::run() const {
  validate();
  const int joints = skeleton->num_joints;
  std::vector<std::vector<double>> steps(static_cast<std::size_t>(joints));
  std::vector<double> poses;
  for (const JointMotion* m : motions) {
    std::vector<glm::vec3> prev;
    for (int t = 0; t < m->num_frames; ++t) {
      std::vector<glm::vec3> pose = pose_in_body_frame(*m, t, *skeleton);
      if (t > 0) {
        for (int j = 0; j < joints; ++j)
          steps[static_cast<std::size_t>(j)].push_back(glm::length(glm::dvec3(m->at(t, j)) - glm::dvec3(m->at(t - 1, j))));
        poses.push_back(mean_distance(pose, prev));
      }
      prev = std::move(pose);
    }
  }
  FrameStepLimits out;
  for (auto& s : steps) out.joint.push_back(quantile_of(s, quantile));
  out.pose = quantile_of(poses, quantile);
  return out;
}

void BoundaryContinuityJob::validate() const {
  if (skeleton == nullptr) fail(source, "skeleton", "no skeleton");
  check_motion(joints, source, "joints");
  if (joints->num_joints != skeleton->num_joints) fail(source, "joints", "joint count differs from the skeleton's");
  if (limits == nullptr || limits->joint.size() != static_cast<std::size_t>(skeleton->num_joints))
    fail(source, "limits", "one limit per joint needed");
  for (double l : limits->joint)
    if (!(l > 0.0)) fail(source, "limits", "every joint limit must be positive");
  if (!(limits->pose > 0.0)) fail(source, "limits", "the pose limit must be positive");
  if (rest_pose == nullptr || rest_pose->size() != static_cast<std::size_t>(skeleton->num_joints))
    fail(source, "rest_pose", "one rest position per joint needed");
  for (int b : boundaries)
    if (b < 1 || b >= joints->num_frames)
      fail(source, "boundaries", "frame " + std::to_string(b) + " is not inside 1.." + std::to_string(joints->num_frames - 1));
}

std::vector<BoundaryCheck> BoundaryContinuityJob::run() const {
  validate();
  std::vector<BoundaryCheck> out;
  for (int b : boundaries) {
    BoundaryCheck c;
    c.boundary = b;
    for (int j = 0; j < joints->num_joints; ++j) {
      const double step = glm::length(glm::dvec3(joints->at(b, j)) - glm::dvec3(joints->at(b - 1, j)));
      const double ratio = step / limits->joint[static_cast<std::size_t>(j)];
      if (ratio > c.worst_ratio) {
        c.worst_ratio = ratio;
        c.worst_joint = j;
      }
    }
    c.jump = c.worst_ratio > 1.0;
    const double before = mean_distance(pose_in_body_frame(*joints, b - 1, *skeleton), *rest_pose);
    const double after = mean_distance(pose_in_body_frame(*joints, b, *skeleton), *rest_pose);
    c.towards_rest = before - after;
    c.snap = c.towards_rest > limits->pose;
    out.push_back(c);
  }
  return out;
}

}  // namespace t2m
