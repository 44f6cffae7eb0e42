// `t2m eval`: the official evaluation protocol (final_evaluations.py + motion_loaders, docs/official_t2m.md §7) on a
// HumanML3D-layout folder's test split with a model bundle. Torch-free header: the networks live
// behind pimpls in evaluation.cpp.
//
// One replication:
//   1. The test items in a seeded random order, cut into batches of 32; each item gets a random caption
//      and the eval-style crop (docs/official_t2m.md §5.7), zero-padded to 196 frames
//      (train::text_batch, CropKind::Evaluator).
//      Full batches are the "Real motions" set (drop_last).
//   2. Every motion source makes one motion per item of a full batch, plus, for mm_samples random items,
//      mm_repeats motions each (repeat 0 is the item's regular motion). The generated set has the same
//      captions, batches and order as the real one: common random numbers, so a source that returns the
//      real crops reproduces the "Real motions" row exactly (each set's own distribution is the official
//      one; only the two rows' noise is shared).
//   3. Evaluator embeddings per batch as get_co_embeddings: rows sorted by m_len descending,
//      movement_encoder on motion[..., :-4] over all 196 frames, motion_encoder(codes, m_len // 4),
//      text_encoder on the caption; text and motion rows stay paired.
//   4. R-precision top-1/2/3 and MM-Dist per batch of 32; FID against the motion embeddings of a
//      separate pass over the test set (new order, captions and crops); Diversity (300 pairs);
//      MultiModality (100 texts x 30 motions, 10 pairs) for the generated sets.
// Final: mean ± 1.96·std/√R (population std) per metric and set (model/eval_table.h).
//
// Randomness: every draw comes from a std::mt19937_64 or a torch CPU generator seeded by a SplitMix64
// mix of (seed, replication, purpose, index), and each motion has its own generator; so results depend
// on the seed and the thread count only, never on batching or the order of the work.
//
// The generated motions are `t2m sample`'s: the item in slot i of replication r (its caption drawn
// as in step 1) gets the seed
//     s = train::mix_seed(eval seed, r, 6 /* kMotionStream */, i)
// and its motion is sample 0 of seed s for that caption through the one generation pipeline
// (model/generation.h); its MultiModality repeats are samples 1.. of the same seed. So
// `t2m sample --text CAPTION --seed s [-n R] [--length FRAMES]` (the length with --real-length)
// writes exactly the motion eval measured, for a dataset whose tokens `t2m dataset build` made (the
// sampler's tokenizer; eval reads the dataset's tokens). EvalSettings::motions_log records every
// caption, seed and length.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "model/bundle.h"
#include "model/eval_table.h"
#include "model/generation.h"
#include "model/metrics.h"

namespace t2m::eval {

inline constexpr const char* kTestSplit = "test";
inline constexpr const char* kRealRowName = "Real motions";
inline constexpr int kDefaultGenerationBatch = 64;  // motions per generator call
inline constexpr int kWindowBatches = 32;           // evaluation batches loaded together (bounds memory)
inline constexpr int kChunkRequests = 256;          // EvalSettings::chunk_requests

struct EvalSettings {
  int replications = metrics::kReplications;
  int batch_size = metrics::kBatchSize;              // R-precision batches; also the loader's drop_last unit
  int diversity_times = metrics::kDiversityTimes;
  int mm_samples = metrics::kMultimodalitySamples;   // texts with repeated generations
  int mm_repeats = metrics::kMultimodalityRepeats;   // motions per such text
  int mm_times = metrics::kMultimodalityTimes;       // pairs per text
  int threads = 1;          // threads of every network call (no number depends on it)
  // Requests a source is asked for at once, at least: whole evaluation batches with their items'
  // MultiModality repeats, whose motions are embedded and freed before the next are made (no
  // result depends on it; it bounds the motions held).
  int chunk_requests = kChunkRequests;
  std::uint64_t seed = 0;
  bool progress = true;     // a progress bar on `progress_out`
  // When set: a JSON file of every generated motion's replication, slot, item key, caption, seed,
  // sample index and frames (what `t2m sample` needs to make it again), written at the end.
  std::filesystem::path motions_log;
  std::FILE* progress_out = stderr;

  // Throws t2m::Error naming the setting (CLI spelling) that is out of range.
  void validate() const;
};

// One motion a source must make for a test item. The pointers stay valid during MotionSource::make.
struct MotionRequest {
  int slot = 0;              // the item's position in this replication's order
  int repeat = 0;            // 0: the item's regular motion; 1..: its MultiModality repeats
  std::uint64_t seed = 0;    // the item's seed: the motion is sample `repeat` of it
  std::string caption;       // the caption's text (for the record)
  std::vector<std::string> tokens;  // its tokens (the dataset's)
  std::string key;           // the test item's key
  int cap_len = 0;           // valid text rows (sos and eos included)
  int text_length = 0;       // rows of word_emb / pos_ohot (22)
  int word_dim = 0;
  const float* word_emb = nullptr;  // text_length x word_dim
  const float* pos_ohot = nullptr;  // text_length x 15
  int real_frames = 0;              // the item's crop length (m_len), a multiple of 4
  const float* real_motion = nullptr;  // the crop, normalised, real_frames x dim (zero padding follows)
  int dim = 0;
};

// A made motion: normalised features, frames x dim (frames a positive multiple of 4, at most 196).
struct Motion {
  int frames = 0;
  std::vector<float> features;
};

// Where a set's motions come from. make() returns one motion per request, in order; each motion must
// depend only on its request (and its seed), so that batching never changes a result.
class MotionSource {
 public:
  virtual ~MotionSource() = default;
  virtual std::vector<Motion> make(const std::vector<MotionRequest>& requests) = 0;
};

// The test motions themselves (each request's real crop): its set reproduces the "Real motions" row.
class RealMotionSource : public MotionSource {
 public:
  std::vector<Motion> make(const std::vector<MotionRequest>& requests) override;
};

struct GeneratorOptions {
  bool real_length = false;  // use the item's crop length instead of sampling one
  int batch = kDefaultGenerationBatch;  // motions per generator call (results do not depend on it)
  int threads = 1;
  generation::Precision precision = generation::Precision::kAuto;  // as `t2m sample --precision`
};

// The bundle's text2length + temporal VAE (docs/official_t2m.md §3) through the one generation pipeline
// (model/generation.h), the same as `t2m sample`: per request sample `repeat` of its seed for its
// caption, each caption encoded alone, the length drawn from the length estimator (redrawn at most
// twice while below min_sample_codes; class 0, kept by the third draw, becomes one code) or the
// crop's (real_length), then the step loop and each motion decoded alone. A motion depends on its
// request only, bit for bit, however the requests are batched. Needs the generator (and, without
// real_length, the length estimator) in the bundle.
class GeneratorSource : public MotionSource {
 public:
  GeneratorSource(const bundle::Bundle& bundle, const GeneratorOptions& options);
  ~GeneratorSource() override;
  GeneratorSource(const GeneratorSource&) = delete;
  GeneratorSource& operator=(const GeneratorSource&) = delete;
  std::vector<Motion> make(const std::vector<MotionRequest>& requests) override;
  generation::Precision precision() const;  // as resolved

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A generated set to evaluate: its row name and where its motions come from (not owned).
struct NamedSource {
  std::string name;
  MotionSource* source = nullptr;
};

struct EvalResult {
  metrics::EvalTable table;  // "Real motions" first, then the sources in order
  // Per row (table order), the metrics of every replication.
  std::vector<std::vector<metrics::ReplicationMetrics>> runs;
  std::vector<double> replication_seconds;
  int items = 0;         // test items
  int evaluated = 0;     // items in full batches (each set's size)
  int threads = 0;
};

// The bundle's text-motion matching evaluator on given pairs: each text's 22 encoded rows against a
// normalised motion (frames x dim, 4..196 frames), embedded as get_co_embeddings does, R-precision
// and MM-Dist over consecutive batches of `batch_size` pairs (a partial last batch is dropped). For
// measures outside the protocol's sets (a timeline's segments against their own texts).
class MatchingScorer {
 public:
  MatchingScorer(const bundle::Bundle& bundle, int threads);
  ~MatchingScorer();
  MatchingScorer(const MatchingScorer&) = delete;
  MatchingScorer& operator=(const MatchingScorer&) = delete;
  // Throws t2m::Error for unequal counts, fewer pairs than one batch, or a motion of a bad size.
  metrics::MatchingResult score(const std::vector<const generation::TextInput*>& texts,
                                const std::vector<const std::vector<float>*>& motions, int batch_size = 32);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class Evaluator {
 public:
  // Loads the test split of `data_dir` normalised with the bundle's meta mean/std, and the bundle's
  // evaluator. Every problem is a t2m::Error before any work starts: bad settings, a missing folder or
  // test.txt, a bundle without an evaluator, a vocabulary or feature size that does not match the
  // bundle's networks, fewer test items than one batch, too few for Diversity or MultiModality.
  Evaluator(const bundle::Bundle& bundle, const std::filesystem::path& data_dir, const EvalSettings& settings);
  ~Evaluator();
  Evaluator(const Evaluator&) = delete;
  Evaluator& operator=(const Evaluator&) = delete;

  int items() const;
  // Items in full batches (the size of every evaluated set).
  int evaluated_items() const;
  // Motions each source makes per replication at most (regular + MultiModality repeats).
  int motions_per_replication() const;

  // Runs every replication; `dataset` names the table (e.g. "HumanML3D test").
  EvalResult run(const std::vector<NamedSource>& sources, const std::string& dataset);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace t2m::eval
