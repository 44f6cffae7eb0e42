// Retargeting BVH rigs to the 22 SMPL joints of t2m_skeleton() by joint positions: every SMPL
// joint is a point of the source skeleton (a joint, or a point along a chain of joints where the
// source has no such joint, e.g. SMPL's three spine joints), in metres, Y up, at 20 fps.
//
// Known rigs, detected from their joint names:
//   bandai-namco  Bandai-Namco-Research-Motiondataset (22 joints joint_Root, Hips ... Toes_R; cm)
//   cmu-cgspeed   the cgspeed.com BVH release of the CMU database (31 joints, 01_01.bvh; units of
//                 1/0.45 inch = 0.056444 m, the CMU ASF convention)
//   t2m-smpl22    the 22-joint SMPL rig that bvh_writer writes (metres)
// All three are right-handed and Y up, so "left is +x when the body faces +z" holds as they are:
// positions are only scaled, never rotated (floor, origin and facing are process_file's job).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "skeleton/bvh.h"
#include "skeleton/motion.h"

namespace t2m {

// The point at `fraction` of the arc length of the polyline through the joints in `path`
// (a single joint: that joint's position).
struct RigJointSource {
  std::vector<std::string> path;
  double fraction = 0.0;
};

struct RigMap {
  std::string name;
  double metres_per_unit = 1.0;
  std::array<RigJointSource, 22> joints;  // in t2m_skeleton() joint order

  // Every source joint name the map uses (sorted, unique).
  std::vector<std::string> required_joints() const;
  // Those of required_joints() that `motion` lacks.
  std::vector<std::string> missing_joints(const BvhMotion& motion) const;
};

const std::vector<RigMap>& known_rig_maps();

// The first known rig whose joints are all present. Throws t2m::Error naming the file and, for the
// closest known rig, the joints that are missing.
const RigMap& detect_rig(const BvhMotion& motion);

struct RigMapOptions {
  double fps = 20.0;  // output rate (HumanML3D's); 0 keeps the source rate
};

// Positions of the 22 SMPL joints (metres) from `motion` through `map`. The BVH is resampled on
// its local transforms (see BvhPositionOptions::target_fps) before mapping. Throws t2m::Error for
// missing joints or a motion without frames.
JointMotion map_rig(const BvhMotion& motion, const RigMap& map, const RigMapOptions& options = {});

// detect_rig + map_rig.
JointMotion bvh_to_t2m_joints(const BvhMotion& motion, const RigMapOptions& options = {});

}  // namespace t2m
