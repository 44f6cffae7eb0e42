// One sample of a timeline written to a folder as `t2m sample --timeline` lays it out: <stem>_features.npy
// and <stem>_joints.npy (the whole motion), <stem>.bvh and <stem>.glb / .gltf (t2m skeleton only) and <stem>.json (the
// segments' texts, tokens, start frames and lengths, the boundaries, seed, bundle, threads,
// precision and each segment's attention). Every file goes through the atomic writers.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "model/timeline.h"

namespace t2m::app {

struct TimelineExport {
  std::filesystem::path dir;     // must exist
  std::string stem;              // "timeline_00"
  std::filesystem::path source;  // the timeline file (recorded)
  std::uint64_t seed = 0;
  std::filesystem::path bundle;
  bool bvh = true;
  bool glb = false, gltf = false;  // glTF 2.0 of the whole motion (skeleton/gltf_writer.h)
};

// Writes the files of sample `k` of `result` and returns their paths.
std::vector<std::filesystem::path> write_timeline_files(const TimelineExport& where, const timeline::TimelineRequest& request,
                                                        const timeline::TimelineResult& result, std::size_t k);

// The JSON of a timeline sample (what write_timeline_files writes as <stem>.json).
std::string timeline_json(const TimelineExport& where, const timeline::TimelineRequest& request,
                          const timeline::TimelineResult& result, std::size_t k);

}  // namespace t2m::app
