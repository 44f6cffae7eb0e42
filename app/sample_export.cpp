#include "app/sample_export.h"

#include <algorithm>

#include <nlohmann/json.hpp>

#include "skeleton/atomic_file.h"
#include "skeleton/bvh_writer.h"
#include "skeleton/error.h"
#include "skeleton/gltf_writer.h"
#include "skeleton/npy.h"
#include "skeleton/resample.h"

namespace t2m::app {

void parse_export_formats(const std::string& list, SampleExport& w, const std::string& field) {
  w.features = w.joints = w.bvh = w.glb = w.gltf = false;
  std::size_t start = 0;
  int given = 0;
  while (start <= list.size()) {
    const std::size_t comma = std::min(list.find(',', start), list.size());
    const std::string name = list.substr(start, comma - start);
    start = comma + 1;
    if (name.empty()) continue;
    ++given;
    if (name == "features") w.features = true;
    else if (name == "joints") w.joints = true;
    else if (name == "npy") w.features = w.joints = true;
    else if (name == "bvh") w.bvh = true;
    else if (name == "glb") w.glb = true;
    else if (name == "gltf") w.gltf = true;
    else fail("", field, "unknown format '" + name + "' (expected a list of features, joints, npy, bvh, glb, gltf)");
  }
  if (given == 0) fail("", field, "no format given (e.g. npy,bvh,glb)");
}

std::vector<std::filesystem::path> write_sample_files(const SampleExport& where, const sampler::TextInput& text,
                                                      const sampler::Sample& s) {
  namespace fs = std::filesystem;
  using nlohmann::json;
  if (!fs::is_directory(where.dir)) fail(where.dir.string(), "", "the export folder does not exist");
  if (s.attention.size() != static_cast<std::size_t>(s.codes) * static_cast<std::size_t>(text.cap_len))
    fail(where.stem, "attention", "has " + std::to_string(s.attention.size()) + " weights for " +
                                      std::to_string(s.codes) + " steps x " + std::to_string(text.cap_len) + " tokens");
  if (where.fps != 0.0) check_export_fps(where.fps, where.stem, "fps");
  const bool resample = where.fps != 0.0 && where.fps != static_cast<double>(s.joints.fps);
  // One rig solve (and resampling) for BVH, glTF and resampled joints.
  RigAnimation rig;
  if (where.bvh || where.glb || where.gltf || (where.joints && resample)) {
    try {
      rig = t2m_rig_animation(s.joints);
    } catch (const Error& e) {
      fail(where.stem, "", e.what());
    }
    if (resample) {
      ResampleJob job;
      job.rig = &rig;
      job.fps = where.fps;
      job.source = where.stem;
      rig = job.run();
    }
  }
  std::vector<fs::path> written;
  if (where.features) {
    written.push_back(where.dir / (where.stem + "_features.npy"));
    write_features_npy(written.back(), s.features);
  }
  if (where.joints) {
    written.push_back(where.dir / (where.stem + "_joints.npy"));
    write_joints_npy(written.back(), resample ? rig_joints(rig) : s.joints);
  }
  if (where.bvh) {
    written.push_back(where.dir / (where.stem + ".bvh"));
    write_rig_bvh(written.back(), rig);
  }
  for (const auto& [on, ext] : {std::pair<bool, const char*>{where.glb, ".glb"}, {where.gltf, ".gltf"}}) {
    if (!on) continue;
    written.push_back(where.dir / (where.stem + ext));
    write_gltf(written.back(), rig);
  }
  if (!where.json) return written;
  json j = {{"text", text.text}, {"tokens", text.tokens}, {"dropped_tokens", text.dropped_tokens},
            {"cap_len", text.cap_len}, {"unknown_words", text.unknown_words}};
  j["sample"] = s.index;
  j["seed"] = where.seed;
  j["sample_seed"] = sampler::sample_seed(where.seed, s.index);
  j["length"] = {{"frames", s.frames}, {"seconds", s.frames / static_cast<double>(s.features.fps)},
                 {"codes", s.codes}, {"sampled", s.length_sampled}, {"draws", s.length_draws}};
  j["fps"] = s.features.fps;
  j["export_fps"] = resample ? where.fps : static_cast<double>(s.features.fps);  // joints, BVH, glTF
  j["bundle"] = where.bundle.empty() ? std::string() : fs::absolute(where.bundle).string();
  j["threads"] = where.threads;
  j["precision"] = where.precision;
  json att = json::array();
  for (int i = 0; i < s.codes; ++i) {
    const auto first = s.attention.begin() + static_cast<std::ptrdiff_t>(i) * text.cap_len;
    att.push_back(std::vector<float>(first, first + text.cap_len));
  }
  j["attention"] = att;  // per step, weight of each of the cap_len tokens (sos ... eos)
  written.push_back(where.dir / (where.stem + ".json"));
  write_file_atomic(written.back(), j.dump(1) + "\n");
  return written;
}

}  // namespace t2m::app
