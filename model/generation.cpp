#include "model/generation.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <deque>
#include <map>
#include <mutex>
#include <numeric>
#include <thread>
#include <utility>

#include "model/batched_gemv.h"
#include "model/generator_runtime.h"
#include "model/length_estimator.h"
#include "model/named_params.h"
#include "model/runtime/system_info.h"
#include "model/runtime/thread_pool.h"
#include "model/runtime/torch_random.h"
#include "model/safetensors.h"
#include "model/text/caption_tokenizer.h"
#include "model/text/prompt_file.h"
#include "model/text/word_vectorizer.h"
#include "model/text/word_vectors.h"
#include "skeleton/error.h"
#include "skeleton/features.h"
#include "skeleton/skeleton_def.h"

namespace t2m::generation {

std::uint64_t sample_seed(std::uint64_t seed, int k) {
  // SplitMix64 finaliser over seed and k, each mixed once.
  auto mix = [](std::uint64_t z) {
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  };
  return mix(mix(seed) ^ (static_cast<std::uint64_t>(k) * 0xD1B54A32D192ED03ull + 1));
}

namespace {
constexpr std::pair<Precision, const char*> kPrecisionNames[] = {{Precision::kAuto, "auto"},
                                                                {Precision::kFp32, "fp32"},
                                                                {Precision::kFp16, "fp16"},
                                                                {Precision::kInt8, "int8"},
                                                                {Precision::kBf16, "bf16"}};
}  // namespace

const char* precision_name(Precision precision) {
  for (const auto& [p, name] : kPrecisionNames)
    if (p == precision) return name;
  return "?";
}

Precision parse_precision(const std::string& text, const std::string& source) {
  for (const auto& [p, name] : kPrecisionNames)
    if (text == name) return p;
  fail(source, "", "\"" + text + "\" is not a precision: give auto, fp32, fp16, int8 or bf16");
}

int LengthDistribution::most_likely_class() const {
  return static_cast<int>(std::max_element(probabilities.begin(), probabilities.end()) - probabilities.begin());
}

LengthSpec parse_length(const std::string& text, const std::string& source) {
  // One grammar for --length, prompt files and timelines: the torch-free parser the fuzzer exercises.
  const t2m::text::PromptLength p = t2m::text::parse_prompt_length(text, source);
  return LengthSpec{p.value, p.seconds};
}

int resolve_length_frames(const LengthSpec& spec, double fps, int unit_length, const std::string& source) {
  const double frames = spec.seconds ? spec.value * fps : spec.value;
  constexpr double kSlack = 1e-9;  // 9.8 s * 20 fps is 195.99999...
  if (!(frames >= kMinFrames - kSlack) || !(frames <= kMaxFrames + kSlack)) {
    char what[64], buf[256];
    if (spec.seconds)
      std::snprintf(what, sizeof what, "%g s = %g frames", spec.value, frames);
    else
      std::snprintf(what, sizeof what, "%g frames", frames);
    std::snprintf(buf, sizeof buf, "%s is outside %d..%d frames (%.2f..%.2f s at %g fps)", what, kMinFrames, kMaxFrames,
                  kMinFrames / fps, kMaxFrames / fps, fps);
    fail(source, "", buf);
  }
  const int units = static_cast<int>(std::lround(frames / unit_length));
  return std::clamp(units * unit_length, kMinFrames, kMaxFrames);
}

namespace {

infer::StepPrecision step_precision(Precision p) {
  switch (p) {
    case Precision::kFp16: return infer::StepPrecision::kFp16;
    case Precision::kInt8: return infer::StepPrecision::kInt8;
    case Precision::kBf16: return infer::StepPrecision::kBf16;
    default: return infer::StepPrecision::kFp32;
  }
}

float fade_weight(Fade shape, float s) {
  return shape == Fade::kSmooth ? s * s * s * (s * (6.0f * s - 15.0f) + 10.0f) : s;
}

// Inertialization of a boundary at frame `at` of `m` (frames x dim, normalised features): frames
// at .. at + own - 1 are the new segment's, those before it the previous segment's, which stay as
// they are. Per channel, the previous end extrapolated one frame (value + velocity) is where the new
// segment should start, with the previous velocity and acceleration; the differences to the new
// segment's own (x0, v0, a0) are added and decay to zero at T frames along the quintic that meets
// (x0, v0, a0) at 0 and (0, 0, 0) at T: the least-jerk curve with those ends.
void inertialize(float* m, int at, int own, int dim, int frames) {
  const int T = std::min(frames, own);
  if (T < 1 || at < 1) return;
  auto P = [&](int back, int c) {  // the previous segment's frame at - back (clamped to its first)
    return static_cast<double>(m[static_cast<std::size_t>(std::max(0, at - back)) * dim + c]);
  };
  auto N = [&](int f, int c) {  // the new segment's frame f (clamped to its last)
    return static_cast<double>(m[static_cast<std::size_t>(at + std::min(f, own - 1)) * dim + c]);
  };
  const double t = T, t2 = t * t, t3 = t2 * t, t4 = t3 * t, t5 = t4 * t;
  for (int c = 0; c < dim; ++c) {
    const double vp = P(1, c) - P(2, c), ap = P(1, c) - 2.0 * P(2, c) + P(3, c);
    const double vn = N(1, c) - N(0, c), an = N(2, c) - 2.0 * N(1, c) + N(0, c);
    const double x0 = P(1, c) + vp - N(0, c), v0 = vp - vn, a0 = ap - an;
    const double C = -(20.0 * x0 + 12.0 * v0 * t + 3.0 * a0 * t2) / (2.0 * t3);
    const double B = (30.0 * x0 + 16.0 * v0 * t + 3.0 * a0 * t2) / (2.0 * t4);
    const double A = -(12.0 * x0 + 6.0 * v0 * t + a0 * t2) / (2.0 * t5);
    for (int f = 0; f < T; ++f) {
      const double u = f;
      const double d = x0 + u * (v0 + u * (0.5 * a0 + u * (C + u * (B + u * A))));
      m[static_cast<std::size_t>(at + f) * dim + c] += static_cast<float>(d);
    }
  }
}

// Gaussian smoothing (sigma 1.5 frames, radius 4) of frames at .. at + n - 1 of `m` (frames x dim),
// the new segment's first n (at most its `own`); the kernel reads the previous segment's frames and
// the new segment's up to its last; its strength rises over the first 4 frames and falls over the
// last 8 along a smoothstep, so the strength has no step either.
void smooth_start(float* m, int at, int own, int dim, int frames) {
  const int n = std::min(frames, own);
  constexpr int kRadius = 4;
  constexpr double kSigma = 1.5;
  constexpr int kTaper = 8;  // frames back to the generated ones at the end
  constexpr double kRamp = 4.0;  // frames from the previous segment's unsmoothed ones at the start
  double kernel[2 * kRadius + 1];
  for (int i = -kRadius; i <= kRadius; ++i) kernel[i + kRadius] = std::exp(-0.5 * i * i / (kSigma * kSigma));
  const int first = std::max(0, at - kRadius), last = at + own - 1;  // frames the kernel may read
  const std::vector<float> src(m + static_cast<std::size_t>(first) * dim, m + static_cast<std::size_t>(last + 1) * dim);
  for (int f = 0; f < n; ++f) {
    const int t = at + f;
    const double s = std::min({1.0, (f + 0.5) / kRamp, (n - f - 0.5) / kTaper});
    const double w = s * s * s * (s * (6.0 * s - 15.0) + 10.0);
    for (int c = 0; c < dim; ++c) {
      double sum = 0.0, norm = 0.0;
      for (int i = -kRadius; i <= kRadius; ++i) {
        const int u = t + i;
        if (u < first || u > last) continue;
        sum += kernel[i + kRadius] * src[static_cast<std::size_t>(u - first) * dim + c];
        norm += kernel[i + kRadius];
      }
      float& v = m[static_cast<std::size_t>(t) * dim + c];
      v = static_cast<float>((1.0 - w) * v + w * sum / norm);
    }
  }
}

// normalised * std + mean per channel, rounded after the product and after the sum as torch's
// v * std + mean is (this file is built with -ffp-contract=off). A plain loop because a torch
// op of a motion's size (196 x 263 values) opens a parallel region of libtorch's OpenMP team,
// whose threads then spin on the cores the runtime's pool needs (perf: libgomp's spin was 12.6 %
// of a 1-motion int8 run without OMP_WAIT_POLICY=PASSIVE, 8.3 % after this loop).
std::vector<float> denormalised(const std::vector<float>& normalised, const std::vector<float>& mean,
                                const std::vector<float>& std) {
  const std::size_t dim = mean.size();
  std::vector<float> out(normalised.size());
  for (std::size_t row = 0; row < normalised.size(); row += dim)
    for (std::size_t c = 0; c < dim; ++c) {
      const float scaled = normalised[row + c] * std[c];
      out[row + c] = scaled + mean[c];
    }
  return out;
}

// smooth_sigma: frame t of the segment at .. at + own - 1 becomes the normalised Gaussian average of
// that segment's frames t - r .. t + r (those it has), as they were before.
void smooth_segment(float* m, int at, int own, int dim, double sigma) {
  const int radius = std::min(4, static_cast<int>(std::ceil(3.0 * sigma)));
  std::vector<double> kernel(static_cast<std::size_t>(2 * radius + 1));
  for (int i = -radius; i <= radius; ++i)
    kernel[static_cast<std::size_t>(i + radius)] = std::exp(-0.5 * i * i / (sigma * sigma));
  const std::vector<float> src(m + static_cast<std::size_t>(at) * dim, m + static_cast<std::size_t>(at + own) * dim);
  std::vector<double> sum(static_cast<std::size_t>(dim));
  for (int t = 0; t < own; ++t) {
    std::fill(sum.begin(), sum.end(), 0.0);
    double norm = 0.0;
    for (int u = std::max(0, t - radius); u <= std::min(t + radius, own - 1); ++u) {
      const double k = kernel[static_cast<std::size_t>(u - t + radius)];
      const float* row = src.data() + static_cast<std::size_t>(u) * dim;
      for (int c = 0; c < dim; ++c) sum[static_cast<std::size_t>(c)] += k * row[c];
      norm += k;
    }
    float* dst = m + static_cast<std::size_t>(at + t) * dim;
    for (int c = 0; c < dim; ++c) dst[c] = static_cast<float>(sum[static_cast<std::size_t>(c)] / norm);
  }
}

constexpr auto kRows = static_cast<std::int64_t>(text::kTextSequence);
constexpr auto kPos = static_cast<std::int64_t>(text::kPosCategories);
// torch's CPU normal (ATen's normal_fill_AVX2, which runtime::TorchCpuGenerator reproduces) draws a
// tensor's uniforms in order and maps them 16 at a time (nets_test:
// TorchNormal.ADrawOfRowsIsItsRowsDrawnOneAfterTheOther).
constexpr std::int64_t kNormalBlock = 16;

}  // namespace

struct Pipeline::Impl {
  // First member, so it ends last: once no pipeline is left, their threads are let go.
  runtime::ThreadsLease threads_lease;
  bundle::Bundle bundle;
  PipelineOptions options;
  int threads = 1;
  const SkeletonDef* skeleton = nullptr;
  text::WordVectors vectors;
  std::unique_ptr<text::WordVectorizer> vectorizer;
  mutable std::once_flag tokenizer_once;
  mutable std::unique_ptr<text::CaptionTokenizer> tokenizer;
  std::unique_ptr<infer::GeneratorRuntime> generator;
  std::unique_ptr<lengthest::Estimator> estimator;  // the runtime's, when the bundle has one

  // The runtime's pool at the pipeline's count, OpenBLAS (where a process has loaded it) on one
  // thread: the pool does the work.
  void use_threads() const {
    runtime::set_threads(threads);
    runtime::set_blas_threads(1);
  }

  // The tokenizer (WordNet's lexicon, ~10 ms), made once: beside the networks' build, or at the
  // first encode() if that failed (a missing WordNet is encode()'s error, not the pipeline's).
  void load_tokenizer() const {
    std::call_once(tokenizer_once, [this] {
      text::CaptionTokenizerConfig cfg;
      cfg.wordnet.dir = options.wordnet_dir;
      tokenizer = std::make_unique<text::CaptionTokenizer>(cfg);
    });
  }


  void check_text(const TextInput& in, const std::string& where) const {
    const auto dim = static_cast<std::size_t>(bundle.info.network.dim_word);
    if (in.word_emb.size() != kRows * dim || in.pos_ohot.size() != static_cast<std::size_t>(kRows * kPos) ||
        in.cap_len < 2 || in.cap_len > kRows)
      fail(where, "", "the text is not encoded for this bundle (22 rows of " + std::to_string(dim) +
                          "-d word vectors and a cap_len within 2..22)");
  }

  // The estimator's answers for the last texts asked, by their encoded rows: the viewer asks for a
  // text's distribution as it is typed and again on Generate, and Sampler::sample and generate()
  // each asked once more (0.6-1.0 ms each on the bundled model, 2 cores). The same rows give the
  // same numbers, so an answer kept is the one computed.
  struct KnownProbabilities {
    std::vector<float> word_emb, pos_ohot;
    int cap_len = 0;
    std::vector<double> p;
  };
  static constexpr std::size_t kKnownTexts = 8;
  std::mutex known_mutex;
  std::deque<KnownProbabilities> known;  // the newest first

  std::vector<double> probabilities(const TextInput& in) {
    {
      std::lock_guard<std::mutex> lock(known_mutex);
      for (const KnownProbabilities& k : known)
        if (k.cap_len == in.cap_len && k.word_emb == in.word_emb && k.pos_ohot == in.pos_ohot) return k.p;
    }
    // The runtime's estimator (equal to nets->estimator within 1e-5); the softmax in double.
    const std::vector<float> logits =
        estimator->logits(in.word_emb.data(), in.pos_ohot.data(), static_cast<std::int64_t>(in.cap_len), in.text);
    const double peak = *std::max_element(logits.begin(), logits.end());
    std::vector<double> p(logits.size());
    double sum = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) sum += p[i] = std::exp(logits[i] - peak);
    for (double& v : p) v /= sum;
    std::lock_guard<std::mutex> lock(known_mutex);
    known.push_front({in.word_emb, in.pos_ohot, in.cap_len, p});
    if (known.size() > kKnownTexts) known.pop_back();
    return p;
  }

  std::vector<ItemResult> generate(const std::vector<TextInput>& texts, const std::vector<Item>& items,
                                   const GenerateOptions& o);
};

Pipeline::Pipeline(bundle::Bundle b, const PipelineOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.bundle = std::move(b);
  m.options = options;
  if (!m.bundle.weights) fail(m.bundle.dir.string(), "weights", "the bundle has no weights loaded");
  m.threads = options.threads > 0 ? options.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  m.skeleton = &skeleton_by_name(m.bundle.info.skeleton);

  m.use_threads();
  // The generator on the calling thread; the length estimator, the word vectors and the tokenizer
  // beside it, as the runtime pool's second task (on 2 cores the start is shorter by the latter).
  // Each reads the mapped file through its own FileSource (which decodes on first use, unlocked).
  const nets::NetConfig& net = m.bundle.info.network;
  auto build_generator = [&] {
    // The runtime reads the networks' tensors by their official names, straight from the mapped
    // file (float16 storage decoded to float32 once); each network packs its own copy.
    const params::FileSource tensors(*m.bundle.weights);
    // auto: fp16 where it is exact. A float16 bundle's weights are halves by construction; a float32
    // one's are checked value by value.
    if (m.options.precision == Precision::kAuto)
      m.options.precision = m.bundle.info.weights_dtype == safetensors::Dtype::F16 ||
                                    infer::GeneratorRuntime::step_weights_fit_half(net, tensors)
                                ? Precision::kFp16
                                : Precision::kFp32;
    m.generator = std::make_unique<infer::GeneratorRuntime>(net, tensors, step_precision(m.options.precision));
  };
  auto build_estimator_and_text = [&] {
    if (m.bundle.info.has(bundle::Component::LengthEstimator)) {
      const params::FileSource tensors(*m.bundle.weights);
      m.estimator = std::make_unique<lengthest::Estimator>(
          params::estimator(tensors, net.dim_word, net.dim_pos_ohot, net.dim_len_hidden, net.num_classes),
          (m.bundle.dir / bundle::kWeightsFile).string() + " estimator");
    }
    m.vectors.dim = static_cast<std::size_t>(m.bundle.vocabulary.dim);
    for (std::size_t i = 0; i < m.bundle.vocabulary.words.size(); ++i)
      m.vectors.add(m.bundle.vocabulary.words[i], m.bundle.vocabulary.vectors.data() + i * m.vectors.dim,
                    m.vectors.dim);
    m.vectorizer = std::make_unique<text::WordVectorizer>(m.vectors);
    try {
      m.load_tokenizer();
    } catch (const Error&) {
      // encode() makes it again and reports why
    }
  };
  runtime::pool().run_tasks(2, [&](std::int64_t task, int) { task == 0 ? build_generator() : build_estimator_and_text(); });
}

Pipeline::~Pipeline() = default;

const bundle::Bundle& Pipeline::bundle() const { return impl_->bundle; }
int Pipeline::threads() const { return impl_->threads; }
Precision Pipeline::precision() const { return impl_->options.precision; }

TextInput Pipeline::encode(const std::string& text, const std::string& source) const {
  const bool blank = std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isspace(c); });
  if (blank) fail(source, "", "the text is empty");
  impl_->load_tokenizer();
  std::vector<std::string> tokens;
  for (const text::CaptionToken& t : impl_->tokenizer->tokenize(text, source)) tokens.push_back(t.token());
  return encode_tokens(text, tokens, source);
}

TextInput Pipeline::encode_tokens(const std::string& label, const std::vector<std::string>& tokens,
                                  const std::string& source) const {
  if (tokens.empty()) fail(source, "", "the text has no words");
  TextInput in;
  in.text = label;
  const std::size_t kept = std::min(tokens.size(), text::kMaxTextTokens);
  in.tokens.assign(tokens.begin(), tokens.begin() + static_cast<std::ptrdiff_t>(kept));
  in.dropped_tokens = static_cast<int>(tokens.size() - kept);
  text::EncodedText enc = text::encode_tokens(*impl_->vectorizer, in.tokens);
  in.cap_len = static_cast<int>(enc.cap_len);
  for (std::size_t i = 0; i < kept; ++i)
    if (!enc.features[i + 1].known) in.unknown_words.push_back(in.tokens[i].substr(0, in.tokens[i].find('/')));
  if (in.unknown_words.size() == kept) {
    std::string words;
    for (const auto& w : in.unknown_words) words += (words.empty() ? "" : ", ") + w;
    fail(source, "", "none of its words is in the model's vocabulary (" + words + ")");
  }
  in.word_emb = std::move(enc.word_emb);
  in.pos_ohot = std::move(enc.pos_ohot);
  return in;
}

LengthDistribution Pipeline::length_distribution(const TextInput& in) {
  Impl& m = *impl_;
  if (!m.bundle.info.has(bundle::Component::LengthEstimator))
    fail(m.bundle.dir.string(), "components",
         "the bundle has no length estimator; give the length (--length 64 or --length 3.2s)");
  m.check_text(in, in.text);
  m.use_threads();
  LengthDistribution d;
  d.probabilities = m.probabilities(in);
  d.unit_length = m.bundle.info.unit_length;
  d.fps = m.bundle.info.fps;
  return d;
}

std::vector<float> Pipeline::denormalise(const std::vector<float>& normalised) const {
  const Impl& m = *impl_;
  const std::size_t dim = m.bundle.mean.size();
  if (normalised.size() % dim != 0)
    fail("", "denormalise", "not a whole number of " + std::to_string(dim) + "-d frames");
  return denormalised(normalised, m.bundle.mean, m.bundle.std);
}

std::vector<ItemResult> Pipeline::generate(const std::vector<TextInput>& texts, const std::vector<Item>& items,
                                           const GenerateOptions& options) {
  return impl_->generate(texts, items, options);
}

std::vector<ItemResult> Pipeline::Impl::generate(const std::vector<TextInput>& texts, const std::vector<Item>& items,
                                                 const GenerateOptions& o) {
  const bundle::BundleInfo& info = bundle.info;
  const int unit = info.unit_length;
  const int max_codes = kMaxFrames / unit;
  if (o.batch < 1) fail("", "generation batch", "must be at least 1");
  if (o.crossfade_frames < 0 || o.crossfade_frames % unit != 0 || o.crossfade_frames > kMaxFrames / 2)
    fail("", "cross-fade", std::to_string(o.crossfade_frames) + " frames: give a multiple of " +
                               std::to_string(unit) + " up to " + std::to_string(kMaxFrames / 2));
  for (const auto& [frames, what] : {std::pair{o.lead_in_frames, "lead-in"}, std::pair{o.inertialize_frames, "inertialization"}})
    if (frames < 0 || frames % unit != 0 || frames > kMaxFrames / 2)
      fail("", what, std::to_string(frames) + " frames: give a multiple of " + std::to_string(unit) + " up to " +
                         std::to_string(kMaxFrames / 2));
  if (o.smooth_frames < 0 || o.smooth_frames > kMaxFrames / 2)
    fail("", "smoothing", std::to_string(o.smooth_frames) + " frames: give 0 up to " + std::to_string(kMaxFrames / 2));
  if (!(o.smooth_sigma >= 0.0 && o.smooth_sigma <= 4.0))
    fail("", "smoothing sigma", std::to_string(o.smooth_sigma) + " frames: give 0 (none) up to 4");
  if (o.crossfade_frames > 0 && o.inertialize_frames > 0)
    fail("", "inertialization", "give a cross-fade or inertialization, not both");
  if (o.boundary != Boundary::kRestart &&
      (o.crossfade_frames > 0 || o.lead_in_frames > 0 || o.inertialize_frames > 0 || o.smooth_frames > 0))
    fail("", "boundary", "a cross-fade, lead-in, inertialization or smoothing needs the restart boundary (each segment generated alone)");
  const int extra_codes = o.boundary == Boundary::kRestart ? (o.crossfade_frames + o.lead_in_frames) / unit : 0;
  for (std::size_t t = 0; t < texts.size(); ++t) check_text(texts[t], texts[t].text.empty() ? "text " + std::to_string(t) : texts[t].text);

  // Every problem before any work: segments, text indices, given lengths, the estimator.
  struct SegmentPlan {
    int codes = 0;         // the segment's own codes
    int run = 0;           // codes generated (+ the cross-fade's lead-in for a restarted later segment)
    bool sampled = false;
    int draws = 0;
  };
  std::vector<std::vector<SegmentPlan>> plan(items.size());
  std::size_t rounds = 0;
  for (std::size_t i = 0; i < items.size(); ++i) {
    const Item& item = items[i];
    if (item.segments.empty()) fail("", "generate", "item " + std::to_string(i) + " has no segment");
    if (item.segments.size() > static_cast<std::size_t>(kMaxSegments))
      fail(item.segments.front().source, "", std::to_string(item.segments.size()) + " segments: at most " +
                                                 std::to_string(kMaxSegments));
    rounds = std::max(rounds, item.segments.size());
    plan[i].resize(item.segments.size());
    for (std::size_t j = 0; j < item.segments.size(); ++j) {
      const Segment& s = item.segments[j];
      if (s.text < 0 || static_cast<std::size_t>(s.text) >= texts.size())
        fail(s.source, "", "names text " + std::to_string(s.text) + " of " + std::to_string(texts.size()));
      if (s.length) {
        plan[i][j].codes = resolve_length_frames(*s.length, info.fps, unit, s.source) / unit;
      } else if (!info.has(bundle::Component::LengthEstimator)) {
        fail(bundle.dir.string(), "components",
             "the bundle has no length estimator; give the length (--length 64 or --length 3.2s)");
      }
    }
  }

  use_threads();
  // Each item's draws from its own generator: libtorch's CPU generator, reproduced (the seeds give
  // the motions they gave when this pipeline ran on libtorch).
  std::vector<runtime::TorchCpuGenerator> gens;
  gens.reserve(items.size());
  for (const Item& item : items) gens.emplace_back(sample_seed(item.seed, item.sample));

  std::map<int, std::vector<double>> probs;  // per text: the length estimator's softmax, float64
  auto probabilities_of = [&](int text) -> const std::vector<double>& {
    auto it = probs.find(text);
    if (it == probs.end()) it = probs.emplace(text, probabilities(texts[static_cast<std::size_t>(text)])).first;
    return it->second;
  };

  const infer::GeneratorRuntime& gnet = *generator;
  const std::int64_t lat = info.network.dim_movement_latent, dz = info.network.dim_z;
  // Per item: each segment's generated codes (run x latent), attention, and the state it ends in.
  struct ItemState {
    std::vector<std::vector<float>> codes;  // per segment: (run, latent)
    std::vector<std::vector<float>> attention;
    infer::StepState end;                   // rows (1, ·)
    int steps_done = 0;                    // noise steps drawn so far
  };
  std::vector<ItemState> state(items.size());

  for (std::size_t j = 0; j < rounds; ++j) {
    std::vector<std::size_t> active;
    for (std::size_t i = 0; i < items.size(); ++i) {
      if (items[i].segments.size() <= j) continue;
      active.push_back(i);
      SegmentPlan& p = plan[i][j];
      if (!items[i].segments[j].length) {
        // The official rule: redrawn at most twice while below min_sample_codes; class 0 (which the
        // third draw may keep) would be an empty motion, so one code is the least made.
        p.sampled = true;
        int cls = 0;
        for (int draw = 0; draw <= kMaxRedraws; ++draw) {
          const std::vector<double>& p_text = probabilities_of(items[i].segments[j].text);
          cls = static_cast<int>(gens[i].multinomial_one(p_text.data(), static_cast<std::int64_t>(p_text.size())));
          p.draws = draw + 1;
          if (cls >= info.min_sample_codes) break;
        }
        p.codes = std::clamp(cls, 1, max_codes);
      }
      // A lead-in (cross-fade, dropped frames) is cut short where the segment would pass the
      // model's 196 frames: the cross-fade keeps the frames it can, the dropped ones go first.
      p.run = std::min(p.codes + (j > 0 ? extra_codes : 0), std::max(p.codes, max_codes));
    }
    // Longest first, cut into calls of at most o.batch samples (results do not depend on the cut).
    std::stable_sort(active.begin(), active.end(), [&](std::size_t a, std::size_t b) { return plan[a][j].run > plan[b][j].run; });
    const bool carry = j > 0 && o.boundary != Boundary::kRestart;
    for (std::size_t a = 0; a < active.size(); a += static_cast<std::size_t>(o.batch)) {
      const std::vector<std::size_t> rows(active.begin() + static_cast<std::ptrdiff_t>(a),
                                          active.begin() + static_cast<std::ptrdiff_t>(
                                                               std::min(active.size(), a + static_cast<std::size_t>(o.batch))));
      const auto n = static_cast<std::int64_t>(rows.size());
      // The call's texts: each distinct one once.
      std::vector<int> used;
      infer::Conditions c;
      for (std::size_t r : rows) {
        const int t = items[r].segments[j].text;
        auto at = std::find(used.begin(), used.end(), t);
        if (at == used.end()) at = used.insert(used.end(), t);
        c.text_of.push_back(at - used.begin());
        c.codes.push_back(plan[r][j].run);
      }
      for (int u : used) {
        const TextInput& in = texts[static_cast<std::size_t>(u)];
        c.texts.push_back({in.word_emb.data(), in.pos_ohot.data(), in.cap_len});
      }
      infer::StepState start;
      if (carry) {
        const std::size_t layers = state[rows.front()].end.h_pri.size();
        start.h_pri.resize(layers);
        start.h_dec.resize(layers);
        for (std::size_t l = 0; l < layers; ++l)
          for (std::size_t r : rows) {
            start.h_pri[l].insert(start.h_pri[l].end(), state[r].end.h_pri[l].begin(), state[r].end.h_pri[l].end());
            start.h_dec[l].insert(start.h_dec[l].end(), state[r].end.h_dec[l].begin(), state[r].end.h_dec[l].end());
          }
        for (std::size_t r : rows)
          start.mov_in.insert(start.mov_in.end(), state[r].end.mov_in.begin(), state[r].end.mov_in.end());
        c.start = &start;
        c.start_code_only = o.boundary == Boundary::kCarryCode;
      }
      // Each item's noise from its own generator, only for its own steps: what it draws next (a
      // later segment's length and noise) then never depends on the call's longest member.
      // For dz a multiple of kNormalBlock one draw of (run, dz) is `run` draws of (dz) in a row, number
      // for number: each item's noise is drawn at once rather than a small draw a step.
      const bool at_once = !o.noise && dz % kNormalBlock == 0;
      std::vector<std::vector<float>> drawn(static_cast<std::size_t>(n));
      for (std::int64_t k = 0; at_once && k < n; ++k) {
        const std::size_t r = rows[static_cast<std::size_t>(k)];
        drawn[static_cast<std::size_t>(k)].resize(static_cast<std::size_t>(plan[r][j].run * dz));
        gens[r].randn(drawn[static_cast<std::size_t>(k)].data(), plan[r][j].run * dz);
      }
      auto noise = [&](std::int64_t step, float* eps) {
        for (std::int64_t k = 0; k < n; ++k) {
          const std::size_t r = rows[static_cast<std::size_t>(k)];
          float* e = eps + k * dz;
          if (step >= plan[r][j].run) {
            std::fill(e, e + dz, 0.0f);
            continue;
          }
          const int global = state[r].steps_done + static_cast<int>(step);
          if (o.noise)
            o.noise(static_cast<int>(r), global, e, static_cast<int>(dz));
          else if (at_once)
            std::copy_n(drawn[static_cast<std::size_t>(k)].data() + step * dz, dz, e);
          else
            gens[r].randn(e, dz);
        }
      };
      const infer::StepsOutput g = gnet.generate(c, noise);
      for (std::int64_t k = 0; k < n; ++k) {
        const std::size_t r = rows[static_cast<std::size_t>(k)];
        const SegmentPlan& p = plan[r][j];
        ItemState& st = state[r];
        const float* codes_k = g.codes.data() + k * g.steps * lat;
        st.codes.emplace_back(codes_k, codes_k + p.run * lat);
        st.steps_done += p.run;
        st.end.h_pri.clear();
        st.end.h_dec.clear();
        for (const auto& h : g.end.h_pri) {
          const std::size_t w = h.size() / static_cast<std::size_t>(n);
          st.end.h_pri.emplace_back(h.begin() + k * w, h.begin() + (k + 1) * w);
        }
        for (const auto& h : g.end.h_dec) {
          const std::size_t w = h.size() / static_cast<std::size_t>(n);
          st.end.h_dec.emplace_back(h.begin() + k * w, h.begin() + (k + 1) * w);
        }
        st.end.mov_in.assign(g.end.mov_in.begin() + k * lat, g.end.mov_in.begin() + (k + 1) * lat);
        if (o.attention) {
          const int cap = texts[static_cast<std::size_t>(items[r].segments[j].text)].cap_len;
          const int lead = p.run - p.codes;  // a cross-fade's lead-in steps are not the segment's own
          // Weights (B, W, T): the segment's own steps, a row of its text's words each.
          std::vector<float> att(static_cast<std::size_t>((p.run - lead) * cap));
          const float* a_k = g.att_weights.data() + k * g.words * g.steps;
          for (int t = lead; t < p.run; ++t)
            for (int w = 0; w < cap; ++w) att[static_cast<std::size_t>((t - lead) * cap + w)] = a_k[w * g.steps + t];
          st.attention.push_back(std::move(att));
        } else {
          st.attention.emplace_back();
        }
      }
    }
  }

  // Decoding, each sample alone on one thread (decode_each). Carried over: segment j's frames come
  // from the codes of segments 0..j, none after (so appending a segment never changes the earlier
  // ones); restarted: each segment's own codes.
  const int dim = info.feature_dim;
  std::vector<ItemResult> out(items.size());
  for (std::size_t a = 0; a < items.size(); a += static_cast<std::size_t>(o.batch)) {
    const std::size_t b = std::min(items.size(), a + static_cast<std::size_t>(o.batch));
    struct Row {
      std::size_t item, segment;
      std::vector<float> codes;  // (T, latent)
    };
    std::vector<Row> decode_rows;
    for (std::size_t i = a; i < b; ++i) {
      const ItemState& st = state[i];
      for (std::size_t j = 0; j < st.codes.size(); ++j) {
        if (o.boundary != Boundary::kRestart) {
          // Prefixes (or, decode_whole, the whole item once, taken apart below).
          if (o.decode_whole && j + 1 < st.codes.size()) continue;
          std::vector<float> prefix;
          for (std::size_t k = 0; k <= j; ++k) prefix.insert(prefix.end(), st.codes[k].begin(), st.codes[k].end());
          decode_rows.push_back({i, j, std::move(prefix)});
        } else {
          decode_rows.push_back({i, j, st.codes[j]});
        }
      }
    }
    // Each row's codes in place, its frames into its own buffer.
    std::vector<std::int64_t> lengths;
    // On cache lines, as the decoder's kernels like their rows (see generator_runtime.cpp's Buffer).
    using Buffer = gemv::AlignedVector<float>;
    std::vector<Buffer> decoded(decode_rows.size());
    std::vector<float*> to;
    const std::int64_t pose = gnet.pose();
    for (std::size_t r = 0; r < decode_rows.size(); ++r) {
      lengths.push_back(static_cast<std::int64_t>(decode_rows[r].codes.size()) / lat);
      decoded[r].resize(static_cast<std::size_t>(lengths.back() * unit * pose));
      to.push_back(decoded[r].data());
    }
    Buffer codes;  // (rows, longest, latent), as decode_each reads them
    std::int64_t longest = 0;
    for (std::int64_t l : lengths) longest = std::max(longest, l);
    codes.assign(static_cast<std::size_t>(static_cast<std::int64_t>(decode_rows.size()) * longest * lat), 0.0f);
    for (std::size_t r = 0; r < decode_rows.size(); ++r)
      std::copy(decode_rows[r].codes.begin(), decode_rows[r].codes.end(),
                codes.begin() + static_cast<std::ptrdiff_t>(static_cast<std::int64_t>(r) * longest * lat));
    if (!decode_rows.empty()) gnet.decode_each(codes.data(), longest * lat, lengths, to);

    for (std::size_t i = a; i < b; ++i) {
      ItemResult& res = out[i];
      int total = 0;
      for (const SegmentPlan& p : plan[i]) total += p.codes * unit;
      res.frames = total;
      std::vector<float> normalised(static_cast<std::size_t>(total) * dim);
      int at = 0;
      // decode_whole: one row holds every segment; its segments are taken in turn from it.
      std::vector<std::pair<std::size_t, std::size_t>> parts;  // (row, segment)
      for (std::size_t r = 0; r < decode_rows.size(); ++r) {
        if (decode_rows[r].item != i) continue;
        if (o.decode_whole && o.boundary != Boundary::kRestart)
          for (std::size_t j = 0; j <= decode_rows[r].segment; ++j) parts.emplace_back(r, j);
        else
          parts.emplace_back(r, decode_rows[r].segment);
      }
      for (const auto& [r, j] : parts) {
        const SegmentPlan& p = plan[i][j];
        const Buffer& d = decoded[r];  // (frames, dim)
        const float* src = d.data();
        const auto d_frames = static_cast<int>(d.size() / static_cast<std::size_t>(dim));
        const int own = p.codes * unit;
        // Carried over: the prefix decoding's last `own` frames (decode_whole: the segment's own
        // frames of the whole decoding); restarted: the segment's frames after its cross-fade
        // lead-in, whose frames are blended into the previous segment's end.
        const bool whole = o.decode_whole && o.boundary != Boundary::kRestart;
        const int first = whole ? at : d_frames - own;
        std::copy(src + static_cast<std::size_t>(first) * dim, src + static_cast<std::size_t>(first + own) * dim,
                  normalised.begin() + static_cast<std::ptrdiff_t>(at) * dim);
        const int fade = o.boundary == Boundary::kRestart ? std::min({o.crossfade_frames, first, at, own}) : 0;
        for (int f = 0; f < fade && o.boundary == Boundary::kRestart; ++f) {
          const float w = fade_weight(o.crossfade_shape, (static_cast<float>(f) + 0.5f) / static_cast<float>(fade));
          float* dst = normalised.data() + static_cast<std::size_t>(at - fade + f) * dim;
          const float* lead = src + static_cast<std::size_t>(first - fade + f) * dim;
          for (int c = 0; c < dim; ++c) dst[c] = (1.0f - w) * dst[c] + w * lead[c];
        }
        // Each segment smoothed alone first, so the inertialization continues its smoothed end.
        if (o.smooth_sigma > 0.0) smooth_segment(normalised.data(), at, own, dim, o.smooth_sigma);
        if (o.boundary == Boundary::kRestart && o.inertialize_frames > 0 && at > 0)
          inertialize(normalised.data(), at, own, dim, o.inertialize_frames);
        if (o.boundary == Boundary::kRestart && o.smooth_frames > 0 && at > 0)
          smooth_start(normalised.data(), at, own, dim, o.smooth_frames);
        SegmentResult s;
        s.text = items[i].segments[j].text;
        s.start_frame = at;
        s.codes = p.codes;
        s.frames = own;
        s.length_sampled = p.sampled;
        s.length_draws = p.draws;
        s.attention = std::move(state[i].attention[j]);
        res.segments.push_back(std::move(s));
        at += own;
      }
      if (o.features || o.joints) {
        const std::vector<float> f = denormalised(normalised, bundle.mean, bundle.std);
        res.features = FeatureMotion(total, dim, static_cast<float>(info.fps));
        res.features.values = f;
        if (o.joints) {
          RecoverFromRicJob job;
          job.features = &res.features;
          job.skeleton = skeleton;
          job.source = "sample " + std::to_string(items[i].sample);
          res.joints = job.run();
          res.joints.fps = static_cast<float>(info.fps);
        }
        if (!o.features) res.features = FeatureMotion();
      }
      if (o.normalised) res.normalised = std::move(normalised);
    }
  }
  return out;
}

}  // namespace t2m::generation
