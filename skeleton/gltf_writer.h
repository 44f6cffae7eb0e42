// glTF 2.0 export of a rig animation (rig_animation.h), for game engines and 3D tools (Unity's
// glTFast, Unreal's Interchange, Blender, three.js, the Windows and macOS previewers):
// - every rig node is a glTF node with its name and its rest offset as translation (identity
//   rotation: the rest pose of the skeleton's offsets); all of them are the joints of one skin;
// - one animation "motion": a LINEAR rotation track (quaternion) for every node that rotates and a
//   translation track for the root, at the rig's frame rate;
// - a skinned body so that a viewer shows a figure, not only an armature: a capsule around every
//   bone (about 5000 triangles), each vertex bound with weight 1 to the node that orients its bone.
// Units metres, Y up, facing +Z (HumanML3D's own axes are glTF's). .glb is the binary container;
// .gltf is the JSON form with its buffer embedded as a base64 data URI, so either is one file.
#pragma once

#include <filesystem>
#include <string>

#include "skeleton/rig_animation.h"

namespace t2m {

bool is_gltf_path(const std::filesystem::path& path);  // .glb or .gltf (any case)
bool is_glb_path(const std::filesystem::path& path);   // .glb

struct GltfExportJob {
  const RigAnimation* rig = nullptr;  // >= 2 frames (an animation needs a duration)
  bool binary = true;                 // .glb; false: .gltf text
  bool body = true;                   // the capsule mesh and its skin binding
  std::string source;                 // file name for error messages (optional)

  void validate() const;              // throws t2m::Error
  std::string run() const;            // the file's bytes
};

// GltfExportJob through t2m::AtomicFile; .glb or .gltf by the extension (anything else is an
// error). Errors name `path`.
void write_gltf(const std::filesystem::path& path, const RigAnimation& rig);

}  // namespace t2m
