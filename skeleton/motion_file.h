// Reading and writing a motion in any of its four file forms, for the CLI, the renderer and the
// viewer: HumanML3D features (.npy (F, 263|251)), joint positions (.npy (F, 22|21, 3)), BVH
// (.bvh / .bvh.gz, retargeted to the 22 SMPL joints at 20 fps on reading) and glTF (.glb / .gltf,
// written by gltf_writer.h; read back through the joints' names at 20 fps).
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "skeleton/motion.h"
#include "skeleton/skeleton_def.h"

namespace t2m {

enum class MotionForm { Features, Joints, Bvh, Gltf };

const char* motion_form_name(MotionForm form);  // "features", "joints", "bvh", "gltf"
// "features" | "joints" | "bvh" | "gltf"; throws t2m::Error naming `field` otherwise.
MotionForm parse_motion_form(const std::string& name, const std::string& field);
bool is_bvh_path(const std::filesystem::path& path);  // .bvh or .bvh.gz
// The form a file holds: BVH and glTF by extension, else .npy by its shape (2-d features, 3-d joints).
// Reads only the .npy header.
MotionForm guess_motion_form(const std::filesystem::path& path);
// The file name without .npy / .bvh / .bvh.gz / .glb / .gltf.
std::string motion_stem(const std::filesystem::path& path);

struct LoadedMotion {
  MotionForm form = MotionForm::Joints;   // what the file held
  const SkeletonDef* skeleton = nullptr;  // t2m or kit
  FeatureMotion features;                 // filled only when the file held features
  JointMotion joints;                     // always filled (recover_from_ric for features)
  std::string bvh_description;            // for BVH: rig name, joints, source fps
};

// `form` forces the input form (otherwise guessed); `skeleton` forces the skeleton (otherwise from
// the data's width). Throws t2m::Error naming the file for anything unreadable or inconsistent.
LoadedMotion load_motion(const std::filesystem::path& path, std::optional<MotionForm> form = std::nullopt,
                         const SkeletonDef* skeleton = nullptr);

// Writes `motion` as `form`, converting as needed (joints -> features runs process_file; BVH and
// glTF output need the t2m skeleton; glTF is .glb or .gltf by the name). `fps` > 0 resamples
// joints, BVH and glTF (resample.h; 0 keeps the motion's rate); features stay at the model's rate.
// Atomic: the target is complete or absent.
void save_motion(const std::filesystem::path& path, const LoadedMotion& motion, MotionForm form, double fps = 0.0);

// The form an output name asks for: .bvh -> bvh, .glb/.gltf -> gltf, .npy -> `npy_default`;
// throws t2m::Error naming the file for any other name (.bvh.gz included: BVH is written plain).
MotionForm output_form_of(const std::filesystem::path& path, MotionForm npy_default);
// The extension a form is written with (".npy", ".bvh", ".glb").
const char* output_extension(MotionForm form);

}  // namespace t2m
