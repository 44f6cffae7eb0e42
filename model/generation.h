// The one generation pipeline every caller uses (`t2m sample`, the viewer's worker through
// sampler::Sampler, `t2m eval`'s generated motions, the benchmarks, timelines):
//
//   text -> tokens -> 22 encoded rows (model/text) -> length distribution (the length estimator) ->
//   a length per segment, given or drawn -> the step loop (prior, generator, attention; model/generator_runtime.h)
//   -> the snippet decoder -> de-normalised features -> joints (recover_from_ric), with each step's
//   attention over the words.
//
// One call generates a batch of items. An item is (seed, sample index k, segments); a segment is a
// text of the call and a length (given, or drawn from that text's length distribution). A single
// prompt is an item of one segment; a timeline (docs/timeline.md) has several, generated as one
// motion whose recurrent states and last snippet code carry over each boundary while the text
// condition switches.
//
// Determinism: item k's random generator is seeded by sample_seed(seed, k). It draws segment 0's
// length (if not given), then segment 0's prior noise step by step, then segment 1's length, ...:
// so an item's motion is a function of (its texts, seed, k, lengths, bundle, precision) only,
// whatever else shares the call (other items, texts, samples, batch cuts) and the thread count:
// each text is encoded alone, every sample attends over its own words only, the step loop sums
// each sample's products in one fixed order (model/batched_gemv.h), each sample is decoded alone
// on one thread. Bit for bit in fp32, fp16 and int8; bf16 goes through oneDNN's batched products
// and promises that only up to rounding. Segment k of a timeline does not depend on the segments
// after it (docs/timeline.md, how the decoder is run at boundaries).
//
// Torch-free header: the networks live behind a pimpl.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "model/bundle.h"
#include "skeleton/motion.h"

namespace t2m::generation {

inline constexpr int kMinFrames = 4;    // one snippet code
inline constexpr int kMaxFrames = 196;  // 49 codes, max_motion_length: per segment
inline constexpr int kMaxRedraws = 2;   // a sampled length below min_sample_codes is redrawn at most twice (official)
inline constexpr int kMaxBatch = 64;    // samples per step-loop call by default
inline constexpr int kMaxSegments = 64;  // per item (a timeline)

// The arithmetic of the generator's per-step linear layers (model/generator_runtime.h StepPrecision).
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

// The text as the networks see it.
struct TextInput {
  std::string text;
  std::vector<std::string> tokens;  // "word/UPOS" caption tokens actually used (at most 20)
  int dropped_tokens = 0;           // tokens beyond 20 that were cut
  int cap_len = 0;                  // tokens + sos + eos
  std::vector<std::string> unknown_words;  // not in the vocabulary (they use the 'unk' vector)
  // The 22 encoded rows (model/text/word_vectorizer.h): word vectors and part-of-speech one-hots.
  std::vector<float> word_emb;  // 22 x dim_word
  std::vector<float> pos_ohot;  // 22 x 15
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

// The seed of item k's generator: a SplitMix64 mix of (seed, k), so neighbouring seeds and samples
// get unrelated streams.
std::uint64_t sample_seed(std::uint64_t seed, int k);

struct Segment {
  int text = 0;                      // index into the call's texts
  std::optional<LengthSpec> length;  // unset: drawn from the text's length distribution
  std::string source = "--length";   // names the length (or the timeline line) in messages
};

struct Item {
  std::uint64_t seed = 0;
  int sample = 0;                 // k: the generator is seeded by sample_seed(seed, k)
  std::vector<Segment> segments;  // one for a single prompt; a timeline's segments in order
};

// How a timeline's segments meet (docs/timeline.md; tools/timeline_measure compares them).
enum class Boundary {
  kCarryOver,  // one motion: the GRU states and the last code carry over, the text condition switches
  kRestart,    // the naive baseline: each segment generated alone (c0, its own text's initial states),
               // the features concatenated, so the next starts where the previous ends and faces
  kCarryCode,  // one motion: only the last code carries over; the GRU states start from the new
               // text (z2init of its sentence), as if it began from the previous segment's pose
};

// The weights of a cross-fade over its frames: linear, or the quintic smoothstep 6s^5 - 15s^4 + 10s^3
// (zero first and second derivatives at both ends).
enum class Fade { kLinear, kSmooth };

// Fills `out` (dim values) with the prior noise of `item` at its `step` (counted over all its
// segments); a seam for tests and for reproducing the official fixtures. Unset: N(0, I) from the
// item's own generator.
using NoiseFn = std::function<void(int item, int step, float* out, int dim)>;

struct GenerateOptions {
  bool features = true;     // de-normalised features
  bool joints = true;       // joints (needs features)
  bool normalised = false;  // the decoder's output as it is (what `t2m eval` measures)
  bool attention = true;
  int batch = kMaxBatch;    // samples per step-loop call (results do not depend on it)
  Boundary boundary = Boundary::kCarryOver;
  // kRestart only: each later segment is generated this many frames (a multiple of unit_length)
  // longer, and its first frames are cross-faded with the previous segment's last ones (which
  // therefore change when a segment is appended).
  int crossfade_frames = 0;
  Fade crossfade_shape = Fade::kLinear;
  // kRestart only: each later segment is generated this many frames (a multiple of unit_length)
  // longer and its first ones dropped, so that it begins past the generator's start from rest (c0).
  int lead_in_frames = 0;
  // kRestart only (not with a cross-fade): inertialization. The new segment's first frames get an
  // offset, per feature channel, that makes them continue the previous segment's last frames (its
  // value, velocity and acceleration extrapolated one frame) and decays to zero over this many
  // frames along the quintic of least jerk; the previous segment is never changed.
  int inertialize_frames = 0;
  // kRestart only: a temporal smoothing of the new segment's first frames (this many; its strength
  // rises over the first 4 and falls over the last 8 along a smoothstep): a Gaussian of sigma 1.5 frames over each feature
  // channel, reading the previous segment's frames as they are (they never change). It smooths
  // the generator's own output there, not only the boundary.
  int smooth_frames = 0;
  // > 0: every segment (the first too) smoothed in time on its own, before inertialization and
  // smooth_frames: each frame becomes the normalised Gaussian average (this sigma, in frames; radius
  // ceil(3 sigma), at most 4) of its segment's generated frames around it, per feature channel, so a
  // segment still depends on the segments before it only. The model's own output is about twice as
  // jerky as real motion (docs/timeline.md).
  double smooth_sigma = 0.0;
  // kCarryOver / kCarryCode: decode each item's codes in one pass. Smoother at a boundary, but a
  // segment's last 3 frames then depend on the next segment's first code. Default: segment j's
  // frames from the codes of segments 0..j only.
  bool decode_whole = false;
  NoiseFn noise;
};

struct SegmentResult {
  int text = 0;
  int start_frame = 0;  // where it starts in the item's motion
  int codes = 0;
  int frames = 0;       // codes * unit_length
  bool length_sampled = false;
  int length_draws = 0;  // multinomial draws made (1 to 3) when sampled
  // Attention over the segment's words at each of its steps: codes x cap_len, step-major.
  std::vector<float> attention;
};

struct ItemResult {
  int frames = 0;  // all segments
  std::vector<SegmentResult> segments;
  std::vector<float> normalised;  // frames x dim, when asked
  FeatureMotion features;         // de-normalised HumanML3D features (frames, dim), when asked
  JointMotion joints;             // recover_from_ric (frames, J, 3), when asked
};

struct PipelineOptions {
  int threads = 0;  // intra-op threads for the networks; 0 = all hardware threads
  Precision precision = Precision::kAuto;
  std::string wordnet_dir = "/usr/share/wordnet";  // for the caption tokenizer (Debian wordnet-base)
};

class Pipeline {
 public:
  // Builds the generator (and the length estimator when the bundle has one) and loads their weights
  // (errors list every bad tensor).
  explicit Pipeline(bundle::Bundle bundle, const PipelineOptions& options = {});
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  // Tokens for a caption. Throws t2m::Error naming `source` for empty text, text without any word,
  // and text whose words are all outside the vocabulary.
  TextInput encode(const std::string& text, const std::string& source = "--text") const;
  TextInput encode_tokens(const std::string& label, const std::vector<std::string>& tokens,
                          const std::string& source = "--text") const;

  // The length estimator's softmax for the text (needs the length_estimator component).
  LengthDistribution length_distribution(const TextInput& text);

  // One result per item, in order. Throws t2m::Error for bad items (no segment, a text index out of
  // range, a length out of range naming the segment's source, no length estimator when a length
  // must be drawn).
  std::vector<ItemResult> generate(const std::vector<TextInput>& texts, const std::vector<Item>& items,
                                   const GenerateOptions& options = {});

  // The de-normalisation the pipeline applies (features = normalised * std + mean), for callers
  // that hold normalised motions (`t2m eval`) and compare them with the pipeline's features.
  std::vector<float> denormalise(const std::vector<float>& normalised) const;

  const bundle::Bundle& bundle() const;
  int threads() const;
  Precision precision() const;  // as resolved: never kAuto

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace t2m::generation
