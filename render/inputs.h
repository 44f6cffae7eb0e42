// What `t2m render` and `t2m view` read: motion files of every kind the skeleton layer knows, made
// ready to draw (metres, floor at y = 0 as the official plots do), and the --size argument.
#pragma once

#include <filesystem>
#include <string>

#include <glm/vec2.hpp>

#include "render/contacts.h"
#include "render/scene.h"
#include "skeleton/motion.h"
#include "skeleton/skeleton_def.h"

namespace t2m::render {

struct LoadedMotion {
  JointMotion joints;                    // metres, Y up, lowest point of the whole motion at y = 0
  const SkeletonDef* skeleton = nullptr; // t2m (22 joints) or kit (21)
  std::vector<FootContacts> contacts;    // from the contact features when the file had features
  std::string label;                     // the file's stem, for captions and grid labels
  std::string kind;                      // "joints", "features" or "bvh (<rig>)"
};

// Reads joints (.npy (F, 22|21, 3)), features (.npy (F, 263|251), through recover_from_ric) or BVH
// (.bvh / .bvh.gz, retargeted to the 22 SMPL joints at 20 fps). KIT motions (millimetres) are
// scaled to metres. Throws t2m::Error naming the file for anything else.
LoadedMotion load_motion_file(const std::filesystem::path& path);

// A track that draws `m` (which must outlive it): its joints, skeleton, contacts and label.
MotionTrack track_of(const LoadedMotion& m);

// Shifts the motion so its lowest joint over all frames is at y = 0 (plot_3d_motion's floor).
void put_on_floor(JointMotion& motion);

// "WxH" with both sides in 1..limit; throws t2m::Error naming `field` otherwise.
glm::ivec2 parse_size(const std::string& text, const std::string& field = "--size", int limit = 8192);

}  // namespace t2m::render
