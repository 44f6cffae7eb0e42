// Writing motions as BVH: a generic writer for any BvhMotion, and the conversion of a HumanML3D
// joint motion (22 SMPL joints, metres) into an SMPL rig that Blender's importer reads as is.
//
// Why the SMPL rig has 27 joints, not 22: the official IK (kinematics.h) gives every BONE its own
// rotation, and three bones leave the pelvis and three leave spine3. A BVH joint has one rotation
// for all its child bones, so with the target OFFSETs (hips at exactly +-x of the pelvis) a
// 22-joint rig could not reproduce a hip or collar whose direction differs from the rest pose.
// Each of the five official chains therefore starts with a zero-length joint
// "<start>_to_<first>" (e.g. pelvis_to_left_hip, like CMU's LHipJoint) carrying the rotation of
// the chain's first bone. Every other joint carries the rotation of the bone to its child, leaves
// have identity local rotations and an End Site. The 22 SMPL joints keep the names of
// t2m_skeleton() (what rig_map's "t2m-smpl22" map reads back).
//
// Exactness: parsing the file and running BVH FK gives FK(IK(joints), target_offsets) of the
// official kinematics (to float/printing precision, far below 1 mm): bone directions are kept,
// bone lengths become the target skeleton's. Motions that already have the target's bone
// lengths (all HumanML3D new_joints) come back as they were.
#pragma once

#include <filesystem>
#include <string>

#include "skeleton/bvh.h"
#include "skeleton/motion.h"
#include "skeleton/rig_animation.h"

namespace t2m {

// BVH text of any motion (the inverse of parse_bvh up to number formatting): offsets and frame
// values with 9 significant digits, so values read from other files come back exactly.
std::string format_bvh(const BvhMotion& motion);
// format_bvh through t2m::AtomicFile.
void write_bvh(const std::filesystem::path& path, const BvhMotion& motion);

// The SMPL rig for a t2m JointMotion (22 joints, metres): root "pelvis" with
// Xposition Yposition Zposition Zrotation Xrotation Yrotation, every other joint
// Zrotation Xrotation Yrotation (R = Rz Rx Ry), Frame Time = 1 / motion.fps (0.05 at 20 fps).
// The root's rotation is the body's facing (a yaw from hips and shoulders); it only orients
// the rig in Blender, as the chain-start joints are computed relative to it.
// Throws t2m::Error (field "joints") for a motion that is not 22 finite joints with >= 1 frame, or
// one whose bones the IK cannot orient (zero-length bones).
BvhMotion t2m_joints_to_bvh(const JointMotion& joints);

// The two halves of t2m_joints_to_bvh. t2m_rig_animation is the per-bone solve (the 32 nodes of
// the rig above, end sites included; same errors); rig_to_bvh writes its local rotations as
// Z X Y Euler channels, unwrapped so consecutive frames never jump by more than 180 degrees.
RigAnimation t2m_rig_animation(const JointMotion& joints);
BvhMotion rig_to_bvh(const RigAnimation& rig);
// rig_to_bvh + write_bvh (for a rig that was resampled).
void write_rig_bvh(const std::filesystem::path& path, const RigAnimation& rig);

// t2m_joints_to_bvh + write_bvh; errors name `path`.
void write_t2m_bvh(const std::filesystem::path& path, const JointMotion& joints);

}  // namespace t2m
