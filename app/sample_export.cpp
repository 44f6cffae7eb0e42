#include "app/sample_export.h"

#include <nlohmann/json.hpp>

#include "skeleton/atomic_file.h"
#include "skeleton/bvh_writer.h"
#include "skeleton/error.h"
#include "skeleton/npy.h"

namespace t2m::app {

std::vector<std::filesystem::path> write_sample_files(const SampleExport& where, const sampler::TextInput& text,
                                                      const sampler::Sample& s) {
  namespace fs = std::filesystem;
  using nlohmann::json;
  if (!fs::is_directory(where.dir)) fail(where.dir.string(), "", "the export folder does not exist");
  if (s.attention.size() != static_cast<std::size_t>(s.codes) * static_cast<std::size_t>(text.cap_len))
    fail(where.stem, "attention", "has " + std::to_string(s.attention.size()) + " weights for " +
                                      std::to_string(s.codes) + " steps x " + std::to_string(text.cap_len) + " tokens");
  std::vector<fs::path> written;
  if (where.features) {
    written.push_back(where.dir / (where.stem + "_features.npy"));
    write_features_npy(written.back(), s.features);
  }
  if (where.joints) {
    written.push_back(where.dir / (where.stem + "_joints.npy"));
    write_joints_npy(written.back(), s.joints);
  }
  if (where.bvh) {
    written.push_back(where.dir / (where.stem + ".bvh"));
    write_t2m_bvh(written.back(), s.joints);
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
