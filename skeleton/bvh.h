// BVH (Biovision Hierarchy) motion files: parsing any hierarchy and channel order, from plain
// ".bvh" and gzip ".bvh.gz" alike, and forward kinematics to global joint positions.
//
// Conventions, as the common readers (Blender's importer among them) use them:
// - A joint's rotation channels compose in the order listed: "Zrotation Xrotation Yrotation"
//   means R = Rz * Rx * Ry acting on column vectors (degrees in the file).
// - A position channel REPLACES that component of the joint's OFFSET (the Bandai-Namco files,
//   where every joint has six channels, store the offsets again in them; CMU has them on the
//   root only, whose OFFSET is zero). p_joint = p_parent + Rg_parent * translation.
// - End Sites become joints too (is_end_site, no channels, name "<parent>_End"): some rigs put
//   the head top or toe tip there. Position outputs leave them out unless asked.
// Errors are t2m::Error "<file>: line N: problem".
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include "skeleton/motion.h"

namespace t2m {

enum class BvhChannel : std::uint8_t { Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation };

const char* bvh_channel_name(BvhChannel c);

struct BvhJoint {
  std::string name;
  int parent = -1;                     // index into BvhMotion::joints; parents come before children
  glm::dvec3 offset{0.0};
  std::vector<BvhChannel> channels;    // in file order
  int first_channel = 0;               // column of channels[0] in a frame row
  bool is_end_site = false;
};

struct BvhMotion {
  std::string source;                  // file name for messages
  std::vector<BvhJoint> joints;        // depth-first, file order
  int num_frames = 0;
  double frame_time = 0.0;             // seconds
  int channels_per_frame = 0;
  std::vector<double> values;          // num_frames * channels_per_frame, frame-major

  // 1 / frame_time, snapped to the nearest integer when within 0.01 % of it: files store the frame
  // time rounded (0.0333333, .0083333), and 120 -> 20 fps should stay an exact stride.
  double fps() const;
  const double* frame(int f) const { return values.data() + static_cast<std::size_t>(f) * channels_per_frame; }
  // Index of the joint with this name (end sites included), or -1.
  int find(std::string_view name) const;
  // Joints that are not end sites, in file order (the joint order of bvh_positions without end sites).
  std::vector<int> real_joints() const;
};

// Reads .bvh or gzip-compressed .bvh (detected from the content, not the name).
BvhMotion read_bvh(const std::filesystem::path& path);
// Parses BVH text; `source` names the text in error messages.
BvhMotion parse_bvh(std::string_view text, const std::string& source);

// Per-frame local transforms of every joint (end sites: identity rotation, their OFFSET).
// Index f * joints.size() + j.
struct BvhLocalPose {
  std::vector<glm::dquat> rotations;
  std::vector<glm::dvec3> translations;
};
BvhLocalPose bvh_local_pose(const BvhMotion& motion);

struct BvhPositionOptions {
  // Output rate; 0 keeps the file's frames. Resampling interpolates the LOCAL transforms (slerp of
  // each joint's rotation, lerp of its translation) between the two nearest source frames and
  // then runs FK, so bone lengths stay exact (lerping global positions would shorten them).
  // When the source rate is an integer multiple of the target (120 -> 20) this is a plain stride,
  // as HumanML3D's own downsampling.
  double target_fps = 0.0;
  bool include_end_sites = false;
  double scale = 1.0;                  // multiplies every output position (e.g. cm -> m: 0.01)
};

// Global joint positions by forward kinematics. Joints: real_joints() order, or with
// include_end_sites every joint in file order (index = BvhMotion::joints index). fps = output rate.
JointMotion bvh_positions(const BvhMotion& motion, const BvhPositionOptions& options = {});

// Number of output frames when resampling `frames` frames from src_fps to dst_fps: every output
// time i / dst_fps that lies within the source's [0, (frames - 1) / src_fps].
int resampled_frame_count(int frames, double src_fps, double dst_fps);

}  // namespace t2m
