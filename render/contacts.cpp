#include "render/contacts.h"

#include <algorithm>
#include <string>

#include <glm/geometric.hpp>

#include "skeleton/error.h"

namespace t2m::render {

std::array<int, 4> contact_joints(const SkeletonDef& skeleton) {
  return {skeleton.fid_l[0], skeleton.fid_l[1], skeleton.fid_r[0], skeleton.fid_r[1]};
}

std::vector<FootContacts> compute_foot_contacts(const JointMotion& motion, const SkeletonDef& skeleton) {
  if (motion.num_joints != skeleton.num_joints)
    fail("", "contacts",
         "the motion has " + std::to_string(motion.num_joints) + " joints, the " + skeleton.name +
             " skeleton " + std::to_string(skeleton.num_joints));
  std::vector<FootContacts> out(static_cast<std::size_t>(std::max(motion.num_frames, 0)), FootContacts{});
  const auto joints = contact_joints(skeleton);
  for (int t = 0; t + 1 < motion.num_frames; ++t)
    for (int i = 0; i < 4; ++i) {
      const glm::vec3 d = motion.at(t + 1, joints[i]) - motion.at(t, joints[i]);
      out[t][i] = glm::dot(d, d) < skeleton.feet_threshold;
    }
  if (motion.num_frames >= 2) out.back() = out[out.size() - 2];
  return out;
}

std::vector<FootContacts> contacts_from_features(const FeatureMotion& features, const SkeletonDef& skeleton) {
  if (features.dim != skeleton.feature_dim())
    fail("", "contacts",
         "features have width " + std::to_string(features.dim) + ", the " + skeleton.name + " skeleton needs " +
             std::to_string(skeleton.feature_dim()));
  const FeatureLayout layout(skeleton.num_joints);
  std::vector<FootContacts> out(static_cast<std::size_t>(features.num_frames));
  for (int t = 0; t < features.num_frames; ++t)
    for (int i = 0; i < 4; ++i) out[t][i] = features.row(t)[layout.contacts + i] > 0.5f;
  return out;
}

}  // namespace t2m::render
