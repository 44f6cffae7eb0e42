#include "skeleton/rig_map.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "skeleton/error.h"
#include "skeleton/skeleton_def.h"

namespace t2m {
namespace {

// Where SMPL puts its spine joints along the pelvis -> neck arc, measured on HumanML3D
// new_joints/000000.npy and 012314.npy (projections 0.215-0.225, 0.481-0.486, 0.572-0.587).
constexpr double kSpine1 = 0.22;
constexpr double kSpine2 = 0.48;
constexpr double kSpine3 = 0.58;
// SMPL collars lie about half-way between spine3 and the shoulder (0.52-0.57 on the same files).
constexpr double kCollar = 0.5;

// The CMU ASF convention: lengths are in units of 1/0.45 inch.
constexpr double kCmuMetresPerUnit = (1.0 / 0.45) * 2.54 / 100.0;
constexpr double kCentimetre = 0.01;

RigJointSource at(const char* joint) { return {{joint}, 0.0}; }
RigJointSource along(std::vector<std::string> path, double fraction) { return {std::move(path), fraction}; }

RigMap bandai_namco() {
  const std::vector<std::string> spine = {"Hips", "Spine", "Chest", "Neck"};
  RigMap m;
  m.name = "bandai-namco";
  m.metres_per_unit = kCentimetre;
  m.joints = {at("Hips"),           at("UpperLeg_L"),       at("UpperLeg_R"),   along(spine, kSpine1),
              at("LowerLeg_L"),     at("LowerLeg_R"),       along(spine, kSpine2), at("Foot_L"),
              at("Foot_R"),         along(spine, kSpine3),  at("Toes_L"),       at("Toes_R"),
              at("Neck"),           at("Shoulder_L"),       at("Shoulder_R"),   at("Head"),
              at("UpperArm_L"),     at("UpperArm_R"),       at("LowerArm_L"),   at("LowerArm_R"),
              at("Hand_L"),         at("Hand_R")};
  return m;
}

RigMap cmu_cgspeed() {
  // LowerBack sits on Hips and LeftShoulder/RightShoulder on Spine1 (zero offsets), so the spine
  // arc runs Hips -> Spine -> Spine1 -> Neck1 and the collars come from Spine1 -> upper arm.
  const std::vector<std::string> spine = {"Hips", "Spine", "Spine1", "Neck1"};
  RigMap m;
  m.name = "cmu-cgspeed";
  m.metres_per_unit = kCmuMetresPerUnit;
  m.joints = {at("Hips"),          at("LeftUpLeg"),        at("RightUpLeg"),    along(spine, kSpine1),
              at("LeftLeg"),       at("RightLeg"),         along(spine, kSpine2), at("LeftFoot"),
              at("RightFoot"),     along(spine, kSpine3),  at("LeftToeBase"),   at("RightToeBase"),
              at("Neck1"),         along({"Spine1", "LeftArm"}, kCollar), along({"Spine1", "RightArm"}, kCollar),
              at("Head"),          at("LeftArm"),          at("RightArm"),      at("LeftForeArm"),
              at("RightForeArm"),  at("LeftHand"),         at("RightHand")};
  return m;
}

RigMap t2m_smpl22() {
  const SkeletonDef& s = t2m_skeleton();
  RigMap m;
  m.name = "t2m-smpl22";
  m.metres_per_unit = 1.0;
  for (int j = 0; j < 22; ++j) m.joints[static_cast<std::size_t>(j)] = {{s.joint_names[static_cast<std::size_t>(j)]}, 0.0};
  return m;
}

glm::dvec3 point_along(const std::vector<glm::dvec3>& pts, double fraction) {
  if (pts.size() == 1) return pts[0];
  double total = 0.0;
  for (std::size_t i = 1; i < pts.size(); ++i) total += glm::length(pts[i] - pts[i - 1]);
  if (total <= 0.0) return pts[0];
  double want = fraction * total;
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const double len = glm::length(pts[i] - pts[i - 1]);
    if (want <= len || i + 1 == pts.size()) {
      const double t = len > 0.0 ? std::min(want / len, 1.0) : 0.0;
      return pts[i - 1] + t * (pts[i] - pts[i - 1]);
    }
    want -= len;
  }
  return pts.back();
}

std::string join(const std::vector<std::string>& v, std::size_t max_items) {
  std::string out;
  for (std::size_t i = 0; i < v.size() && i < max_items; ++i) out += (i ? ", " : "") + v[i];
  if (v.size() > max_items) out += ", ... (" + std::to_string(v.size()) + " in all)";
  return out;
}

}  // namespace

std::vector<std::string> RigMap::required_joints() const {
  std::set<std::string> names;
  for (const RigJointSource& s : joints) names.insert(s.path.begin(), s.path.end());
  return {names.begin(), names.end()};
}

std::vector<std::string> RigMap::missing_joints(const BvhMotion& motion) const {
  std::vector<std::string> out;
  for (const std::string& n : required_joints())
    if (motion.find(n) < 0) out.push_back(n);
  return out;
}

const std::vector<RigMap>& known_rig_maps() {
  static const std::vector<RigMap> maps = {bandai_namco(), cmu_cgspeed(), t2m_smpl22()};
  return maps;
}

const RigMap& detect_rig(const BvhMotion& motion) {
  const RigMap* closest = nullptr;
  std::vector<std::string> closest_missing;
  for (const RigMap& m : known_rig_maps()) {
    std::vector<std::string> missing = m.missing_joints(motion);
    if (missing.empty()) return m;
    if (!closest || missing.size() < closest_missing.size()) {
      closest = &m;
      closest_missing = std::move(missing);
    }
  }
  std::vector<std::string> names;
  for (const BvhJoint& j : motion.joints)
    if (!j.is_end_site) names.push_back(j.name);
  fail(motion.source, "rig",
       "no joint map for this rig (joints: " + join(names, 8) + "); the closest known rig '" + closest->name +
           "' lacks " + join(closest_missing, 32));
}

JointMotion map_rig(const BvhMotion& motion, const RigMap& map, const RigMapOptions& options) {
  const std::vector<std::string> missing = map.missing_joints(motion);
  if (!missing.empty())
    fail(motion.source, "rig", "not a '" + map.name + "' rig: missing joints " + join(missing, 32));
  if (motion.num_frames == 0) fail(motion.source, "MOTION", "the motion has no frames");

  BvhPositionOptions po;
  po.target_fps = options.fps;
  po.include_end_sites = true;  // index = joint index
  po.scale = map.metres_per_unit;
  const JointMotion src = bvh_positions(motion, po);

  std::array<std::vector<int>, 22> idx;
  for (std::size_t j = 0; j < 22; ++j)
    for (const std::string& n : map.joints[j].path) idx[j].push_back(motion.find(n));

  JointMotion out(src.num_frames, 22, src.fps);
  std::vector<glm::dvec3> pts;
  for (int f = 0; f < src.num_frames; ++f) {
    const glm::vec3* in = src.frame(f);
    glm::vec3* dst = out.frame(f);
    for (std::size_t j = 0; j < 22; ++j) {
      pts.clear();
      for (int i : idx[j]) pts.emplace_back(in[i]);
      dst[j] = glm::vec3(point_along(pts, map.joints[j].fraction));
    }
  }
  return out;
}

JointMotion bvh_to_t2m_joints(const BvhMotion& motion, const RigMapOptions& options) {
  return map_rig(motion, detect_rig(motion), options);
}

}  // namespace t2m
