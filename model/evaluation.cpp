#include "model/evaluation.h"

#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <optional>

#include <nlohmann/json.hpp>

#include "model/matching_encoders.h"
#include "model/runtime/thread_pool.h"
#include "model/safetensors_torch.h"
#include "model/t2m_nets.h"
#include "model/text/word_vectorizer.h"
#include "model/text/word_vectors.h"
#include "model/train_data.h"
#include "skeleton/atomic_file.h"
#include "skeleton/error.h"
#include "skeleton/progress.h"

namespace t2m::eval {
namespace {

namespace fs = std::filesystem;
using torch::indexing::Slice;

// Purposes of the seeded streams (the second word of every mix_seed after the replication).
enum Stream : std::uint64_t {
  kOrderStream = 1,      // the real set's item order
  kRealBatchStream,      // captions and crops of the real set's batch b
  kReferenceOrderStream, // the FID reference pass's order
  kReferenceBatchStream, // its captions and crops
  kMultimodalStream,     // which items get repeated generations
  kMotionStream,         // the seed of each requested motion (documented in evaluation.h: keep it 6)
  kDiversityStream,      // Diversity's index draws
  kMultimodalityStream,  // MultiModality's index draws
};

static_assert(kMotionStream == 6, "evaluation.h documents the motion seeds with stream 6");

std::int64_t i64(std::size_t v) { return static_cast<std::int64_t>(v); }

// The tensors of `component` from the bundle's mapped weights.
nets::TensorMap component_tensors(const bundle::Bundle& b, bundle::Component component) {
  const std::vector<std::string>& prefixes = bundle::component_prefixes(component);
  nets::TensorMap out;
  for (const safetensors::TensorView& view : b.weights->tensors()) {
    const std::string prefix = view.name.substr(0, view.name.find('.'));
    if (std::find(prefixes.begin(), prefixes.end(), prefix) != prefixes.end())
      out.emplace(view.name, safetensors::to_tensor(view));
  }
  return out;
}

void require_component(const bundle::Bundle& b, bundle::Component c, const std::string& why) {
  if (!b.info.has(c))
    fail((b.dir / bundle::kJsonFile).string(), "components",
         std::string("the bundle has no ") + bundle::component_name(c) + ": " + why);
}

void require_weights(const bundle::Bundle& b) {
  if (!b.weights) fail(b.dir.string(), "weights", "the bundle has no weights loaded");
}

// Rows `perm` of a (B, E) float tensor appended to a float64 row-major buffer.
void append_rows(std::vector<double>& out, const torch::Tensor& emb, const std::vector<std::int64_t>& perm) {
  const torch::Tensor e = emb.to(torch::kFloat64).contiguous();
  const auto cols = e.size(1);
  const double* p = e.data_ptr<double>();
  for (std::int64_t r : perm) out.insert(out.end(), p + r * cols, p + (r + 1) * cols);
}

// get_co_embeddings' align_idx: rows by m_len, descending (stable, so ties keep batch order), as
// indices of an embedding whose rows for this batch start at `first`.
std::vector<std::int64_t> by_length_descending(const std::vector<std::int64_t>& m_lens, std::int64_t first = 0) {
  std::vector<std::int64_t> perm(m_lens.size());
  std::iota(perm.begin(), perm.end(), 0);
  std::stable_sort(perm.begin(), perm.end(), [&](std::int64_t a, std::int64_t b) { return m_lens[a] > m_lens[b]; });
  for (std::int64_t& r : perm) r += first;
  return perm;
}

// The evaluator's encoders on the runtime (model/matching_encoders.h), read from the bundle's
// evaluator modules once: one caption or a group of motions a chunk over the runtime's pool. Each row's
// numbers are its own, so neither the batch it came in nor the thread count changes them.
class MatchingRuntime {
  static constexpr std::int64_t kMotionGroup = 32;

 public:
  MatchingRuntime() = default;
  MatchingRuntime(const bundle::Bundle& b, const nets::NetConfig& config) {
    torch::NoGradGuard no_grad;
    nets::EvaluatorNets e(config);
    nets::load_state(nets::state_entries(*e), component_tensors(b, bundle::Component::Evaluator),
                     (b.dir / bundle::kWeightsFile).string());
    e->eval();
    std::vector<torch::Tensor> keep;  // the modules' float32 copies, until the encoders have packed theirs
    const std::string source = b.dir.string() + " evaluator";
    text_ = std::make_unique<matching::TextEncoder>(nets::matching_text_params(*e->text_encoder, keep),
                                                    source + " text_encoder");
    motion_ = std::make_unique<matching::MotionEncoder>(
        nets::matching_motion_params(*e->movement_encoder, *e->motion_encoder, keep), source + " motion_encoder");
  }

  // Rows of `rows` captions of text_length words (word_dim and kPosCategories floats a word).
  torch::Tensor texts(const float* word_emb, const float* pos_ohot, std::int64_t text_length, std::int64_t word_dim,
                      const std::vector<std::int64_t>& cap_lens) const {
    if (word_dim != text_->word_size())
      fail("", "matching", "words of " + std::to_string(word_dim) + " values, the evaluator reads " +
                               std::to_string(text_->word_size()));
    const auto rows = i64(cap_lens.size());
    torch::Tensor out = torch::empty({rows, text_->outputs()});
    float* o = out.data_ptr<float>();
    runtime::pool().run(rows, [&](std::int64_t r, int) {
      text_->run(word_emb + r * text_length * word_dim, pos_ohot + r * text_length * i64(text::kPosCategories),
                 cap_lens[static_cast<std::size_t>(r)], o + r * text_->outputs(), "text " + std::to_string(r));
    });
    return out;
  }

  // One motion for the evaluator: `frames` rows of `dim` normalised features, taken as padded with
  // zero frames to `padded` (the official batches' 196).
  struct MotionRef {
    const float* features;
    std::int64_t frames;
  };

  // The rows of a padded batch (m_lens.size() motions, each `padded` frames of `dim` features,
  // zero beyond its length) appended to refs.
  static void add_rows(std::vector<MotionRef>& refs, const float* motion, std::int64_t padded, std::int64_t dim,
                       const std::vector<std::int64_t>& m_lens) {
    for (std::size_t r = 0; r < m_lens.size(); ++r) refs.push_back({motion + i64(r) * padded * dim, m_lens[r]});
  }

  // Rows of a padded batch's motions.
  torch::Tensor motions(const float* motion, std::int64_t padded, std::int64_t dim,
                        const std::vector<std::int64_t>& m_lens) const {
    std::vector<MotionRef> refs;
    add_rows(refs, motion, padded, dim, m_lens);
    return motions(refs, padded, dim);
  }

  // A row for each motion, in the order given.
  torch::Tensor motions(const std::vector<MotionRef>& refs, std::int64_t padded, std::int64_t dim) const {
    // The movement encoder reads each frame's features without the 4 foot contacts (official).
    if (dim - 4 != motion_->input())
      fail("", "matching", "motions of " + std::to_string(dim) + " features, the evaluator reads " +
                               std::to_string(motion_->input()) + " + 4 foot contacts");
    const auto rows = i64(refs.size());
    torch::Tensor out = torch::empty({rows, motion_->outputs()});
    if (rows == 0) return out;
    float* o = out.data_ptr<float>();
    // Groups of up to kMotionGroup motions a chunk, their GRUs reading each step's W_hh once for all
    // of them (the official sizes' 12 MB a direction, which one motion a chunk read 49 times a
    // direction). Grouped by length, longest first: a group's W_hh is read for as many steps as its
    // longest motion has codes, so like lengths together read it fewest times, and the longest
    // groups start first. Smaller groups where the pool has more threads than full groups would
    // fill. A motion's numbers are its own whatever its group (BiGru::run_many).
    std::vector<std::int64_t> m_lens;
    for (const MotionRef& r : refs) m_lens.push_back(r.frames);
    const std::vector<std::int64_t> order = by_length_descending(m_lens);
    const std::int64_t threads = runtime::pool().threads();
    const std::int64_t size = std::clamp<std::int64_t>((rows + threads - 1) / threads, 1, kMotionGroup);
    const std::int64_t groups = (rows + size - 1) / size;
    runtime::pool().run(groups, [&](std::int64_t g, int) {
      std::vector<matching::MotionEncoder::Motion> group;
      for (std::int64_t k = g * size; k < std::min(rows, (g + 1) * size); ++k) {
        const std::int64_t r = order[static_cast<std::size_t>(k)];
        group.push_back({refs[static_cast<std::size_t>(r)].features, m_lens[static_cast<std::size_t>(r)],
                         o + r * motion_->outputs()});
      }
      motion_->run_many(group.data(), group.size(), dim, padded, "motion group " + std::to_string(g));
    });
    return out;
  }

 private:
  std::unique_ptr<matching::TextEncoder> text_;
  std::unique_ptr<matching::MotionEncoder> motion_;
};

struct EmbeddingBuffer {
  std::vector<double> data;
  std::int64_t cols = 0;
  metrics::Embeddings take() {
    const std::int64_t rows = cols > 0 ? i64(data.size()) / cols : 0;
    return metrics::Embeddings(rows, cols, std::move(data));
  }
};

}  // namespace

// ---- settings ---------------------------------------------------------------------------------

void EvalSettings::validate() const {
  auto at_least = [](int v, int lo, const char* name) {
    if (v < lo) fail("", name, std::to_string(v) + " must be at least " + std::to_string(lo));
  };
  at_least(replications, 1, "--replications");
  at_least(batch_size, metrics::kTopK, "--batch-size");
  at_least(diversity_times, 1, "--diversity-times");
  at_least(mm_samples, 1, "--mm-samples");
  at_least(mm_times, 1, "--mm-times");
  at_least(threads, 1, "--threads");
  at_least(chunk_requests, 1, "chunk_requests");
  if (mm_repeats <= mm_times)
    fail("", "--mm-repeats", std::to_string(mm_repeats) + " must exceed --mm-times " + std::to_string(mm_times) +
                                 " (pairs are drawn without replacement)");
}

// ---- motion sources ---------------------------------------------------------------------------

std::vector<Motion> RealMotionSource::make(const std::vector<MotionRequest>& requests) {
  std::vector<Motion> out(requests.size());
  for (std::size_t i = 0; i < requests.size(); ++i) {
    const MotionRequest& r = requests[i];
    out[i].frames = r.real_frames;
    out[i].features.assign(r.real_motion, r.real_motion + static_cast<std::size_t>(r.real_frames) * r.dim);
  }
  return out;
}

struct GeneratorSource::Impl {
  GeneratorOptions options;
  std::unique_ptr<generation::Pipeline> pipeline;

  // Through the one generation pipeline: request r is sample r.repeat of seed r.seed for its caption
  // (its encoded rows), the length given (real_length) or drawn; `t2m sample --text CAPTION --seed
  // SEED` makes the same motion as sample 0 (and -n R the repeats).
  std::vector<Motion> make(const std::vector<MotionRequest>& requests) {
    std::vector<Motion> out(requests.size());
    if (requests.empty()) return out;
    std::vector<generation::TextInput> texts;
    std::vector<generation::Item> items;
    const float* last_text = nullptr;
    for (const MotionRequest& r : requests) {
      if (texts.empty() || r.word_emb != last_text) {  // the repeats of one item are adjacent
        if (r.text_length != static_cast<int>(text::kTextSequence))
          fail("", "motion request", "texts of " + std::to_string(r.text_length) + " rows, not 22");
        generation::TextInput t;
        t.text = r.caption;
        t.cap_len = r.cap_len;
        t.word_emb.assign(r.word_emb, r.word_emb + static_cast<std::size_t>(r.text_length) * r.word_dim);
        t.pos_ohot.assign(r.pos_ohot, r.pos_ohot + static_cast<std::size_t>(r.text_length) * text::kPosCategories);
        texts.push_back(std::move(t));
        last_text = r.word_emb;
      }
      generation::Item item;
      item.seed = r.seed;
      item.sample = r.repeat;
      generation::Segment seg;
      seg.text = static_cast<int>(texts.size()) - 1;
      if (options.real_length) seg.length = generation::LengthSpec{static_cast<double>(r.real_frames), false};
      seg.source = "test item " + std::to_string(r.slot);
      item.segments.push_back(std::move(seg));
      items.push_back(std::move(item));
    }
    generation::GenerateOptions o;
    o.features = o.joints = o.attention = false;
    o.normalised = true;
    o.batch = options.batch;
    std::vector<generation::ItemResult> made = pipeline->generate(texts, items, o);
    for (std::size_t i = 0; i < made.size(); ++i) {
      out[i].frames = made[i].frames;
      out[i].features = std::move(made[i].normalised);
    }
    return out;
  }
};

GeneratorSource::GeneratorSource(const bundle::Bundle& b, const GeneratorOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = options;
  if (options.threads < 1) fail("", "--threads", "must be at least 1");
  if (options.batch < 1) fail("", "generation batch", "must be at least 1");
  require_weights(b);
  require_component(b, bundle::Component::Generator, "nothing to generate motions with");
  if (!options.real_length)
    require_component(b, bundle::Component::LengthEstimator,
                      "lengths cannot be sampled; evaluate with the real lengths (--real-length)");
  generation::PipelineOptions po;
  po.threads = options.threads;
  po.precision = options.precision;
  m.pipeline = std::make_unique<generation::Pipeline>(b, po);
}

GeneratorSource::~GeneratorSource() = default;

generation::Precision GeneratorSource::precision() const { return impl_->pipeline->precision(); }

std::vector<Motion> GeneratorSource::make(const std::vector<MotionRequest>& requests) { return impl_->make(requests); }

// ---- matching on given pairs ------------------------------------------------------------------

struct MatchingScorer::Impl {
  MatchingRuntime encoders;
  int dim = 0, threads = 1, dim_word = 0;
};

MatchingScorer::MatchingScorer(const bundle::Bundle& b, int threads) : impl_(std::make_unique<Impl>()) {
  require_weights(b);
  require_component(b, bundle::Component::Evaluator, "the matching score needs the text-motion matching evaluator");
  if (threads < 1) fail("", "--threads", "must be at least 1");
  Impl& m = *impl_;
  if (b.info.unit_length != train::kUnitLength)
    fail((b.dir / bundle::kJsonFile).string(), "unit_length", "the evaluator needs 4 frames per code");
  m.dim = b.info.feature_dim;
  m.threads = threads;
  m.dim_word = static_cast<int>(b.info.network.dim_word);
  nets::set_num_threads(threads, 1);
  m.encoders = MatchingRuntime(b, b.info.network);
}

MatchingScorer::~MatchingScorer() = default;

metrics::MatchingResult MatchingScorer::score(const std::vector<const generation::TextInput*>& texts,
                                              const std::vector<const std::vector<float>*>& motions, int batch_size) {
  Impl& m = *impl_;
  if (texts.size() != motions.size())
    fail("", "matching", std::to_string(texts.size()) + " texts for " + std::to_string(motions.size()) + " motions");
  if (batch_size < metrics::kTopK || texts.size() < static_cast<std::size_t>(batch_size))
    fail("", "matching", std::to_string(texts.size()) + " pairs are fewer than one batch of " + std::to_string(batch_size));
  nets::set_num_threads(m.threads, 1);  // the encoders' products hold BLAS to one thread
  torch::NoGradGuard no_grad;
  const auto n = i64(texts.size());
  const std::int64_t rows = i64(text::kTextSequence);
  std::vector<float> w(static_cast<std::size_t>(n * rows * m.dim_word), 0.0f),
      p(static_cast<std::size_t>(n * rows * i64(text::kPosCategories)), 0.0f),
      motion(static_cast<std::size_t>(n * train::kMaxMotionLength * m.dim), 0.0f);
  std::vector<std::int64_t> cap, m_lens;
  for (std::int64_t i = 0; i < n; ++i) {
    const generation::TextInput& t = *texts[static_cast<std::size_t>(i)];
    const std::vector<float>& mo = *motions[static_cast<std::size_t>(i)];
    if (t.word_emb.size() != static_cast<std::size_t>(rows * m.dim_word) ||
        t.pos_ohot.size() != static_cast<std::size_t>(rows * i64(text::kPosCategories)) || t.cap_len < 1 ||
        t.cap_len > rows)
      fail("", "matching", "text " + std::to_string(i) + " is not encoded for this bundle");
    const auto frames = static_cast<std::int64_t>(mo.size()) / m.dim;
    if (frames < train::kUnitLength || frames > train::kMaxMotionLength ||
        static_cast<std::size_t>(frames * m.dim) != mo.size())
      fail("", "matching", "motion " + std::to_string(i) + " is not 4..196 frames of " + std::to_string(m.dim));
    std::copy(t.word_emb.begin(), t.word_emb.end(), w.begin() + static_cast<std::ptrdiff_t>(i * rows * m.dim_word));
    std::copy(t.pos_ohot.begin(), t.pos_ohot.end(),
              p.begin() + static_cast<std::ptrdiff_t>(i * rows * i64(text::kPosCategories)));
    cap.push_back(t.cap_len);
    std::copy(mo.begin(), mo.end(), motion.begin() + static_cast<std::ptrdiff_t>(i * train::kMaxMotionLength * m.dim));
    m_lens.push_back(frames);
  }
  const torch::Tensor text_emb = m.encoders.texts(w.data(), p.data(), rows, m.dim_word, cap);
  const torch::Tensor motion_emb = m.encoders.motions(motion.data(), train::kMaxMotionLength, m.dim, m_lens);
  std::vector<std::int64_t> all(static_cast<std::size_t>(n));
  std::iota(all.begin(), all.end(), 0);
  EmbeddingBuffer te, me;
  append_rows(te.data, text_emb, all);
  append_rows(me.data, motion_emb, all);
  te.cols = text_emb.size(1);
  me.cols = motion_emb.size(1);
  return metrics::matching_metrics(te.take(), me.take(), batch_size);
}

// ---- the evaluator --------------------------------------------------------------------------

struct Evaluator::Impl {
  EvalSettings settings;
  bundle::Bundle bundle;
  fs::path data_dir;
  train::DataSplit split;
  text::WordVectors vectors;
  std::unique_ptr<text::WordVectorizer> vectorizer;
  MatchingRuntime encoders;
  int dim = 0;
  int unit = 4;
  int items = 0;
  int full_batches = 0;

  // One replication's item order and its MultiModality items (slots, ascending).
  struct Plan {
    std::vector<std::vector<int>> batches;  // item indices; all full but perhaps the last
    std::vector<int> mm_slots;
    int motions = 0;  // requests per source
  };

  std::uint64_t stream(int rep, Stream s, std::uint64_t index = 0) const {
    return train::mix_seed(settings.seed, static_cast<std::uint64_t>(rep), s, index);
  }

  Plan plan(int rep) const {
    Plan p;
    for (const auto& b : train::epoch_batches(items, settings.batch_size, stream(rep, kOrderStream), false))
      p.batches.emplace_back(b.begin(), b.end());
    std::vector<int> slots(static_cast<std::size_t>(items));
    std::iota(slots.begin(), slots.end(), 0);
    train::Rng rng(stream(rep, kMultimodalStream));
    std::shuffle(slots.begin(), slots.end(), rng);
    p.mm_slots.assign(slots.begin(), slots.begin() + settings.mm_samples);
    std::sort(p.mm_slots.begin(), p.mm_slots.end());
    const int evaluated = full_batches * settings.batch_size;
    p.motions = evaluated;
    for (int s : p.mm_slots) p.motions += (s >= evaluated ? 1 : 0) + settings.mm_repeats - 1;
    return p;
  }

  train::Batch real_batch(int rep, const Plan& p, int b, Stream batch_stream) const {
    train::Rng rng(stream(rep, batch_stream, static_cast<std::uint64_t>(b)));
    return train::text_batch(split, p.batches[static_cast<std::size_t>(b)], train::CropKind::Evaluator,
                             train::kMaxMotionLength, *vectorizer, rng);
  }

  torch::Tensor text_embeddings(const train::Batch& b) const {
    return encoders.texts(b.word_emb.data(), b.pos_ohot.data(), b.text_length, b.word_dim, b.cap_lens);
  }

  // Evaluator embeddings of a source's motions, a row each in their order.
  torch::Tensor motion_embeddings(const std::vector<Motion>& motions) const {
    std::vector<MatchingRuntime::MotionRef> refs;
    for (const Motion& mo : motions) refs.push_back({mo.features.data(), mo.frames});
    return encoders.motions(refs, train::kMaxMotionLength, dim);
  }

  void check_motions(const std::vector<Motion>& motions, std::size_t expected, const std::string& name) const {
    if (motions.size() != expected)
      fail("", name, "the motion source made " + std::to_string(motions.size()) + " motions for " +
                         std::to_string(expected) + " requests");
    for (const Motion& m : motions) {
      if (m.frames < unit || m.frames > train::kMaxMotionLength ||
          m.features.size() != static_cast<std::size_t>(m.frames) * dim)
        fail("", name, "a made motion of " + std::to_string(m.frames) + " frames and " +
                           std::to_string(m.features.size()) + " values is not " + std::to_string(unit) + ".." +
                           std::to_string(train::kMaxMotionLength) + " frames x " + std::to_string(dim));
      for (float v : m.features)
        if (!std::isfinite(v)) fail("", name, "a made motion holds NaN or infinity");
    }
  }
};

Evaluator::Evaluator(const bundle::Bundle& b, const fs::path& data_dir, const EvalSettings& settings)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  settings.validate();
  m.settings = settings;
  m.bundle = b;
  m.data_dir = data_dir;
  require_weights(b);
  require_component(b, bundle::Component::Evaluator, "the metrics need the text-motion matching evaluator");
  const nets::NetConfig& config = b.info.network;
  m.dim = b.info.feature_dim;
  m.unit = b.info.unit_length;
  if (m.unit != train::kUnitLength)
    fail((b.dir / bundle::kJsonFile).string(), "unit_length", "the evaluation protocol needs 4 frames per code");
  if (b.vocabulary.dim != config.dim_word)
    fail((b.dir / bundle::kVectorsFile).string(), "shape",
         std::to_string(b.vocabulary.dim) + "-d word vectors for networks of dim_word " +
             std::to_string(config.dim_word));

  // The test split, normalised with the model's meta statistics (as the official evaluation does).
  train::Stats stats{b.mean, b.std};
  train::DataOptions options;
  options.dim_pose = m.dim;
  options.min_length = b.info.skeleton == "kit" ? train::kKitMinLength : train::kT2MMinLength;
  options.seed = settings.seed;
  m.split = train::load_split(data_dir, kTestSplit, stats, options, true);
  m.items = static_cast<int>(m.split.items.size());
  const std::string list = (data_dir / (std::string(kTestSplit) + ".txt")).string();
  if (m.items < settings.batch_size)
    fail(list, "", std::to_string(m.items) + " test items (after the length filter) are fewer than one batch of " +
                       std::to_string(settings.batch_size) + ": R-precision needs whole batches");
  m.full_batches = m.items / settings.batch_size;
  const int evaluated = m.full_batches * settings.batch_size;
  if (evaluated <= settings.diversity_times)
    fail(list, "", std::to_string(evaluated) + " test items in whole batches: Diversity needs more than " +
                       std::to_string(settings.diversity_times) + " (lower --diversity-times)");
  if (m.items < settings.mm_samples)
    fail(list, "", std::to_string(m.items) + " test items: MultiModality needs " +
                       std::to_string(settings.mm_samples) + " (lower --mm-samples)");

  m.vectors.dim = static_cast<std::size_t>(b.vocabulary.dim);
  for (std::size_t i = 0; i < b.vocabulary.words.size(); ++i)
    m.vectors.add(b.vocabulary.words[i], b.vocabulary.vectors.data() + i * m.vectors.dim, m.vectors.dim);
  m.vectorizer = std::make_unique<text::WordVectorizer>(m.vectors);

  nets::set_num_threads(settings.threads, 1);
  m.encoders = MatchingRuntime(b, config);
}

Evaluator::~Evaluator() = default;

int Evaluator::items() const { return impl_->items; }
int Evaluator::evaluated_items() const { return impl_->full_batches * impl_->settings.batch_size; }
int Evaluator::motions_per_replication() const {
  const EvalSettings& s = impl_->settings;
  return evaluated_items() + s.mm_samples * s.mm_repeats;
}

EvalResult Evaluator::run(const std::vector<NamedSource>& sources, const std::string& dataset) {
  Impl& m = *impl_;
  const EvalSettings& s = m.settings;
  for (const NamedSource& src : sources)
    if (!src.source) fail("", src.name, "no motion source");
  nets::set_num_threads(s.threads);
  torch::NoGradGuard no_grad;

  std::vector<Impl::Plan> plans;
  long long total = 0;
  for (int r = 0; r < s.replications; ++r) {
    plans.push_back(m.plan(r));
    total += static_cast<long long>(plans.back().motions) * static_cast<long long>(sources.size());
  }
  const bool count_motions = !sources.empty();
  std::optional<ProgressBar> bar;
  if (s.progress && s.progress_out) {
    long long units = total;
    if (!count_motions)
      for (const Impl::Plan& p : plans) units += static_cast<long long>(p.batches.size()) + 1;  // + the FID pass
    bar.emplace(static_cast<int>(units), count_motions ? "motions" : "batches", s.progress_out);
  }
  long long done = 0;
  nlohmann::json log = nlohmann::json::array();  // EvalSettings::motions_log

  EvalResult result;
  result.items = m.items;
  result.evaluated = evaluated_items();
  result.threads = s.threads;
  result.runs.assign(sources.size() + 1, {});
  const int bs = s.batch_size;

  for (int rep = 0; rep < s.replications; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    const Impl::Plan& p = plans[static_cast<std::size_t>(rep)];
    const std::string status = "replication " + std::to_string(rep + 1) + "/" + std::to_string(s.replications);
    const int n_batches = static_cast<int>(p.batches.size());
    EmbeddingBuffer real_text, real_motion;
    std::vector<EmbeddingBuffer> gen_text(sources.size()), gen_motion(sources.size());
    std::vector<std::vector<metrics::Embeddings>> mm(sources.size(),
                                                     std::vector<metrics::Embeddings>(p.mm_slots.size()));

    for (int w0 = 0; w0 < n_batches; w0 += kWindowBatches) {
      const int w1 = std::min(n_batches, w0 + kWindowBatches);
      std::vector<train::Batch> batches;
      std::vector<torch::Tensor> text_emb;
      // The window's real motions embedded in one call, text by text for the captions.
      std::vector<MatchingRuntime::MotionRef> real;
      std::vector<std::int64_t> real_first;  // per full batch: its first row in `real`
      for (int b = w0; b < w1; ++b) {
        batches.push_back(m.real_batch(rep, p, b, kRealBatchStream));
        if (b >= m.full_batches) {
          text_emb.emplace_back();
          continue;
        }
        const train::Batch& batch = batches.back();
        text_emb.push_back(m.text_embeddings(batch));
        real_first.push_back(i64(real.size()));
        MatchingRuntime::add_rows(real, batch.motion.data(), train::kMaxMotionLength, m.dim, batch.m_lens);
      }
      const torch::Tensor real_emb = m.encoders.motions(real, train::kMaxMotionLength, m.dim).to(torch::kFloat64);
      for (std::size_t k = 0; k < real_first.size(); ++k) {
        const train::Batch& batch = batches[k];
        append_rows(real_text.data, text_emb[k], by_length_descending(batch.m_lens));
        append_rows(real_motion.data, real_emb, by_length_descending(batch.m_lens, real_first[k]));
        real_text.cols = real_motion.cols = text_emb[k].size(1);
      }
      if (!count_motions && bar) bar->update(static_cast<int>(done += w1 - w0), status);
      if (sources.empty()) continue;

      // The window's requests: every item of a full batch, and the MultiModality items' repeats.
      std::vector<MotionRequest> requests;
      std::vector<std::int64_t> regular(static_cast<std::size_t>((w1 - w0) * bs), -1);  // slot -> request
      std::vector<std::pair<int, std::size_t>> mm_first;  // (mm index, first request)
      std::vector<std::size_t> batch_first;               // per batch of the window: its first request
      for (int b = w0; b < w1; ++b) {
        batch_first.push_back(requests.size());
        const train::Batch& batch = batches[static_cast<std::size_t>(b - w0)];
        const bool full = b < m.full_batches;
        for (int row = 0; row < batch.size; ++row) {
          const int slot = b * bs + row;
          const auto it = std::lower_bound(p.mm_slots.begin(), p.mm_slots.end(), slot);
          const bool is_mm = it != p.mm_slots.end() && *it == slot;
          if (!full && !is_mm) continue;
          MotionRequest q;
          q.slot = slot;
          q.cap_len = static_cast<int>(batch.cap_lens[static_cast<std::size_t>(row)]);
          q.text_length = batch.text_length;
          q.word_dim = batch.word_dim;
          q.word_emb = batch.word_emb.data() + static_cast<std::size_t>(row) * batch.text_length * batch.word_dim;
          q.pos_ohot = batch.pos_ohot.data() + static_cast<std::size_t>(row) * batch.text_length * text::kPosCategories;
          q.real_frames = static_cast<int>(batch.m_lens[static_cast<std::size_t>(row)]);
          q.real_motion = batch.motion.data() + static_cast<std::size_t>(row) * batch.frames * batch.dim;
          q.dim = m.dim;
          q.caption = batch.captions[static_cast<std::size_t>(row)];
          q.tokens = batch.tokens[static_cast<std::size_t>(row)];
          q.key = batch.keys[static_cast<std::size_t>(row)];
          const std::uint64_t item_seed = m.stream(rep, kMotionStream, static_cast<std::uint64_t>(slot));
          if (full) regular[static_cast<std::size_t>(slot - w0 * bs)] = i64(requests.size());
          if (is_mm) mm_first.emplace_back(static_cast<int>(it - p.mm_slots.begin()), requests.size());
          for (int k = 0; k < (is_mm ? s.mm_repeats : 1); ++k) {
            q.repeat = k;
            q.seed = item_seed;  // repeat k is sample k of the item's seed
            requests.push_back(q);
          }
        }
      }

      const std::size_t logged = log.size();
      if (!s.motions_log.empty())
        for (const MotionRequest& q : requests)
          log.push_back({{"replication", rep},
                         {"slot", q.slot},
                         {"key", q.key},
                         {"caption", q.caption},
                         {"tokens", q.tokens},
                         {"seed", q.seed},
                         {"sample", q.repeat},
                         {"real_frames", q.real_frames},
                         {"frames", nlohmann::json::array()}});
      batch_first.push_back(requests.size());
      // Each source makes the window's motions a few batches at a time, which are embedded and let go
      // before the next are made: the motions of a whole window (up to ~3,600 with the MultiModality
      // repeats, 0.15 MB each) are never held at once. A motion depends on its request only, so the
      // cut changes no number.
      for (std::size_t si = 0; si < sources.size(); ++si) {
        const auto chunk = static_cast<std::size_t>(s.chunk_requests);
        for (int c0 = w0; c0 < w1;) {
          const std::size_t q0 = batch_first[static_cast<std::size_t>(c0 - w0)];
          int c1 = c0 + 1;  // the chunk: batches [c0, c1), requests [q0, q1)
          while (c1 < w1 && batch_first[static_cast<std::size_t>(c1 - w0)] - q0 < chunk) ++c1;
          const std::size_t q1 = batch_first[static_cast<std::size_t>(c1 - w0)];
          const std::vector<MotionRequest> part(requests.begin() + static_cast<std::ptrdiff_t>(q0),
                                                requests.begin() + static_cast<std::ptrdiff_t>(q1));
          const std::vector<Motion> motions = part.empty() ? std::vector<Motion>() : sources[si].source->make(part);
          m.check_motions(motions, part.size(), sources[si].name);
          if (!s.motions_log.empty())
            for (std::size_t q = 0; q < motions.size(); ++q)
              log[logged + q0 + q]["frames"].push_back(motions[q].frames);
          // Every motion of the chunk embedded in one call (the pool's groups then span its batches),
          // once each: a MultiModality item's first repeat is also its batch's row.
          const torch::Tensor emb = m.motion_embeddings(motions).to(torch::kFloat64);
          for (int b = c0; b < std::min(c1, m.full_batches); ++b) {
            const train::Batch& batch = batches[static_cast<std::size_t>(b - w0)];
            std::vector<std::int64_t> rows, m_lens;
            for (int row = 0; row < batch.size; ++row) {
              const auto q = static_cast<std::size_t>(regular[static_cast<std::size_t>(b * bs + row - w0 * bs)]);
              rows.push_back(i64(q - q0));
              m_lens.push_back(motions[q - q0].frames);
            }
            std::vector<std::int64_t> perm = by_length_descending(m_lens);
            append_rows(gen_text[si].data, text_emb[static_cast<std::size_t>(b - w0)], perm);
            for (std::int64_t& r : perm) r = rows[static_cast<std::size_t>(r)];
            append_rows(gen_motion[si].data, emb, perm);
            gen_text[si].cols = gen_motion[si].cols = emb.size(1);
          }
          for (const auto& [index, first] : mm_first) {
            if (first < q0 || first >= q1) continue;  // its repeats are its batch's: all in one chunk
            std::vector<std::int64_t> m_lens;
            for (int k = 0; k < s.mm_repeats; ++k)
              m_lens.push_back(motions[first - q0 + static_cast<std::size_t>(k)].frames);
            EmbeddingBuffer e;  // get_motion_embeddings' order
            append_rows(e.data, emb, by_length_descending(m_lens, i64(first - q0)));
            e.cols = emb.size(1);
            mm[si][static_cast<std::size_t>(index)] = e.take();
          }
          done += i64(part.size());
          if (bar) bar->update(static_cast<int>(done), status);
          c0 = c1;
        }
      }
    }

    // The FID reference: a separate pass over the test set (its own order, captions and crops).
    EmbeddingBuffer reference;
    Impl::Plan ref_plan;
    for (const auto& b : train::epoch_batches(m.items, bs, m.stream(rep, kReferenceOrderStream), true))
      ref_plan.batches.emplace_back(b.begin(), b.end());
    // A window of batches' motions embedded in one call.
    const int ref_batches = static_cast<int>(ref_plan.batches.size());
    for (int w0 = 0; w0 < ref_batches; w0 += kWindowBatches) {
      std::vector<train::Batch> window;
      std::vector<MatchingRuntime::MotionRef> refs;
      for (int b = w0; b < std::min(ref_batches, w0 + kWindowBatches); ++b) {
        window.push_back(m.real_batch(rep, ref_plan, b, kReferenceBatchStream));
        MatchingRuntime::add_rows(refs, window.back().motion.data(), train::kMaxMotionLength, m.dim,
                                  window.back().m_lens);
      }
      const torch::Tensor emb = m.encoders.motions(refs, train::kMaxMotionLength, m.dim).to(torch::kFloat64);
      std::int64_t first = 0;
      for (const train::Batch& batch : window) {
        append_rows(reference.data, emb, by_length_descending(batch.m_lens, first));
        first += batch.size;
      }
      reference.cols = emb.size(1);
    }
    if (!count_motions && bar) bar->update(static_cast<int>(++done), status);
    const metrics::Embeddings ref = reference.take();

    const std::uint64_t div_seed = m.stream(rep, kDiversityStream);
    auto set_metrics = [&](EmbeddingBuffer& text, EmbeddingBuffer& motion) {
      const metrics::Embeddings t = text.take(), mo = motion.take();
      const metrics::MatchingResult match = metrics::matching_metrics(t, mo, bs);
      metrics::ReplicationMetrics r;
      r.r_precision = match.r_precision;
      r.matching_score = match.matching_score;
      r.fid = metrics::fid(ref, mo).fid;
      r.diversity = metrics::diversity(mo, s.diversity_times, div_seed);
      return r;
    };
    result.runs[0].push_back(set_metrics(real_text, real_motion));
    for (std::size_t si = 0; si < sources.size(); ++si) {
      metrics::ReplicationMetrics r = set_metrics(gen_text[si], gen_motion[si]);
      r.multimodality = metrics::multimodality(mm[si], s.mm_times, m.stream(rep, kMultimodalityStream));
      result.runs[si + 1].push_back(r);
    }
    result.replication_seconds.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  if (bar) bar->finish();
  if (!s.motions_log.empty()) {
    nlohmann::json doc;
    doc["seed"] = s.seed;
    doc["rule"] = "motion = sample `sample` of seed `seed` for `caption`: t2m sample --text CAPTION --seed SEED "
                  "(-n for the MultiModality repeats; --length REAL_FRAMES with --real-length); seed = "
                  "mix_seed(eval seed, replication, 6, slot) (model/evaluation.h)";
    doc["threads"] = s.threads;
    doc["sources"] = nlohmann::json::array();
    for (const NamedSource& src : sources) doc["sources"].push_back(src.name);
    doc["motions"] = std::move(log);
    AtomicFile f(s.motions_log);
    f.write(doc.dump(1));
    f.write(std::string_view("\n"));
    f.commit();
  }

  result.table.dataset = dataset;
  result.table.rows.push_back(metrics::summarize(kRealRowName, result.runs[0]));
  for (std::size_t si = 0; si < sources.size(); ++si)
    result.table.rows.push_back(metrics::summarize(sources[si].name, result.runs[si + 1]));
  return result;
}

}  // namespace t2m::eval
