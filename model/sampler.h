// Sampling motions from text with a model bundle (docs/official_t2m.md §3): N samples of one text, through the one
// generation pipeline (model/generation.h), which `t2m eval`, the timelines and the benchmarks use too:
//   text -> tokens (model/text front end) -> length distribution (50 classes) -> a length, sampled or
//   given -> the step loop (prior, generator, attention) -> the snippet decoder -> de-normalised
//   features -> joints (recover_from_ric).
// Torch-free header: the networks live behind a pimpl.
//
// Determinism: sample k's random generator is seeded from (seed, k); it draws that sample's length,
// then its prior noise step by step. Sample k of a seed is a function of (text, seed, k, length,
// bundle, precision) only: the same for N = 1 and N = 8 and any thread count, bit for bit in fp32,
// fp16 and int8 (model/generation.h says why), and the same motion `t2m eval` generates for that
// caption and seed (model/evaluation.h).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "model/bundle.h"
#include "model/generation.h"
#include "skeleton/motion.h"

namespace t2m::sampler {

using generation::kMaxFrames;
using generation::kMaxRedraws;
using generation::kMinFrames;
inline constexpr int kMaxSamples = 64;  // per call

using generation::LengthDistribution;
using generation::LengthSpec;
using generation::parse_length;
using generation::parse_precision;
using generation::Precision;
using generation::precision_name;
using generation::resolve_length_frames;
using generation::sample_seed;
using generation::TextInput;

struct SamplerOptions {
  int threads = 0;  // intra-op threads for the networks; 0 = all hardware threads
  Precision precision = Precision::kAuto;
  std::string wordnet_dir = "/usr/share/wordnet";  // for the caption tokenizer (Debian wordnet-base)
};

// Fills `out` (dim values) with the prior noise of `sample` at `step` (a seam for tests and for
// reproducing the official fixtures); unset: N(0, I) from the sample's own generator.
using NoiseFn = std::function<void(int sample, int step, float* out, int dim)>;

struct SampleRequest {
  std::string text;                 // a caption; or, with `tokens`, only a label
  std::vector<std::string> tokens;  // pre-tokenised "word/UPOS" (skips the tokenizer) when non-empty
  int num_samples = 1;
  std::uint64_t seed = 0;
  std::optional<LengthSpec> length;  // unset: sampled from the length estimator per sample
  NoiseFn noise;                     // unset: seeded N(0, I)
};

struct Sample {
  int index = 0;               // k
  int codes = 0;               // snippet codes
  int frames = 0;              // codes * unit_length
  bool length_sampled = false;
  int length_draws = 0;        // multinomial draws made (1 to 3) when sampled
  FeatureMotion features;      // de-normalised HumanML3D features (frames, dim)
  JointMotion joints;          // recover_from_ric (frames, J, 3)
  // Attention over the words at each step: codes x cap_len, step-major (row i = step i).
  std::vector<float> attention;
};

struct SampleResult {
  TextInput text;
  std::optional<LengthDistribution> length;  // when lengths were sampled
  std::vector<Sample> samples;
  int threads = 0;
  Precision precision = Precision::kFp32;  // as resolved (part of what makes a result reproducible)
};

class Sampler {
 public:
  // Builds the networks of `bundle` and loads its weights (errors list every bad tensor).
  explicit Sampler(bundle::Bundle bundle, const SamplerOptions& options = {});
  ~Sampler();
  Sampler(const Sampler&) = delete;
  Sampler& operator=(const Sampler&) = delete;

  // Tokens for a caption. Throws t2m::Error for empty text, text without any word, and text whose
  // words are all outside the vocabulary.
  TextInput encode(const std::string& text) const;
  TextInput encode_tokens(const std::string& label, const std::vector<std::string>& tokens) const;

  // The length estimator's softmax for the text (needs the length_estimator component).
  LengthDistribution length_distribution(const TextInput& text);

  // N samples in one batch. Throws t2m::Error for bad requests (num_samples outside 1..64, a length
  // out of range, no length estimator when a length must be sampled).
  SampleResult sample(const SampleRequest& request);

  const bundle::Bundle& bundle() const;
  int threads() const;
  Precision precision() const;  // as resolved: never kAuto
  // The pipeline underneath (timelines and other batches of items).
  generation::Pipeline& pipeline();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace t2m::sampler
