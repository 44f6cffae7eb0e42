// The SMPL rig of a t2m motion as rotations: nodes with rest offsets and, per frame, every node's
// local rotation and the root's translation. The BVH writer (bvh_writer.h) turns it into Euler
// channels, the glTF writer (gltf_writer.h) into quaternion tracks, and the resampler
// (resample.h) changes its frame rate; all three start from the one per-bone solve
// (t2m_rig_animation), so BVH and glTF put every joint in the same place.
#pragma once

#include <string>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include "skeleton/motion.h"

namespace t2m {

struct RigNode {
  std::string name;
  int parent = -1;          // index into RigAnimation::nodes; parents come before children
  glm::dvec3 offset{0.0};   // rest translation from the parent, metres
  bool end_site = false;    // leaf tip: never rotates, carries no SMPL joint
  int smpl = -1;            // the t2m joint this node is, or -1 (chain-start joints, end sites)
};

struct RigAnimation {
  std::vector<RigNode> nodes;      // depth first; nodes[0] is the root
  int num_frames = 0;
  double fps = 20.0;
  std::vector<glm::dquat> local;   // num_frames * nodes.size(), frame-major; unit, sign-continuous
  std::vector<glm::dvec3> root;    // root translation per frame

  std::size_t num_nodes() const { return nodes.size(); }
  const glm::dquat* frame(int f) const { return local.data() + static_cast<std::size_t>(f) * nodes.size(); }
  glm::dquat* frame(int f) { return local.data() + static_cast<std::size_t>(f) * nodes.size(); }
  // Seconds from the first to the last frame.
  double duration() const { return num_frames > 1 ? (num_frames - 1) / fps : 0.0; }
};

// World positions of every node on frame f (FK: p = p_parent + R_parent * offset).
std::vector<glm::dvec3> rig_node_positions(const RigAnimation& rig, int frame);
// FK of the nodes that are SMPL joints: a JointMotion of 22 joints at rig.fps.
JointMotion rig_joints(const RigAnimation& rig);

}  // namespace t2m
