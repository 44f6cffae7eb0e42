#include "skeleton/rig_animation.h"

#include <algorithm>

namespace t2m {

std::vector<glm::dvec3> rig_node_positions(const RigAnimation& rig, int frame) {
  const std::size_t N = rig.num_nodes();
  std::vector<glm::dvec3> pos(N);
  std::vector<glm::dquat> world(N);
  const glm::dquat* local = rig.frame(frame);
  for (std::size_t n = 0; n < N; ++n) {
    const RigNode& node = rig.nodes[n];
    if (node.parent < 0) {
      world[n] = local[n];
      pos[n] = rig.root[static_cast<std::size_t>(frame)] + node.offset;
    } else {
      const std::size_t p = static_cast<std::size_t>(node.parent);
      world[n] = world[p] * local[n];
      pos[n] = pos[p] + world[p] * node.offset;
    }
  }
  return pos;
}

JointMotion rig_joints(const RigAnimation& rig) {
  int J = 0;
  for (const RigNode& n : rig.nodes) J = std::max(J, n.smpl + 1);
  JointMotion out(rig.num_frames, J, static_cast<float>(rig.fps));
  for (int f = 0; f < rig.num_frames; ++f) {
    const std::vector<glm::dvec3> pos = rig_node_positions(rig, f);
    for (std::size_t n = 0; n < rig.nodes.size(); ++n)
      if (rig.nodes[n].smpl >= 0) out.at(f, rig.nodes[n].smpl) = glm::vec3(pos[n]);
  }
  return out;
}

}  // namespace t2m
