// The model bundle (assets_spec/bundle.md): one folder with bundle.json, weights.safetensors,
// mean.npy, std.npy, words.txt and word_vectors.npy. Loading validates everything and reports every
// problem at once, each naming the file and the field; writing is atomic (a temporary folder next to
// the target, renamed into place). Torch-free: the weights stay memory-mapped in a safetensors::File.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "model/caption_words.h"
#include "model/net_config.h"
#include "model/safetensors.h"

namespace t2m::bundle {

inline constexpr int kFormatVersion = 1;
inline constexpr const char* kFormatName = "t2m-bundle";

// The file names inside a bundle folder (fixed, so the manifest alone says what is there).
inline constexpr const char* kJsonFile = "bundle.json";
inline constexpr const char* kWeightsFile = "weights.safetensors";
inline constexpr const char* kMeanFile = "mean.npy";
inline constexpr const char* kStdFile = "std.npy";
inline constexpr const char* kWordsFile = "words.txt";
inline constexpr const char* kVectorsFile = "word_vectors.npy";
// The five data files, in manifest order.
const std::vector<std::string>& data_files();
// Files a bundle may carry besides them (listed in the manifest when present): caption_words.json.
const std::vector<std::string>& optional_files();

enum class Component { Generator, LengthEstimator, Evaluator };
const char* component_name(Component component);  // "generator", "length_estimator", "evaluator"
std::optional<Component> parse_component(const std::string& name);
// The checkpoint keys whose state_dicts make up a component ("text_enc", "seq_pri", ...).
const std::vector<std::string>& component_prefixes(Component component);

struct Provenance {
  std::string source;        // what the weights are
  std::string data;          // training data
  std::vector<std::string> commands;
  std::string code_version;
  std::string created;       // ISO 8601 UTC
  std::optional<double> training_time_s;  // absent: unknown
  std::string extra_json = "{}";          // any other provenance keys, as a JSON object text
};

struct Metric {
  std::string name;
  double value = 0.0;
  std::optional<double> conf95;
  std::string split;
  std::string note;
};

struct FileEntry {
  std::string name;
  std::string sha256;  // 64 lower-case hex digits
  std::uint64_t bytes = 0;
};

// Everything bundle.json says.
struct BundleInfo {
  int format_version = kFormatVersion;
  std::string skeleton = "t2m";  // "t2m" or "kit"
  int feature_dim = 263;
  int unit_length = 4;
  double fps = 20.0;
  int min_sample_codes = 10;     // sampled lengths below this are redrawn (at most twice)
  safetensors::Dtype weights_dtype = safetensors::Dtype::F32;  // F32 or F16
  std::vector<Component> components{Component::Generator};
  nets::NetConfig network;
  int vocabulary_size = 0;         // words in words.txt (= rows of word_vectors.npy)
  Provenance provenance;
  std::vector<Metric> metrics;
  std::vector<FileEntry> manifest;  // filled by write_bundle

  bool has(Component component) const;
  // The info of the official t2m / kit configuration with all three components.
  static BundleInfo t2m();
  static BundleInfo kit();
};

struct Vocabulary {
  std::vector<std::string> words;  // row order of `vectors`
  std::vector<float> vectors;      // words.size() x dim, row-major
  int dim = 0;
};

struct Bundle {
  std::filesystem::path dir;
  BundleInfo info;
  std::vector<float> mean, std;  // feature_dim each; std already feature-scaled (bundle.md)
  Vocabulary vocabulary;
  std::shared_ptr<const safetensors::File> weights;  // memory-mapped, validated
  std::optional<CaptionWords> caption_words;  // the training captions' words, when the bundle has them
};

struct LoadOptions {
  bool verify_checksums = true;  // SHA-256 of every file against the manifest (sizes are always checked)
  bool check_finite = true;      // scan every weight for NaN/inf
};

// Every problem found (empty: valid), and the loaded bundle when there were none.
struct CheckReport {
  std::vector<std::string> errors;
  std::optional<Bundle> bundle;
  bool ok() const { return errors.empty(); }
};

CheckReport check_bundle(const std::filesystem::path& dir, const LoadOptions& options = {});
// check_bundle, throwing one t2m::Error listing every problem (one per line) when there are any.
Bundle load_bundle(const std::filesystem::path& dir, const LoadOptions& options = {});

// The names and shapes the weights of `components` must have for `network`, in the order of
// nets::T2MNets::entries() (generator, estimator, evaluator), computed from the config alone
// (model/weight_names.cpp, torch-free). Throws t2m::Error for a network config that cannot build them.
struct ExpectedTensor {
  std::string name;
  std::vector<std::int64_t> shape;
};
std::vector<ExpectedTensor> expected_weights(const nets::NetConfig& network,
                                             const std::vector<Component>& components);
// The same read off the libtorch modules, built on the fly (bundle_weights.cpp): what the table is tested against.
std::vector<ExpectedTensor> expected_weights_from_modules(const nets::NetConfig& network,
                                                          const std::vector<Component>& components);

// What write_bundle writes. `weights` holds every tensor (already in info.weights_dtype storage).
struct BundleContents {
  BundleInfo info;
  std::vector<float> mean, std;
  Vocabulary vocabulary;
  const safetensors::Writer* weights = nullptr;
  std::optional<CaptionWords> caption_words;  // written as caption_words.json when set
};

// Validates the contents as load_bundle would (fields, sizes; every problem in one t2m::Error), writes
// the files into "<parent>/.<name>.tmp.<pid>", fills the manifest, writes bundle.json, renames the
// folder onto `dir` (an existing bundle is replaced; any other existing folder is refused) and
// returns the info with its manifest.
BundleInfo write_bundle(const std::filesystem::path& dir, const BundleContents& contents);

// bundle.json text for an info (manifest included); and its parser, which collects problems.
std::string info_to_json(const BundleInfo& info);
BundleInfo info_from_json(const std::string& text, const std::string& source, std::vector<std::string>& errors);

// SHA-256 of a file as 64 lower-case hex digits (OpenSSL). Throws t2m::Error naming the file.
std::string sha256_file(const std::filesystem::path& path);

}  // namespace t2m::bundle
