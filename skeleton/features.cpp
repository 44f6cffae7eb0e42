#include "skeleton/features.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>

#include <glm/mat3x3.hpp>

#include "skeleton/error.h"
#include "skeleton/kinematics.h"
#include "skeleton/quaternion.h"

namespace t2m {
namespace {

const SkeletonDef& joints_skeleton(const SkeletonDef* skel, const JointMotion& m, const std::string& source) {
  if (skel) return *skel;
  if (m.num_joints == 22) return t2m_skeleton();
  if (m.num_joints == 21) return kit_skeleton();
  fail(source, "joints", std::to_string(m.num_joints) + " joints is neither 22 (t2m) nor 21 (kit)");
}

const SkeletonDef& features_skeleton(const SkeletonDef* skel, const FeatureMotion& m, const std::string& source) {
  if (skel) return *skel;
  if (m.dim == t2m_skeleton().feature_dim()) return t2m_skeleton();
  if (m.dim == kit_skeleton().feature_dim()) return kit_skeleton();
  fail(source, "features", "width " + std::to_string(m.dim) + " is neither 263 (t2m) nor 251 (kit)");
}

void validate_joints(const JointMotion* m, const SkeletonDef* skel_in, int min_frames, const std::string& source) {
  if (!m) fail(source, "joints", "no input motion given");
  const SkeletonDef& skel = joints_skeleton(skel_in, *m, source);
  if (m->num_joints != skel.num_joints)
    fail(source, "joints",
         std::to_string(m->num_joints) + " joints, but the " + skel.name + " skeleton has " +
             std::to_string(skel.num_joints));
  if (m->num_frames < min_frames)
    fail(source, "joints",
         std::to_string(m->num_frames) + " frames, at least " + std::to_string(min_frames) + " needed");
  if (m->positions.size() != static_cast<std::size_t>(m->num_frames) * m->num_joints)
    fail(source, "joints",
         std::to_string(m->positions.size()) + " positions for " + std::to_string(m->num_frames) + " frames x " +
             std::to_string(m->num_joints) + " joints");
  for (std::size_t i = 0; i < m->positions.size(); ++i) {
    const glm::vec3& p = m->positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      fail(source, "joints",
           "frame " + std::to_string(i / m->num_joints) + ", joint " + std::to_string(i % m->num_joints) +
               ": value is NaN or infinite");
  }
}

void validate_features(const FeatureMotion* m, const SkeletonDef* skel_in, const std::string& source) {
  if (!m) fail(source, "features", "no input features given");
  const SkeletonDef& skel = features_skeleton(skel_in, *m, source);
  if (m->dim != skel.feature_dim())
    fail(source, "features",
         "width " + std::to_string(m->dim) + ", but the " + skel.name + " skeleton needs " +
             std::to_string(skel.feature_dim()));
  if (m->num_frames < 1) fail(source, "features", "no frames");
  if (m->values.size() != static_cast<std::size_t>(m->num_frames) * m->dim)
    fail(source, "features",
         std::to_string(m->values.size()) + " values for " + std::to_string(m->num_frames) + " frames x " +
             std::to_string(m->dim));
  for (std::size_t i = 0; i < m->values.size(); ++i)
    if (!std::isfinite(m->values[i]))
      fail(source, "features",
           "frame " + std::to_string(i / m->dim) + ", column " + std::to_string(i % m->dim) +
               ": value is NaN or infinite");
}

// The official threshold is a float64 literal (0.002) compared with float32 sums; SkeletonDef keeps
// it as a float, so recover the decimal it was written as (shortest round-trip form) rather than
// widening 0.002f to 0.0020000000949949026, which would flip contacts right at the threshold.
double resolve_threshold(double requested, const SkeletonDef& skel) {
  if (requested >= 0.0) return requested;
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf) - 1, skel.feet_threshold);
  *r.ptr = '\0';
  return std::strtod(buf, nullptr);
}

void check_threshold(double t, const std::string& source) {
  if (std::isnan(t) || std::isinf(t)) fail(source, "feet_threshold", "must be a finite number");
}

// Runs f, prefixing errors thrown by lower layers (which do not know the file) with the source.
template <class Fn>
auto with_source(const std::string& source, Fn&& fn) -> decltype(fn()) {
  try {
    return fn();
  } catch (const Error& e) {
    if (source.empty()) throw;
    throw Error(source + ": " + e.what());
  }
}

void foot_contacts_into(const JointMotion& m, const SkeletonDef& skel, double thre, std::vector<float>& out) {
  const int F = m.num_frames;
  out.resize(static_cast<std::size_t>(std::max(F - 1, 0)) * 4);  // every entry is written below
  const int feet[4] = {skel.fid_l[0], skel.fid_l[1], skel.fid_r[0], skel.fid_r[1]};
  for (int t = 0; t + 1 < F; ++t) {
    const glm::vec3* a = m.frame(t);
    const glm::vec3* b = m.frame(t + 1);
    for (int k = 0; k < 4; ++k) {
      // float32 squares summed x + y + z as numpy does, then compared in float64.
      const float dx = b[feet[k]].x - a[feet[k]].x;
      const float dy = b[feet[k]].y - a[feet[k]].y;
      const float dz = b[feet[k]].z - a[feet[k]].z;
      const float s = dx * dx + dy * dy + dz * dz;
      out[static_cast<std::size_t>(t) * 4 + k] = static_cast<double>(s) < thre ? 1.0f : 0.0f;
    }
  }
}

float max_abs(const glm::vec3& v) { return std::max(std::abs(v.x), std::max(std::abs(v.y), std::abs(v.z))); }

constexpr glm::vec3 mirror_x(const glm::vec3& v) { return glm::vec3(-v.x, v.y, v.z); }

}  // namespace

// ---------------------------------------------------------------------------------------------
// recover_from_ric

void RecoverFromRicJob::validate() const { validate_features(features, skeleton, source); }

JointMotion RecoverFromRicJob::run() const {
  JointMotion out;
  run(out);
  return out;
}

void RecoverFromRicJob::run(JointMotion& out) const {
  validate();
  const SkeletonDef& skel = features_skeleton(skeleton, *features, source);
  const int F = features->num_frames, D = features->dim, J = skel.num_joints;
  out.num_frames = F;
  out.num_joints = J;
  out.fps = features->fps;
  out.positions.resize(static_cast<std::size_t>(F) * J);

  // torch.cumsum on CPU float tensors accumulates in double and rounds each prefix to float.
  double angle = 0.0, root_x = 0.0, root_z = 0.0;
  for (int t = 0; t < F; ++t) {
    const float* row = features->values.data() + static_cast<std::size_t>(t) * D;
    const float a = static_cast<float>(angle);
    const glm::quat r_inv = qinv(quat_wxyz(std::cos(a), 0.0f, std::sin(a), 0.0f));
    if (t > 0) {
      const float* prev = row - D;
      const glm::vec3 d = qrot(r_inv, glm::vec3(prev[1], 0.0f, prev[2]));
      root_x += d.x;
      root_z += d.z;
    }
    const float rx = static_cast<float>(root_x), rz = static_cast<float>(root_z);
    glm::vec3* p = out.frame(t);
    p[0] = glm::vec3(rx, row[3], rz);
    const float* ric = row + 4;
    for (int j = 1; j < J; ++j, ric += 3) {
      const glm::vec3 v = qrot(r_inv, glm::vec3(ric[0], ric[1], ric[2]));
      p[j] = glm::vec3(v.x + rx, v.y, v.z + rz);
    }
    angle += row[0];
  }
}

// ---------------------------------------------------------------------------------------------
// recover_from_rot

void RecoverFromRotJob::validate() const {
  validate_features(features, skeleton, source);
  const SkeletonDef& skel = features_skeleton(skeleton, *features, source);
  if (offsets && static_cast<int>(offsets->size()) != skel.num_joints)
    fail(source, "offsets",
         std::to_string(offsets->size()) + " offsets for the " + std::to_string(skel.num_joints) +
             " joints of the " + skel.name + " skeleton");
  // A 6D rotation whose columns are zero or parallel has no matrix (the official code gives NaN).
  const FeatureLayout layout(skel.num_joints);
  for (int t = 0; t < features->num_frames; ++t) {
    const float* r = features->row(t) + layout.rot6d;
    for (int j = 1; j < skel.num_joints; ++j, r += 6) {
      const glm::vec3 x(r[0], r[1], r[2]), y(r[3], r[4], r[5]);
      const float xx = glm::dot(x, x);
      const glm::vec3 z = glm::cross(x, y);
      if (!(xx > 0.0f) || !(glm::dot(z, z) > 0.0f) || !std::isfinite(xx) || !std::isfinite(glm::dot(z, z)))
        fail(source, "features",
             "frame " + std::to_string(t) + ", joint " + std::to_string(j) +
                 ": 6D rotation has a zero or parallel column pair");
    }
  }
}

JointMotion RecoverFromRotJob::run() const {
  JointMotion out;
  run(out);
  return out;
}

void RecoverFromRotJob::run(JointMotion& out) const {
  validate();
  const SkeletonDef& skel = features_skeleton(skeleton, *features, source);
  const std::vector<glm::vec3>& off = offsets ? *offsets : skel.target_offsets;
  const FeatureLayout layout(skel.num_joints);
  const int F = features->num_frames, J = skel.num_joints;
  out.num_frames = F;
  out.num_joints = J;
  out.fps = features->fps;
  out.positions.resize(static_cast<std::size_t>(F) * J);  // every joint is on a chain: all written
  std::vector<glm::mat3> local(J);

  double angle = 0.0, root_x = 0.0, root_z = 0.0;
  for (int t = 0; t < F; ++t) {
    const float* row = features->row(t);
    const float a = static_cast<float>(angle);
    const glm::quat r_quat = quat_wxyz(std::cos(a), 0.0f, std::sin(a), 0.0f);
    if (t > 0) {
      const float* prev = row - features->dim;
      const glm::vec3 d = qrot(qinv(r_quat), glm::vec3(prev[1], 0.0f, prev[2]));
      root_x += d.x;
      root_z += d.z;
    }
    // The root joins the FK as a 6D rotation too (official quaternion_to_cont6d of r_rot_quat).
    float root6[6];
    quat_to_cont6d(r_quat, root6);
    local[0] = cont6d_to_matrix(root6);
    const float* r6 = row + layout.rot6d;
    for (int j = 1; j < J; ++j, r6 += 6) local[j] = cont6d_to_matrix(r6);

    glm::vec3* p = out.frame(t);
    p[0] = glm::vec3(static_cast<float>(root_x), row[3], static_cast<float>(root_z));
    for (const auto& chain : skel.chains) {
      glm::mat3 R = local[0];
      for (std::size_t k = 1; k < chain.size(); ++k) {
        R = R * local[chain[k]];
        p[chain[k]] = R * off[chain[k]] + p[chain[k - 1]];
      }
    }
    angle += row[0];
  }
}

// ---------------------------------------------------------------------------------------------
// process_file

void ProcessFileJob::validate() const {
  validate_joints(joints, skeleton, 2, source);
  const SkeletonDef& skel = joints_skeleton(skeleton, *joints, source);
  if (target_offsets && static_cast<int>(target_offsets->size()) != skel.num_joints)
    fail(source, "target_offsets",
         std::to_string(target_offsets->size()) + " offsets for the " + std::to_string(skel.num_joints) +
             " joints of the " + skel.name + " skeleton");
  check_threshold(feet_threshold, source);
  const std::vector<glm::vec3>& tgt = target_offsets ? *target_offsets : skel.target_offsets;
  if (!(max_abs(tgt[skel.l_idx1]) + max_abs(tgt[skel.l_idx2]) > 0.0f))
    fail(source, "target_offsets", "the lower-leg bones used for the scale have zero length");
  const glm::vec3* p = joints->frame(0);
  const float src_leg = glm::length(p[skel.l_idx1] - p[skel.parents[skel.l_idx1]]) +
                        glm::length(p[skel.l_idx2] - p[skel.parents[skel.l_idx2]]);
  if (!(src_leg > 0.0f))
    fail(source, "joints", "frame 0: the lower-leg bones used for the scale have zero length");
}

FeatureMotion ProcessFileJob::run() const {
  FeatureMotion out;
  run(out);
  return out;
}

void ProcessFileJob::run(FeatureMotion& out) const {
  validate();
  const SkeletonDef& skel = joints_skeleton(skeleton, *joints, source);
  const std::vector<glm::vec3>& tgt = target_offsets ? *target_offsets : skel.target_offsets;
  const double thre = resolve_threshold(feet_threshold, skel);
  const int F = joints->num_frames, J = skel.num_joints;
  const FeatureLayout layout(J);

  ProcessFileWorkspace local;
  ProcessFileWorkspace& ws = workspace ? *workspace : local;
  with_source(source, [&]() {
    // 1. Uniform skeleton: scale by the lower-leg ratio, IK on the source, FK on the target bones.
    const std::vector<glm::vec3> src = offsets_from_frame(*joints, 0, skel);
    const float src_leg = max_abs(src[skel.l_idx1]) + max_abs(src[skel.l_idx2]);
    const float tgt_leg = max_abs(tgt[skel.l_idx1]) + max_abs(tgt[skel.l_idx2]);
    const float scale = tgt_leg / src_leg;
    ws.roots.resize(F);
    for (int f = 0; f < F; ++f) ws.roots[f] = joints->at(f, 0) * scale;
    inverse_kinematics(*joints, skel, false, ws.rotations);
    JointMotion& pos = ws.positions;
    forward_kinematics(ws.rotations, ws.roots, tgt, skel, joints->fps, pos);

    // 2. Floor: lowest y over all frames and joints. 3. frame-0 root to the XZ origin.
    float floor_y = std::numeric_limits<float>::infinity();
    for (const glm::vec3& v : pos.positions) floor_y = std::min(floor_y, v.y);
    const glm::vec3 origin(pos.at(0, 0).x, floor_y, pos.at(0, 0).z);

    // 4. Face +Z from frame 0 (process_file's own across: r_hip - l_hip + r_sdr - l_sdr).
    const glm::vec3* p0 = pos.frame(0);
    const auto& fj = skel.face_joints;
    glm::dvec3 across = glm::dvec3(p0[fj[0]] - p0[fj[1]]) + glm::dvec3(p0[fj[2]] - p0[fj[3]]);
    across /= std::sqrt(glm::dot(across, across));
    glm::dvec3 fwd(across.z, 0.0, -across.x);  // cross(+Y, across)
    fwd /= std::sqrt(glm::dot(fwd, fwd));
    const glm::quat face = qbetween(glm::vec3(fwd), glm::vec3(0.0f, 0.0f, 1.0f));
    if (!std::isfinite(face.w) || !std::isfinite(face.y))
      fail("", "joints", "frame 0: the facing direction is undefined");
    for (glm::vec3& v : pos.positions) v = qrot(face, v - origin);
    // pos is now the official global_positions.

    // 5. Foot contacts. 6. Smoothed-forward IK: 6D rotations and the root rotation r_rot.
    const std::vector<float>& contacts = ws.contacts;
    foot_contacts_into(pos, skel, thre, ws.contacts);
    inverse_kinematics(pos, skel, true, ws.rotations);
    const std::vector<glm::quat>& quat = ws.rotations;

    out.num_frames = F - 1;
    out.dim = layout.dim;
    out.fps = joints->fps;
    out.values.resize(static_cast<std::size_t>(F - 1) * layout.dim);  // every column is written below
    for (int t = 0; t + 1 < F; ++t) {
      float* row = out.row(t);
      const glm::quat& r = quat[static_cast<std::size_t>(t) * J];
      const glm::quat& r_next = quat[static_cast<std::size_t>(t + 1) * J];
      const glm::vec3* g = pos.frame(t);
      const glm::vec3* g_next = pos.frame(t + 1);

      // Root: angular velocity about Y as arcsin of the y component (half-angle), linear velocity
      // rotated by r_rot[t+1], absolute height.
      // Clamped: a half turn within one frame can round |y| past 1, where arcsin would give NaN.
      row[layout.root_rot_vel] = std::asin(std::clamp(qmul(r_next, qinv(r)).y, -1.0f, 1.0f));
      const glm::vec3 lin = qrot(r_next, g_next[0] - g[0]);
      row[layout.root_lin_vel] = lin.x;
      row[layout.root_lin_vel + 1] = lin.z;
      row[layout.root_y] = g[0].y;

      // 7. RIC: relative to the root in XZ, rotated by r_rot[t].
      float* ric = row + layout.ric;
      for (int j = 1; j < J; ++j, ric += 3) {
        const glm::vec3 v = qrot(r, glm::vec3(g[j].x - g[0].x, g[j].y, g[j].z - g[0].z));
        ric[0] = v.x;
        ric[1] = v.y;
        ric[2] = v.z;
      }
      float* rot = row + layout.rot6d;
      for (int j = 1; j < J; ++j, rot += 6) quat_to_cont6d(quat[static_cast<std::size_t>(t) * J + j], rot);

      // 8. Local velocities of all joints, rotated by r_rot[t] (not t+1).
      float* vel = row + layout.local_vel;
      for (int j = 0; j < J; ++j, vel += 3) {
        const glm::vec3 v = qrot(r, g_next[j] - g[j]);
        vel[0] = v.x;
        vel[1] = v.y;
        vel[2] = v.z;
      }
      std::copy_n(contacts.data() + static_cast<std::size_t>(t) * 4, 4, row + layout.contacts);
    }
    if (global_positions) *global_positions = pos;
  });
}

// ---------------------------------------------------------------------------------------------
// foot contacts

void FootContactsJob::validate() const {
  validate_joints(joints, skeleton, 2, source);
  check_threshold(feet_threshold, source);
}

std::vector<float> FootContactsJob::run() const {
  validate();
  const SkeletonDef& skel = joints_skeleton(skeleton, *joints, source);
  std::vector<float> out;
  foot_contacts_into(*joints, skel, resolve_threshold(feet_threshold, skel), out);
  return out;
}

// ---------------------------------------------------------------------------------------------
// mirroring

void MirrorJointsJob::validate() const { validate_joints(joints, skeleton, 1, source); }

JointMotion MirrorJointsJob::run() const {
  validate();
  const SkeletonDef& skel = joints_skeleton(skeleton, *joints, source);
  const int F = joints->num_frames, J = skel.num_joints;
  JointMotion out(F, J, joints->fps);
  for (int f = 0; f < F; ++f) {
    const glm::vec3* in = joints->frame(f);
    glm::vec3* o = out.frame(f);
    for (int j = 0; j < J; ++j) o[j] = mirror_x(in[skel.mirror[j]]);
  }
  return out;
}

void MirrorFeaturesJob::validate() const { validate_features(features, skeleton, source); }

FeatureMotion MirrorFeaturesJob::run() const {
  validate();
  const SkeletonDef& skel = features_skeleton(skeleton, *features, source);
  const int F = features->num_frames, J = skel.num_joints;
  const FeatureLayout L(J);
  FeatureMotion out(F, L.dim, features->fps);
  for (int t = 0; t < F; ++t) {
    const float* in = features->row(t);
    float* o = out.row(t);
    // A reflection x -> -x turns a Y rotation by a into one by -a; vectors get their x negated.
    o[L.root_rot_vel] = -in[L.root_rot_vel];
    o[L.root_lin_vel] = -in[L.root_lin_vel];
    o[L.root_lin_vel + 1] = in[L.root_lin_vel + 1];
    o[L.root_y] = in[L.root_y];
    for (int j = 1; j < J; ++j) {
      const int m = skel.mirror[j];
      const float* a = in + L.ric + 3 * (m - 1);
      float* b = o + L.ric + 3 * (j - 1);
      b[0] = -a[0];
      b[1] = a[1];
      b[2] = a[2];
      // Local rotation R -> M R M with M = diag(-1, 1, 1): column 0 becomes -M c0, column 1 M c1.
      const float* r = in + L.rot6d + 6 * (m - 1);
      float* s = o + L.rot6d + 6 * (j - 1);
      s[0] = r[0];
      s[1] = -r[1];
      s[2] = -r[2];
      s[3] = -r[3];
      s[4] = r[4];
      s[5] = r[5];
    }
    for (int j = 0; j < J; ++j) {
      const float* a = in + L.local_vel + 3 * skel.mirror[j];
      float* b = o + L.local_vel + 3 * j;
      b[0] = -a[0];
      b[1] = a[1];
      b[2] = a[2];
    }
    // (l_ankle, l_toe, r_ankle, r_toe) -> (r_ankle, r_toe, l_ankle, l_toe)
    o[L.contacts + 0] = in[L.contacts + 2];
    o[L.contacts + 1] = in[L.contacts + 3];
    o[L.contacts + 2] = in[L.contacts + 0];
    o[L.contacts + 3] = in[L.contacts + 1];
  }
  return out;
}

}  // namespace t2m
