// A small valid bundle for the bundle and sampler tests: the official-modules fixture weights (seeded
// official networks at small, distinct sizes) with its config, HumanML3D's Mean/Std with the official
// ×1/25 feature scaling of the root and foot-contact dims, and a few words with deterministic vectors.
#pragma once

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "model/bundle.h"
#include "model/safetensors.h"
#include "shared_data.h"
#include "skeleton/npy.h"

namespace t2m::test {

inline const char* kFixtureWeights = "reference/fixtures/official_modules/weights.safetensors";
inline const char* kFixtureConfig = "reference/fixtures/official_modules/fixtures.json";

inline std::vector<std::string> fixture_words() {
  return {"sos",   "eos",  "unk",  "a",    "man",   "person", "walk", "kick",   "jump",   "forward", "left",
          "right", "leg",  "the",  "turn", "around", "wave",  "hand", "his",    "and",    "run",     "slowly",
          "back",  "then", "sit",  "down", "stand",  "up",    "arm",  "circle", "in",     "throw",   "ball"};
}

inline nets::NetConfig fixture_config() {
  std::ifstream in(shared_path(kFixtureConfig));
  const auto j = nlohmann::json::parse(in);
  return nets::NetConfig::from_json(j.at("config"), kFixtureConfig);
}

// The pieces of a valid bundle; `weights` keeps the fixture file mapped.
struct FixtureBundle {
  std::shared_ptr<safetensors::File> file;
  safetensors::Writer weights;
  bundle::BundleContents contents;
};

inline std::unique_ptr<FixtureBundle> make_fixture_contents(bool as_f16 = false) {
  auto fb = std::make_unique<FixtureBundle>();
  fb->file = std::make_shared<safetensors::File>(shared_path(kFixtureWeights));
  std::vector<std::vector<std::uint16_t>> halves;
  for (const auto& v : fb->file->tensors()) {
    if (as_f16) {
      const std::vector<float> f = safetensors::decode_f32(v);
      std::vector<std::uint16_t> h(f.size());
      for (std::size_t i = 0; i < f.size(); ++i) h[i] = safetensors::float_to_half(f[i]);
      fb->weights.add_copy(v.name, safetensors::Dtype::F16, v.shape, h.data(), h.size() * 2);
    } else {
      fb->weights.add(v.name, v.dtype, v.shape, v.data, v.size, fb->file);
    }
  }
  bundle::BundleInfo info = bundle::BundleInfo::t2m();
  info.network = fixture_config();
  info.weights_dtype = as_f16 ? safetensors::Dtype::F16 : safetensors::Dtype::F32;
  info.provenance.source = "official-modules fixture (seeded official networks, small sizes)";
  info.provenance.data = "none (test)";
  info.provenance.commands = {"tests/bundle_fixture.h"};
  info.provenance.code_version = "test";
  info.metrics.push_back({"FID", 1.5, 0.02, "test", "fake value for the round trip"});
  auto& c = fb->contents;
  c.info = info;
  c.mean = read_npy(shared_path("data/humanml3d/Mean.npy")).as_float();
  c.std = read_npy(shared_path("data/humanml3d/Std.npy")).as_float();
  for (int d : {0, 1, 2, 3, 259, 260, 261, 262}) c.std[d] /= 25.0f;  // docs/official_t2m.md §5.6
  c.vocabulary.words = fixture_words();
  c.vocabulary.dim = 300;
  for (std::size_t w = 0; w < c.vocabulary.words.size(); ++w)
    for (int d = 0; d < 300; ++d) c.vocabulary.vectors.push_back(0.3f * std::sin(0.7f * (w + 1) + 0.13f * d * (w % 5 + 1)));
  c.weights = &fb->weights;
  return fb;
}

#define T2M_REQUIRE_FIXTURE_BUNDLE()                       \
  do {                                                     \
    T2M_REQUIRE_SHARED(::t2m::test::kFixtureWeights);      \
    T2M_REQUIRE_SHARED(::t2m::test::kFixtureConfig);       \
    T2M_REQUIRE_SHARED("data/humanml3d/Mean.npy");         \
    T2M_REQUIRE_SHARED("data/humanml3d/Std.npy");          \
  } while (0)

// A fresh, empty temporary folder removed at the end of the test.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    path = std::filesystem::temp_directory_path() /
           ("t2m_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter()++));
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  static int& counter() {
    static int n = 0;
    return n;
  }
};

}  // namespace t2m::test
