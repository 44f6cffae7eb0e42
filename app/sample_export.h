// One generated sample written to a folder as `t2m sample` lays it out: <stem>_features.npy,
// <stem>_joints.npy, <stem>.bvh, <stem>.glb and <stem>.gltf (these three for the t2m skeleton only) and <stem>.json (text, tokens, length, seed,
// bundle, threads, precision and the attention weights of every step). Every file goes through the atomic writers.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "model/sampler.h"

namespace t2m::app {

struct SampleExport {
  std::filesystem::path dir;     // must exist
  std::string stem;              // "sample_00"
  std::uint64_t seed = 0;        // the request's seed (the json also records sample_seed(seed, k))
  std::filesystem::path bundle;  // recorded in the json
  int threads = 0;               // recorded in the json
  std::string precision;         // the generator's arithmetic (sampler::precision_name), recorded
  bool features = true, joints = true, json = true;
  bool bvh = true;               // the SMPL rig exists for the t2m skeleton only
  bool glb = false, gltf = false;  // glTF 2.0, binary and text (t2m skeleton only)
  double fps = 0.0;              // > 0: joints, BVH and glTF at this rate (resample.h); features stay at 20
};

// "npy,bvh,glb" -> the file switches of `where` (features, joints, npy = both, bvh, glb, gltf); json
// is always written. Throws t2m::Error naming `field` for an unknown or empty name.
void parse_export_formats(const std::string& list, SampleExport& where, const std::string& field = "--format");

// Writes the files and returns their paths.
std::vector<std::filesystem::path> write_sample_files(const SampleExport& where, const sampler::TextInput& text,
                                                      const sampler::Sample& sample);

}  // namespace t2m::app
