// Sampling motions from text with a model bundle (digest §3):
//   text -> tokens (model/text front end) -> length distribution (50 classes) -> a length, sampled or
//   given -> N samples generated together in one batch (prior, generator, attention step by step, then
//   the snippet decoder) -> de-normalised features -> joints (recover_from_ric).
// Torch-free header: the networks live behind a pimpl.
//
// Determinism: every sample k has its own random generator seeded from (seed, k); it draws that
// sample's length, then its prior noise step by step. The network calls are batched, but nothing a
// sample draws depends on the others, so sample k of a seed is the same for N = 1 and N = 8 (up to
// the float rounding of batched matrix products), for a given thread count and bundle.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "model/bundle.h"
#include "skeleton/motion.h"

namespace t2m::sampler {

inline constexpr int kMinFrames = 4;    // one snippet code
inline constexpr int kMaxFrames = 196;  // 49 codes, max_motion_length
inline constexpr int kMaxRedraws = 2;   // a sampled length below the minimum is redrawn at most twice
inline constexpr int kMaxSamples = 64;  // per call

// The arithmetic of the generator's per-step linear layers (model/t2m_nets.h StepPrecision).
//   auto: fp16 when the bundle's generator weights are float16 values (a float16 bundle, such as
//         the bundled model): exactly the fp32 result, reading half the bytes; fp32 otherwise.
//   fp32: the official float32 arithmetic.
//   fp16: weights rounded to IEEE half, float32 sums (F16C converts them; half the memory traffic).
//   int8: weights as int8 with a float scale per row (a quarter of the traffic), each layer's input
//         rounded to int16 per sample, integer sums (model/batched_gemv.h).
//   bf16: bfloat16 weights and layer inputs, float32 accumulation (oneDNN); fast only with bf16 hardware.
// The reduced ones deviate from fp32 by rounding (bench/model_bench and tests/sampler_test show how much).
enum class Precision { kAuto, kFp32, kFp16, kInt8, kBf16 };
const char* precision_name(Precision precision);  // "auto", "fp32", "fp16", "int8", "bf16"
// One of those names; throws t2m::Error naming `source` otherwise.
Precision parse_precision(const std::string& text, const std::string& source = "--precision");

struct SamplerOptions {
  int threads = 0;  // intra-op threads for the networks; 0 = all hardware threads
  Precision precision = Precision::kAuto;
  std::string wordnet_dir = "/usr/share/wordnet";  // for the caption tokenizer (Debian wordnet-base)
};

// The text as the networks see it.
struct TextInput {
  std::string text;
  std::vector<std::string> tokens;  // "word/UPOS" caption tokens actually used (at most 20)
  int dropped_tokens = 0;           // tokens beyond 20 that were cut
  int cap_len = 0;                  // tokens + sos + eos
  std::vector<std::string> unknown_words;  // not in the vocabulary (they use the 'unk' vector)
};

struct LengthDistribution {
  std::vector<double> probabilities;  // num_classes entries; class c = c codes = c * unit_length frames
  int unit_length = 4;
  double fps = 20.0;
  int most_likely_class() const;
  double seconds_of(int cls) const { return cls * unit_length / fps; }
};

// A length given by the user: "64" (frames), "3.2s" (seconds) or "3.2 s". Throws t2m::Error naming
// `source` for anything else.
struct LengthSpec {
  double value = 0.0;
  bool seconds = false;
};
LengthSpec parse_length(const std::string& text, const std::string& source = "--length");
// Frames for a given length: rounded to the nearest multiple of unit_length; the length before rounding
// must lie within [4, 196] frames. Throws t2m::Error naming `source` otherwise.
int resolve_length_frames(const LengthSpec& spec, double fps, int unit_length, const std::string& source = "--length");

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

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The seed of sample k's generator: a SplitMix64 mix of (seed, k), so neighbouring seeds and samples
// get unrelated streams.
std::uint64_t sample_seed(std::uint64_t seed, int k);

}  // namespace t2m::sampler
