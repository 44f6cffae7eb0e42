#include "skeleton/bvh_writer.h"

#include <algorithm>
#include <charconv>
#include <functional>
#include <cmath>
#include <string_view>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>

#include "skeleton/atomic_file.h"
#include "skeleton/error.h"
#include "skeleton/kinematics.h"
#include "skeleton/skeleton_def.h"

namespace t2m {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = 180.0 / kPi;
constexpr int kOffsetDigits = 9;   // enough for every float offset to come back exactly
constexpr int kValueDigits = 9;
// End Sites continue the leaf bone by half its length (toe tip, head top, hand) so Blender has a
// visible last bone.
constexpr double kEndSiteFraction = 0.5;

void append_offset(std::string& out, double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, kOffsetDigits);
  out.append(buf, r.ptr);
}

// 9 significant digits: files written by other tools (6-7 digits) come back exactly, and our own
// angles and positions keep ~1e-7 relative precision. Never "-0".
void append_value(std::string& out, double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, kValueDigits);
  std::string_view s(buf, static_cast<std::size_t>(r.ptr - buf));
  if (s == "-0") s = "0";
  out.append(s);
}

void indent(std::string& out, int depth) { out.append(static_cast<std::size_t>(depth) * 2, ' '); }

void format_joint(std::string& out, const BvhMotion& m, const std::vector<std::vector<int>>& children, int j,
                  int depth) {
  const BvhJoint& jt = m.joints[static_cast<std::size_t>(j)];
  indent(out, depth);
  if (jt.is_end_site) {
    out += "End Site\n";
  } else {
    out += jt.parent < 0 ? "ROOT " : "JOINT ";
    out += jt.name;
    out += '\n';
  }
  indent(out, depth);
  out += "{\n";
  indent(out, depth + 1);
  out += "OFFSET ";
  for (int k = 0; k < 3; ++k) {
    if (k) out += ' ';
    append_offset(out, jt.offset[k]);
  }
  out += '\n';
  if (!jt.is_end_site) {
    indent(out, depth + 1);
    out += "CHANNELS " + std::to_string(jt.channels.size());
    for (BvhChannel c : jt.channels) {
      out += ' ';
      out += bvh_channel_name(c);
    }
    out += '\n';
  }
  for (int c : children[static_cast<std::size_t>(j)]) format_joint(out, m, children, c, depth + 1);
  indent(out, depth);
  out += "}\n";
}

// Euler angles (radians) of R = Rz(z) Rx(x) Ry(y). Row r, column c of the matrix is m[c][r].
glm::dvec3 euler_zxy(const glm::dquat& q) {
  const glm::dmat3 m = glm::mat3_cast(q);
  const double s = std::max(-1.0, std::min(1.0, m[1][2]));  // M21 = sin x
  const double x = std::asin(s);
  double z, y;
  if (std::sqrt(m[1][0] * m[1][0] + m[1][1] * m[1][1]) > 1e-9) {
    z = std::atan2(-m[1][0], m[1][1]);  // -M01, M11
    y = std::atan2(-m[0][2], m[2][2]);  // -M20, M22
  } else {
    // Gimbal lock (x = +-90 degrees): only z + y or z - y is defined; put it all in z.
    y = 0.0;
    z = std::atan2(m[0][1], m[0][0]);  // M10, M00
  }
  return {z, x, y};
}

// Adds multiples of 360 so consecutive frames never jump by more than 180 degrees (smooth curves
// in Blender; the rotation is the same).
double unwrap_degrees(double v, double previous) { return v + 360.0 * std::round((previous - v) / 360.0); }

}  // namespace

std::string format_bvh(const BvhMotion& m) {
  std::vector<std::vector<int>> children(m.joints.size());
  std::vector<int> roots;
  for (std::size_t j = 0; j < m.joints.size(); ++j) {
    const int p = m.joints[j].parent;
    if (p < 0) {
      roots.push_back(static_cast<int>(j));
    } else {
      children[static_cast<std::size_t>(p)].push_back(static_cast<int>(j));
    }
  }
  std::string out = "HIERARCHY\n";
  for (int r : roots) format_joint(out, m, children, r, 0);
  out += "MOTION\nFrames: " + std::to_string(m.num_frames) + "\nFrame Time: ";
  append_offset(out, m.frame_time);
  out += '\n';
  out.reserve(out.size() + m.values.size() * 10);
  for (int f = 0; f < m.num_frames; ++f) {
    const double* row = m.frame(f);
    for (int c = 0; c < m.channels_per_frame; ++c) {
      if (c) out += ' ';
      append_value(out, row[c]);
    }
    out += '\n';
  }
  return out;
}

void write_bvh(const std::filesystem::path& path, const BvhMotion& motion) {
  write_file_atomic(path, format_bvh(motion));
}

RigAnimation t2m_rig_animation(const JointMotion& joints) {
  const SkeletonDef& skel = t2m_skeleton();
  const int J = skel.num_joints;
  const int F = joints.num_frames;
  if (joints.num_joints != J)
    fail("", "joints", std::to_string(joints.num_joints) + " joints; the SMPL rig needs the 22 t2m joints");
  if (F < 1) fail("", "joints", "the motion has no frames");
  if (joints.positions.size() != static_cast<std::size_t>(F) * J)
    fail("", "joints", "position count does not match frames x joints");
  if (!(joints.fps > 0.0f) || !std::isfinite(joints.fps)) fail("", "joints", "fps must be positive");
  for (std::size_t i = 0; i < joints.positions.size(); ++i) {
    const glm::vec3& p = joints.positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      fail("", "joints", "non-finite position at frame " + std::to_string(i / J) + ", joint " + std::to_string(i % J));
  }

  // Per-bone world rotations of the official IK: G[c] takes raw_offsets[c] to the direction of the
  // bone that ends at c. smooth_forward only changes the (unused) root reference frame.
  const std::vector<glm::quat> local = inverse_kinematics(joints, skel, false);
  const std::vector<glm::quat> G = global_rotations(local, skel);

  // next[j]: the joint after j in the chain where j is not the start (-1 for leaves and the root).
  std::vector<int> next(static_cast<std::size_t>(J), -1);
  for (const auto& chain : skel.chains)
    for (std::size_t k = 1; k + 1 < chain.size(); ++k) next[static_cast<std::size_t>(chain[k])] = chain[k + 1];

  // The rig, depth first. node_chain: chain index of a chain-start node.
  RigAnimation rig;
  rig.fps = static_cast<double>(joints.fps);
  std::vector<int> node_chain;
  auto add = [&](const std::string& name, int parent, glm::dvec3 offset, bool end_site, int smpl, int chain) {
    rig.nodes.push_back(RigNode{name, parent, offset, end_site, smpl});
    node_chain.push_back(chain);
    return static_cast<int>(rig.nodes.size()) - 1;
  };
  // Emits SMPL joint j (already added as node `n`) and everything below it.
  std::function<void(int, int)> emit_below = [&](int j, int n) {
    const std::size_t ju = static_cast<std::size_t>(j);
    if (next[ju] >= 0) {
      const int c = next[ju];
      const int cn = add(skel.joint_names[static_cast<std::size_t>(c)], n,
                         glm::dvec3(skel.target_offsets[static_cast<std::size_t>(c)]), false, c, -1);
      emit_below(c, cn);
    }
    for (std::size_t ci = 0; ci < skel.chains.size(); ++ci) {
      const auto& chain = skel.chains[ci];
      if (chain[0] != j) continue;
      const int first = chain[1];
      const int b = add(skel.joint_names[ju] + "_to_" + skel.joint_names[static_cast<std::size_t>(first)], n,
                        glm::dvec3(0.0), false, -1, static_cast<int>(ci));
      const int fn = add(skel.joint_names[static_cast<std::size_t>(first)], b,
                         glm::dvec3(skel.target_offsets[static_cast<std::size_t>(first)]), false, first, -1);
      emit_below(first, fn);
    }
    if (next[ju] < 0 && j != 0) {
      const glm::dvec3 dir(skel.raw_offsets[ju]);
      const double len = glm::length(glm::dvec3(skel.target_offsets[ju]));
      add(skel.joint_names[ju] + "_End", n, dir * (kEndSiteFraction * len), true, -1, -1);
    }
  };
  const int root = add(skel.joint_names[0], -1, glm::dvec3(0.0), false, 0, -1);
  emit_below(0, root);
  rig.num_frames = F;
  const std::size_t N = rig.nodes.size();
  rig.local.assign(static_cast<std::size_t>(F) * N, glm::dquat(1, 0, 0, 0));
  rig.root.resize(static_cast<std::size_t>(F));

  std::vector<glm::dquat> global(N, glm::dquat(1, 0, 0, 0));
  const int r_hip = skel.face_joints[0], l_hip = skel.face_joints[1];
  const int r_sdr = skel.face_joints[2], l_sdr = skel.face_joints[3];
  double yaw = 0.0;
  for (int f = 0; f < F; ++f) {
    const glm::vec3* p = joints.frame(f);
    const glm::quat* g = G.data() + static_cast<std::size_t>(f) * J;
    // Facing: forward = cross(left - right, up); degenerate frames keep the previous yaw.
    const glm::dvec3 across = glm::dvec3(p[l_hip] - p[r_hip]) + glm::dvec3(p[l_sdr] - p[r_sdr]);
    const glm::dvec2 fwd(-across.z, across.x);
    if (glm::length(fwd) > 1e-9) yaw = std::atan2(fwd.x, fwd.y);
    rig.root[static_cast<std::size_t>(f)] = glm::dvec3(p[0]);
    glm::dquat* out = rig.frame(f);
    for (std::size_t n = 0; n < N; ++n) {
      const RigNode& node = rig.nodes[n];
      if (node.end_site) continue;
      glm::dquat world;
      if (node.parent < 0) {
        world = glm::angleAxis(yaw, glm::dvec3(0, 1, 0));
      } else if (node_chain[n] >= 0) {
        world = glm::dquat(g[skel.chains[static_cast<std::size_t>(node_chain[n])][1]]);
      } else {
        const int j = node.smpl;
        world = glm::dquat(g[next[static_cast<std::size_t>(j)] >= 0 ? next[static_cast<std::size_t>(j)] : j]);
      }
      world = glm::normalize(world);
      global[n] = world;
      glm::dquat loc = node.parent < 0 ? world : glm::inverse(global[static_cast<std::size_t>(node.parent)]) * world;
      // q and -q are the same rotation; keep each track on one side so interpolation (slerp in the
      // resampler, glTF's linear quaternion tracks) takes the short way.
      if (f > 0 && glm::dot(loc, rig.frame(f - 1)[n]) < 0.0) loc = -loc;
      out[n] = loc;
    }
  }
  return rig;
}

BvhMotion rig_to_bvh(const RigAnimation& rig) {
  BvhMotion m;
  m.source = "t2m SMPL rig";
  m.frame_time = 1.0 / rig.fps;
  const std::vector<BvhChannel> rot = {BvhChannel::Zrotation, BvhChannel::Xrotation, BvhChannel::Yrotation};
  int channels = 0;
  for (const RigNode& node : rig.nodes) {
    BvhJoint jt;
    jt.name = node.name;
    jt.parent = node.parent;
    jt.offset = node.offset;
    jt.is_end_site = node.end_site;
    if (!node.end_site) {
      if (node.parent < 0) jt.channels = {BvhChannel::Xposition, BvhChannel::Yposition, BvhChannel::Zposition};
      jt.channels.insert(jt.channels.end(), rot.begin(), rot.end());
      jt.first_channel = channels;
      channels += static_cast<int>(jt.channels.size());
    }
    m.joints.push_back(jt);
  }
  m.channels_per_frame = channels;
  m.num_frames = rig.num_frames;
  m.values.assign(static_cast<std::size_t>(rig.num_frames) * static_cast<std::size_t>(channels), 0.0);
  std::vector<double> previous(static_cast<std::size_t>(channels), 0.0);
  for (int f = 0; f < rig.num_frames; ++f) {
    double* row = m.values.data() + static_cast<std::size_t>(f) * channels;
    const glm::dquat* local = rig.frame(f);
    for (std::size_t n = 0; n < rig.nodes.size(); ++n) {
      const BvhJoint& jt = m.joints[n];
      if (jt.is_end_site) continue;
      const glm::dvec3 e = euler_zxy(local[n]) * kDeg;
      int c = jt.first_channel;
      if (jt.parent < 0) {
        const glm::dvec3& r = rig.root[static_cast<std::size_t>(f)];
        row[c++] = r.x;
        row[c++] = r.y;
        row[c++] = r.z;
      }
      for (int k = 0; k < 3; ++k, ++c) {
        const double v = f == 0 ? e[k] : unwrap_degrees(e[k], previous[static_cast<std::size_t>(c)]);
        row[c] = v;
        previous[static_cast<std::size_t>(c)] = v;
      }
    }
  }
  return m;
}

BvhMotion t2m_joints_to_bvh(const JointMotion& joints) { return rig_to_bvh(t2m_rig_animation(joints)); }

void write_rig_bvh(const std::filesystem::path& path, const RigAnimation& rig) {
  BvhMotion m = rig_to_bvh(rig);
  m.source = path.string();
  write_bvh(path, m);
}

void write_t2m_bvh(const std::filesystem::path& path, const JointMotion& joints) {
  BvhMotion m;
  try {
    m = t2m_joints_to_bvh(joints);
  } catch (const Error& e) {
    fail(path.string(), "", e.what());
  }
  m.source = path.string();
  write_bvh(path, m);
}

}  // namespace t2m
