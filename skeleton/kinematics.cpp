#include "skeleton/kinematics.h"

#include <array>
#include <cmath>
#include <string>

#include "skeleton/error.h"
#include "skeleton/quaternion.h"

namespace t2m {
namespace {

// scipy.ndimage.gaussian_filter1d(sigma=20, truncate=4.0): radius int(4 * 20 + 0.5) = 80,
// weights exp(-k^2 / (2 sigma^2)) normalised to sum 1 (symmetric, so correlation = convolution).
constexpr double kForwardSigma = 20.0;
constexpr int kForwardRadius = 80;

const std::array<double, kForwardRadius + 1>& forward_kernel() {
  static const std::array<double, kForwardRadius + 1> half = [] {
    std::array<double, kForwardRadius + 1> w{};
    double sum = 0.0;
    for (int k = -kForwardRadius; k <= kForwardRadius; ++k)
      sum += std::exp(-0.5 / (kForwardSigma * kForwardSigma) * static_cast<double>(k * k));
    for (int k = 0; k <= kForwardRadius; ++k)
      w[k] = std::exp(-0.5 / (kForwardSigma * kForwardSigma) * static_cast<double>(k * k)) / sum;
    return w;
  }();
  return half;
}

// gaussian_filter1d(x, 20, axis=0, mode='nearest') on a (frames, 3) array of doubles: indices
// outside the clip read the first/last frame, however short the clip.
void smooth_forward_directions(std::vector<glm::dvec3>& fwd) {
  const auto& w = forward_kernel();
  const int n = static_cast<int>(fwd.size());
  std::vector<glm::dvec3> in = fwd;
  const int last = n - 1;
  for (int t = 0; t < n; ++t) {
    glm::dvec3 acc = w[0] * in[t];
    if (t - kForwardRadius >= 0 && t + kForwardRadius <= last) {
      for (int k = 1; k <= kForwardRadius; ++k) acc += w[k] * (in[t + k] + in[t - k]);
    } else {
      for (int k = 1; k <= kForwardRadius; ++k) {
        const int hi = t + k > last ? last : t + k;
        const int lo = t - k < 0 ? 0 : t - k;
        acc += w[k] * (in[hi] + in[lo]);
      }
    }
    fwd[t] = acc;
  }
}

void check_skeleton_size(const SkeletonDef& skel, int num_joints, const char* what) {
  if (num_joints != skel.num_joints)
    fail("", what,
         std::to_string(num_joints) + " joints, but the " + skel.name + " skeleton has " +
             std::to_string(skel.num_joints));
}

[[noreturn]] void fail_frame(const char* what, int frame, int joint, const std::string& problem) {
  fail("", what, "frame " + std::to_string(frame) + ", joint " + std::to_string(joint) + ": " + problem);
}

}  // namespace

std::vector<glm::quat> inverse_kinematics(const JointMotion& joints, const SkeletonDef& skel, bool smooth_forward) {
  std::vector<glm::quat> q;
  inverse_kinematics(joints, skel, smooth_forward, q);
  return q;
}

void inverse_kinematics(const JointMotion& joints, const SkeletonDef& skel, bool smooth_forward,
                        std::vector<glm::quat>& q) {
  const int F = joints.num_frames;
  const int J = joints.num_joints;
  check_skeleton_size(skel, J, "joints");
  if (F < 1) fail("", "joints", "no frames");
  if (joints.positions.size() != static_cast<std::size_t>(F) * J)
    fail("", "joints", "position count does not match frames x joints");

  // Official quirk: inverse_kinematics_np unpacks face_joint_indx (r_hip, l_hip, r_sdr, l_sdr) as
  // (l_hip, r_hip, sdr_r, sdr_l), so its hip vector has the opposite sign to process_file's.
  const int a0 = skel.face_joints[1], a1 = skel.face_joints[0];
  const int b0 = skel.face_joints[2], b1 = skel.face_joints[3];

  // across is float32 like the data; cross with the int64 up vector promotes to float64 in numpy.
  std::vector<glm::dvec3> fwd(F);
  for (int f = 0; f < F; ++f) {
    const glm::vec3* p = joints.frame(f);
    glm::vec3 across = (p[a0] - p[a1]) + (p[b0] - p[b1]);
    across = across / std::sqrt(across.x * across.x + across.y * across.y + across.z * across.z);
    // cross((0,1,0), across) = (across.z, 0, -across.x)
    fwd[f] = glm::dvec3(static_cast<double>(across.z), 0.0, -static_cast<double>(across.x));
  }
  if (smooth_forward) smooth_forward_directions(fwd);

  q.assign(static_cast<std::size_t>(F) * J, quat_identity());
  const glm::vec3 plus_z(0.0f, 0.0f, 1.0f);
  for (int f = 0; f < F; ++f) {
    const glm::dvec3 d = fwd[f] / std::sqrt(glm::dot(fwd[f], fwd[f]));
    glm::quat root = qbetween(glm::vec3(d), plus_z);
    if (f == 0) root = quat_identity();  // official: root_quat[0] = identity, before the chains use it
    if (!std::isfinite(root.w) || !std::isfinite(root.y))
      fail_frame("joints", f, 0, "the facing direction is undefined (hips and shoulders give no horizontal "
                                 "forward vector, or it points exactly along -Z)");
    glm::quat* qf = q.data() + static_cast<std::size_t>(f) * J;
    qf[0] = root;
    const glm::vec3* p = joints.frame(f);
    for (const auto& chain : skel.chains) {
      glm::quat R = root;
      for (std::size_t k = 0; k + 1 < chain.size(); ++k) {
        const int parent = chain[k], child = chain[k + 1];
        glm::vec3 v = p[child] - p[parent];
        v = v / std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
        const glm::quat rot = qbetween(skel.raw_offsets[child], v);
        if (!std::isfinite(rot.w) || !std::isfinite(rot.x) || !std::isfinite(rot.y) || !std::isfinite(rot.z))
          fail_frame("joints", f, child,
                     "bone rotation undefined (zero-length bone, or bone exactly opposite its rest direction)");
        const glm::quat local = qmul(qinv(R), rot);
        qf[child] = local;
        R = qmul(R, local);
      }
    }
  }
}

JointMotion forward_kinematics(const std::vector<glm::quat>& local_rotations, const std::vector<glm::vec3>& root_positions,
                               const std::vector<glm::vec3>& offsets, const SkeletonDef& skel, float fps) {
  JointMotion out;
  forward_kinematics(local_rotations, root_positions, offsets, skel, fps, out);
  return out;
}

void forward_kinematics(const std::vector<glm::quat>& local_rotations, const std::vector<glm::vec3>& root_positions,
                        const std::vector<glm::vec3>& offsets, const SkeletonDef& skel, float fps, JointMotion& out) {
  const int J = skel.num_joints;
  const int F = static_cast<int>(root_positions.size());
  if (local_rotations.size() != static_cast<std::size_t>(F) * J)
    fail("", "rotations",
         std::to_string(local_rotations.size()) + " rotations for " + std::to_string(F) + " frames x " +
             std::to_string(J) + " joints");
  if (static_cast<int>(offsets.size()) != J)
    fail("", "offsets", std::to_string(offsets.size()) + " offsets for " + std::to_string(J) + " joints");

  out.num_frames = F;
  out.num_joints = J;
  out.fps = fps;
  out.positions.assign(static_cast<std::size_t>(F) * J, glm::vec3(0.0f));
  for (int f = 0; f < F; ++f) {
    const glm::quat* qf = local_rotations.data() + static_cast<std::size_t>(f) * J;
    glm::vec3* p = out.frame(f);
    p[0] = root_positions[f];
    for (const auto& chain : skel.chains) {
      glm::quat R = qf[0];
      for (std::size_t k = 1; k < chain.size(); ++k) {
        R = qmul(R, qf[chain[k]]);
        p[chain[k]] = qrot(R, offsets[chain[k]]) + p[chain[k - 1]];
      }
    }
  }
}

std::vector<glm::quat> global_rotations(const std::vector<glm::quat>& local_rotations, const SkeletonDef& skel) {
  const int J = skel.num_joints;
  if (local_rotations.size() % static_cast<std::size_t>(J) != 0)
    fail("", "rotations", std::to_string(local_rotations.size()) + " rotations is not a multiple of " +
                              std::to_string(J) + " joints");
  const std::size_t F = local_rotations.size() / J;
  std::vector<glm::quat> out(local_rotations.size());
  for (std::size_t f = 0; f < F; ++f) {
    const glm::quat* qf = local_rotations.data() + f * J;
    glm::quat* g = out.data() + f * J;
    g[0] = qf[0];
    for (const auto& chain : skel.chains) {
      glm::quat R = qf[0];
      for (std::size_t k = 1; k < chain.size(); ++k) {
        R = qmul(R, qf[chain[k]]);
        g[chain[k]] = R;
      }
    }
  }
  return out;
}

std::vector<glm::vec3> offsets_from_frame(const JointMotion& joints, int frame, const SkeletonDef& skel) {
  check_skeleton_size(skel, joints.num_joints, "joints");
  if (frame < 0 || frame >= joints.num_frames)
    fail("", "frame", std::to_string(frame) + " is outside 0.." + std::to_string(joints.num_frames - 1));
  const glm::vec3* p = joints.frame(frame);
  std::vector<glm::vec3> out(skel.num_joints, glm::vec3(0.0f));
  for (int j = 1; j < skel.num_joints; ++j) {
    const glm::vec3 d = p[j] - p[skel.parents[j]];
    out[j] = skel.raw_offsets[j] * std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
  }
  return out;
}

}  // namespace t2m
