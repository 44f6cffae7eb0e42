// How smoothly one motion goes over into the next, measured on joint positions (metres, Y up): the
// measures of a timeline's segment boundaries (docs/timeline.md).
//
//   * Jerk as FlowMDM defines it (Barquero et al., CVPR 2024): per frame t the largest over the
//     joints of |p[t+3] - 3 p[t+2] + 3 p[t+1] - p[t]| (a third difference, no time scaling). Over a
//     window of 60 frames centred on each boundary the jerks of all samples are averaged frame by
//     frame; Peak Jerk (PJ) is the curve's maximum and Area Under the Jerk (AUJ) the sum over the
//     window of |curve - J_real|, J_real the mean jerk of real motions.
//   * Continuity: how far each joint moves from the last frame of a segment to the first of the
//     next, against the 99th percentile of frame-to-frame motion in real clips (per joint), and
//     whether the body snaps back towards the rest pose there.
//
// Jobs in the ozz-animation style: fill the fields, validate() throws t2m::Error naming `source` and
// the field, run() computes.
#pragma once

#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "skeleton/motion.h"
#include "skeleton/skeleton_def.h"

namespace t2m {

// Jerk per frame t = 0 .. frames - 4 (frames - 3 values; none for fewer than 4 frames).
std::vector<double> frame_jerk(const JointMotion& motion);

// One window: a motion and the frame where its next segment starts (the first frame after the boundary).
struct TransitionWindow {
  const JointMotion* joints = nullptr;
  int boundary = 0;
};

struct TransitionJerk {
  std::vector<double> curve;  // window values: mean jerk at frames boundary - window/2 + w
  double peak_jerk = 0.0;     // PJ
  double area_under_jerk = 0.0;  // AUJ
};

struct TransitionJerkJob {
  std::vector<TransitionWindow> windows;  // one per boundary of every sample
  int window = 60;                        // frames, even; jerk frames [b - window/2, b + window/2)
  double real_jerk = 0.0;                 // J_real (MeanJerkJob on real motions)
  std::string source;

  // No window; window not even and positive; J_real negative or not finite; a null motion; a
  // window that does not fit its motion (needs b - window/2 >= 0 and b + window/2 + 3 <= frames).
  void validate() const;
  TransitionJerk run() const;
};

// J_real: the mean of frame_jerk over every frame of every motion.
struct MeanJerkJob {
  std::vector<const JointMotion*> motions;
  std::string source;
  void validate() const;  // no motion, a null one, none with 4 frames or more
  double run() const;
};

// The q-quantile (nearest rank) of each joint's frame-to-frame displacement |p_j[t+1] - p_j[t]| over
// real clips, and of the change of the body's pose in its own frame (PoseInBodyFrame, mean over the
// joints): the limits a boundary is held to.
struct FrameStepLimits {
  std::vector<double> joint;  // per joint, metres
  double pose = 0.0;          // metres (mean over joints)
};

struct FrameStepLimitsJob {
  std::vector<const JointMotion*> motions;
  const SkeletonDef* skeleton = nullptr;
  double quantile = 0.99;
  std::string source;
  // No motion, a null one, joint counts that differ from the skeleton's, no motion of 2 frames or
  // more, a quantile outside (0, 1].
  void validate() const;
  FrameStepLimits run() const;
};

// A frame's joints relative to the pelvis on the ground and turned to face +Z (the facing of
// process_file: cross(+Y, (r_hip - l_hip) + (r_shoulder - l_shoulder))): the pose, whatever the
// position and heading.
std::vector<glm::vec3> pose_in_body_frame(const JointMotion& motion, int frame, const SkeletonDef& skeleton);

struct BoundaryCheck {
  int boundary = 0;
  double worst_ratio = 0.0;  // max over joints of step_j / limit_j
  int worst_joint = 0;
  bool jump = false;         // some joint moved more than its limit
  // How much closer to the rest pose the body is after the boundary than before it (mean joint
  // distance in the body frame, metres; positive: towards rest), and whether that exceeds the
  // real clips' pose-change limit (a snap back to rest).
  double towards_rest = 0.0;
  bool snap = false;
};

struct BoundaryContinuityJob {
  const JointMotion* joints = nullptr;
  std::vector<int> boundaries;             // first frames of the later segments
  const FrameStepLimits* limits = nullptr;
  const std::vector<glm::vec3>* rest_pose = nullptr;  // in the body frame (pose_in_body_frame)
  const SkeletonDef* skeleton = nullptr;
  std::string source;
  // Null inputs; joint counts that disagree; a boundary outside 1 .. frames - 1; limits that are
  // not positive.
  void validate() const;
  std::vector<BoundaryCheck> run() const;
};

}  // namespace t2m
