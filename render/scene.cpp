#include "render/scene.h"

#include <algorithm>
#include <cmath>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "skeleton/error.h"

namespace t2m::render {
namespace {

constexpr float kFloorLift = 0.002f;   // keeps floor decals above the floor plane in depth
constexpr int kSpineChain = 2;         // chain order of paramUtil: right leg, left leg, spine, right arm, left arm
// A bone may drop its caps when it is this much thinner than the joint spheres at its ends: the caps
// then lie inside the spheres' coarsest tessellation (inscribed radius ~0.85 of the sphere's).
constexpr float kHiddenCapRatio = 0.8f;

glm::vec4 styled(glm::vec4 c, const PoseStyle& style) {
  glm::vec3 rgb = glm::mix(glm::vec3(c), glm::vec3(1.0f), style.lighten);
  rgb *= 1.0f - style.darken;
  return {rgb, c.a * style.alpha};
}

int head_joint(const SkeletonDef& skeleton) {
  return skeleton.chains.size() > kSpineChain ? skeleton.chains[kSpineChain].back() : -1;
}

}  // namespace

void SceneDraw::clear() {
  capsules.clear();
  ghosts.clear();
  discs.clear();
  ribbons.clear();
}

const std::array<glm::vec4, 5>& chain_palette() {
  static const std::array<glm::vec4, 5> palette = {
      glm::vec4(0.86f, 0.30f, 0.25f, 1.0f),  // right leg: brick red
      glm::vec4(0.20f, 0.45f, 0.80f, 1.0f),  // left leg: blue
      glm::vec4(0.24f, 0.26f, 0.30f, 1.0f),  // spine and head: slate
      glm::vec4(0.94f, 0.52f, 0.24f, 1.0f),  // right arm: orange
      glm::vec4(0.27f, 0.66f, 0.86f, 1.0f),  // left arm: sky blue
  };
  return palette;
}

glm::vec4 joint_color(const SkeletonDef& skeleton, int joint) {
  const auto& palette = chain_palette();
  const int chain = joint == 0 ? kSpineChain : skeleton.chain_of(joint);
  return palette[static_cast<std::size_t>(std::clamp(chain, 0, 4))];
}

void add_pose(SceneDraw& scene, const SkeletonDef& skeleton, const glm::vec3* joints, const PoseStyle& style) {
  std::vector<Capsule>& out = style.alpha < 0.999f ? scene.ghosts : scene.capsules;
  const int head = head_joint(skeleton);
  const float open_ends =
      style.bone_radius <= kHiddenCapRatio * std::min(style.joint_radius, style.head_radius) ? 1.0f : 0.0f;
  for (int j = 0; j < skeleton.num_joints; ++j) {
    const glm::vec3 p = joints[j] + style.offset;
    const glm::vec4 color = styled(joint_color(skeleton, j), style);
    const int parent = skeleton.parents[j];
    if (parent >= 0) out.push_back({joints[parent] + style.offset, style.bone_radius, p, open_ends, color});
    const float r = j == head ? style.head_radius : style.joint_radius;
    const glm::vec4 joint_tone = j == head ? color : glm::vec4(glm::mix(glm::vec3(color), glm::vec3(1.0f), 0.12f), color.a);
    out.push_back({p, r, p, 0.0f, joint_tone});
  }
}

void add_blob_shadow(SceneDraw& scene, const SkeletonDef& skeleton, const glm::vec3* joints, glm::vec3 offset,
                     float floor_y) {
  const int n = skeleton.num_joints;
  glm::vec2 centre(0.0f);
  float lowest = 1e9f;
  for (int j = 0; j < n; ++j) {
    centre += glm::vec2(joints[j].x, joints[j].z);
    lowest = std::min(lowest, joints[j].y - floor_y);
  }
  centre /= static_cast<float>(n);
  float spread = 0.0f;
  for (int j = 0; j < n; ++j) spread = std::max(spread, glm::distance(centre, glm::vec2(joints[j].x, joints[j].z)));
  const float lift = std::clamp(1.0f - lowest / 1.2f, 0.35f, 1.0f);  // a jumping body casts a fainter shadow
  Disc body;
  body.center = glm::vec3(centre.x, floor_y + kFloorLift, centre.y) + glm::vec3(offset.x, 0.0f, offset.z);
  body.radius = spread + 0.22f;
  body.color = {0.0f, 0.0f, 0.0f, 0.30f * lift};
  body.softness = 1.0f;
  scene.discs.push_back(body);
  for (int j : contact_joints(skeleton)) {
    const float h = std::max(joints[j].y - floor_y, 0.0f);
    const float a = 0.30f * std::clamp(1.0f - h / 0.25f, 0.0f, 1.0f);
    if (a <= 0.0f) continue;
    Disc foot;
    foot.center = glm::vec3(joints[j].x + offset.x, floor_y + kFloorLift, joints[j].z + offset.z);
    foot.radius = 0.07f + 0.25f * h;
    foot.color = {0.0f, 0.0f, 0.0f, a};
    foot.softness = 1.0f;
    scene.discs.push_back(foot);
  }
}

void add_floor_path(SceneDraw& scene, const std::vector<glm::vec3>& points, float width, glm::vec4 start,
                    glm::vec4 end, float floor_y) {
  if (points.size() < 2) return;
  const float half = width * 0.5f;
  const std::size_t n = points.size();
  std::vector<glm::vec3> left(n), right(n);
  glm::vec2 last_dir(1.0f, 0.0f);
  for (std::size_t i = 0; i < n; ++i) {
    const glm::vec3 a = points[i == 0 ? 0 : i - 1], b = points[i + 1 < n ? i + 1 : n - 1];
    glm::vec2 dir(b.x - a.x, b.z - a.z);
    const float len = glm::length(dir);
    dir = len > 1e-6f ? dir / len : last_dir;  // standing still: keep the previous direction
    last_dir = dir;
    const glm::vec3 normal(-dir.y * half, 0.0f, dir.x * half);
    const glm::vec3 p(points[i].x, floor_y + kFloorLift * 2.0f, points[i].z);
    left[i] = p + normal;
    right[i] = p - normal;
  }
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const glm::vec4 c0 = glm::mix(start, end, static_cast<float>(i) / (n - 1));
    const glm::vec4 c1 = glm::mix(start, end, static_cast<float>(i + 1) / (n - 1));
    scene.ribbons.push_back({left[i], c0});
    scene.ribbons.push_back({right[i], c0});
    scene.ribbons.push_back({left[i + 1], c1});
    scene.ribbons.push_back({left[i + 1], c1});
    scene.ribbons.push_back({right[i], c0});
    scene.ribbons.push_back({right[i + 1], c1});
  }
}

std::vector<glm::vec3> pose_at(const JointMotion& motion, float frame) {
  std::vector<glm::vec3> pose(static_cast<std::size_t>(motion.num_joints));
  if (motion.num_frames <= 0) return pose;
  const float f = std::clamp(frame, 0.0f, static_cast<float>(motion.num_frames - 1));
  const int i0 = static_cast<int>(std::floor(f));
  const int i1 = std::min(i0 + 1, motion.num_frames - 1);
  const float t = f - static_cast<float>(i0);
  for (int j = 0; j < motion.num_joints; ++j) pose[j] = glm::mix(motion.at(i0, j), motion.at(i1, j), t);
  return pose;
}

void ensure_contacts(MotionTrack& track) {
  if (track.contacts.empty() && track.motion && track.skeleton)
    track.contacts = compute_foot_contacts(*track.motion, *track.skeleton);
}

void add_track_frame(SceneDraw& scene, const MotionTrack& track, float frame, const SceneOptions& options) {
  const JointMotion& motion = *track.motion;
  const SkeletonDef& skeleton = *track.skeleton;
  const int last = motion.num_frames - 1;
  const float f = std::clamp(frame, 0.0f, static_cast<float>(last));
  const std::vector<glm::vec3> pose = pose_at(motion, f);

  if (options.shadow) add_blob_shadow(scene, skeleton, pose.data(), track.offset, options.floor_y);

  if (options.trajectory && last > 0) {
    std::vector<glm::vec3> done, ahead;
    const int current = static_cast<int>(std::floor(f));
    for (int t = 0; t <= last; ++t) {
      const glm::vec3 root = motion.at(t, 0) + track.offset;
      if (t <= current) done.push_back(root);
      if (t >= current) ahead.push_back(root);
    }
    done.push_back(pose[0] + track.offset);
    const glm::vec4 ink(0.24f, 0.26f, 0.30f, 0.0f);
    add_floor_path(scene, ahead, 0.02f, {glm::vec3(ink), 0.22f}, {glm::vec3(ink), 0.12f}, options.floor_y);
    add_floor_path(scene, done, 0.024f, {glm::vec3(ink), 0.30f}, {glm::vec3(ink), 0.80f}, options.floor_y);
  }

  if (options.contacts && !track.contacts.empty()) {
    const int t = std::clamp(static_cast<int>(std::lround(f)), 0, static_cast<int>(track.contacts.size()) - 1);
    const auto joints = contact_joints(skeleton);
    for (int i = 0; i < 4; ++i) {
      if (!track.contacts[t][i]) continue;
      Disc marker;
      const glm::vec3 p = pose[joints[i]] + track.offset;
      marker.center = {p.x, options.floor_y + kFloorLift * 3.0f, p.z};
      marker.radius = 0.06f;
      marker.inner = 0.55f;
      marker.softness = 0.15f;
      marker.color = glm::vec4(glm::vec3(joint_color(skeleton, joints[i])) * 0.85f, 0.95f);
      scene.discs.push_back(marker);
    }
  }

  if (options.onion_count > 0 && options.onion_step > 0) {
    for (int k = options.onion_count; k >= 1; --k) {
      for (int sign : {-1, 1}) {
        const float g = f + static_cast<float>(sign * k * options.onion_step);
        if (g < 0.0f || g > static_cast<float>(last)) continue;
        const std::vector<glm::vec3> ghost = pose_at(motion, g);
        PoseStyle style = options.pose;
        style.offset = track.offset;
        style.lighten = 0.45f + 0.1f * k;
        style.alpha = 0.32f * (1.0f - static_cast<float>(k - 1) / static_cast<float>(options.onion_count + 1));
        add_pose(scene, skeleton, ghost.data(), style);
      }
    }
  }

  PoseStyle style = options.pose;
  style.offset = track.offset + options.pose.offset;
  add_pose(scene, skeleton, pose.data(), style);
}

std::vector<glm::vec3> track_points(const MotionTrack& track, int first, int last, int stride) {
  std::vector<glm::vec3> points;
  const JointMotion& m = *track.motion;
  first = std::clamp(first, 0, m.num_frames - 1);
  last = std::clamp(last, first, m.num_frames - 1);
  stride = std::max(stride, 1);
  for (int t = first; t <= last; t += stride)
    for (int j = 0; j < m.num_joints; ++j) points.push_back(m.at(t, j) + track.offset);
  if ((last - first) % stride != 0)
    for (int j = 0; j < m.num_joints; ++j) points.push_back(m.at(last, j) + track.offset);
  return points;
}

void validate_track(const MotionTrack& track) {
  const std::string& name = track.label;
  if (!track.motion) fail(name, "motion", "missing");
  if (!track.skeleton) fail(name, "skeleton", "missing");
  const JointMotion& m = *track.motion;
  if (m.num_frames <= 0) fail(name, "frames", "the motion has no frames");
  if (m.num_joints != track.skeleton->num_joints)
    fail(name, "joints",
         "the motion has " + std::to_string(m.num_joints) + " joints, the " + track.skeleton->name +
             " skeleton has " + std::to_string(track.skeleton->num_joints));
  if (m.positions.size() != static_cast<std::size_t>(m.num_frames) * m.num_joints)
    fail(name, "positions", "size does not match frames x joints");
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    const glm::vec3& p = m.positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      fail(name, "positions",
           "not finite at frame " + std::to_string(i / m.num_joints) + ", joint " + std::to_string(i % m.num_joints));
  }
  if (!track.contacts.empty() && track.contacts.size() != static_cast<std::size_t>(m.num_frames))
    fail(name, "contacts",
         std::to_string(track.contacts.size()) + " frames of contacts for " + std::to_string(m.num_frames) +
             " frames of motion");
}

}  // namespace t2m::render
