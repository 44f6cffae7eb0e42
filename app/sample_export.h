// One generated sample written to a folder as `t2m sample` lays it out: <stem>_features.npy,
// <stem>_joints.npy, <stem>.bvh (t2m skeleton only) and <stem>.json (text, tokens, length, seed,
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
};

// Writes the files and returns their paths.
std::vector<std::filesystem::path> write_sample_files(const SampleExport& where, const sampler::TextInput& text,
                                                      const sampler::Sample& sample);

}  // namespace t2m::app
