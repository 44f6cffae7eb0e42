#include "render/inputs.h"

#include <algorithm>
#include <cctype>
#include <limits>

#include "skeleton/error.h"
#include "skeleton/motion_file.h"

namespace t2m::render {
namespace {
constexpr float kKitMetresPerUnit = 0.001f;  // KIT-ML positions are millimetres
}  // namespace

void put_on_floor(JointMotion& motion) {
  if (motion.positions.empty()) return;
  float lowest = std::numeric_limits<float>::max();
  for (const auto& p : motion.positions) lowest = std::min(lowest, p.y);
  for (auto& p : motion.positions) p.y -= lowest;
}

LoadedMotion load_motion_file(const std::filesystem::path& path) {
  // The reading itself is the skeleton layer's (the same as `t2m motion`); here only what drawing needs.
  t2m::LoadedMotion m = load_motion(path);
  LoadedMotion out;
  out.label = motion_stem(path);
  out.skeleton = m.skeleton;
  out.joints = std::move(m.joints);
  switch (m.form) {
    case MotionForm::Bvh: out.kind = "bvh (" + m.bvh_description.substr(0, m.bvh_description.find(' ')) + ")"; break;
    case MotionForm::Features:
      out.contacts = contacts_from_features(m.features, *out.skeleton);
      out.kind = "features";
      break;
    case MotionForm::Joints: out.kind = "joints"; break;
    case MotionForm::Gltf: out.kind = "gltf"; break;
  }
  if (out.joints.num_frames <= 0) fail(path.string(), "frames", "the motion has no frames");
  if (out.skeleton->kind == SkeletonKind::KIT)
    for (auto& p : out.joints.positions) p *= kKitMetresPerUnit;
  put_on_floor(out.joints);
  return out;
}

glm::ivec2 parse_size(const std::string& text, const std::string& field, int limit) {
  const auto x = text.find_first_of("xX");
  auto number = [&](const std::string& s) -> long {
    if (s.empty() || s.size() > 6 || !std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); }))
      fail("", field, "expected WIDTHxHEIGHT such as 640x480, got '" + text + "'");
    return std::stol(s);
  };
  if (x == std::string::npos) fail("", field, "expected WIDTHxHEIGHT such as 640x480, got '" + text + "'");
  const long w = number(text.substr(0, x)), h = number(text.substr(x + 1));
  if (w < 1 || h < 1 || w > limit || h > limit)
    fail("", field, "each side must be between 1 and " + std::to_string(limit) + ", got '" + text + "'");
  return {static_cast<int>(w), static_cast<int>(h)};
}

MotionTrack track_of(const LoadedMotion& m) {
  MotionTrack t;
  t.motion = &m.joints;
  t.skeleton = m.skeleton;
  t.contacts = m.contacts;
  t.label = m.label;
  return t;
}

}  // namespace t2m::render
