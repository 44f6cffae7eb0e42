#include "model/sampler.h"

#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <mutex>
#include <thread>
#include <utility>

#include "model/safetensors_torch.h"
#include "model/t2m_nets.h"
#include "model/text/caption_tokenizer.h"
#include "model/text/prompt_file.h"
#include "model/text/word_vectorizer.h"
#include "model/text/word_vectors.h"
#include "skeleton/error.h"
#include "skeleton/features.h"
#include "skeleton/skeleton_def.h"

namespace t2m::sampler {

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
  // One grammar for --length and prompt files: the torch-free parser the fuzzer exercises.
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

// A tensor over a float32 view's bytes in the mapped file, without copying; other dtypes are
// copied (float16 decoded to float32). Valid while the file is mapped. The bytes need no alignment: the copy into the
// parameters reads them with unaligned loads.
torch::Tensor mapped_tensor(const safetensors::TensorView& view) {
  if (view.dtype != safetensors::Dtype::F32) return safetensors::to_tensor(view);  // F16: decoded to float32
  // from_blob wants a mutable pointer; the tensor is only ever read (copied from).
  return torch::from_blob(const_cast<std::byte*>(view.data), view.shape, torch::kFloat32);
}

}  // namespace

namespace {
nets::StepPrecision step_precision(Precision p) {
  switch (p) {
    case Precision::kFp16: return nets::StepPrecision::kFp16;
    case Precision::kInt8: return nets::StepPrecision::kInt8;
    case Precision::kBf16: return nets::StepPrecision::kBf16;
    default: return nets::StepPrecision::kFp32;
  }
}
}  // namespace

struct Sampler::Impl {
  bundle::Bundle bundle;
  SamplerOptions options;
  int threads = 1;
  const SkeletonDef* skeleton = nullptr;
  text::WordVectors vectors;
  std::unique_ptr<text::WordVectorizer> vectorizer;
  mutable std::once_flag tokenizer_once;
  mutable std::unique_ptr<text::CaptionTokenizer> tokenizer;
  std::unique_ptr<nets::T2MNets> nets;
  torch::Tensor mean, std;  // (dim,)

  void use_threads() const { nets::set_num_threads(threads); }
};

Sampler::Sampler(bundle::Bundle b, const SamplerOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.bundle = std::move(b);
  m.options = options;
  if (!m.bundle.weights) fail(m.bundle.dir.string(), "weights", "the bundle has no weights loaded");
  m.threads = options.threads > 0 ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  m.skeleton = &skeleton_by_name(m.bundle.info.skeleton);

  m.vectors.dim = static_cast<std::size_t>(m.bundle.vocabulary.dim);
  for (std::size_t i = 0; i < m.bundle.vocabulary.words.size(); ++i)
    m.vectors.add(m.bundle.vocabulary.words[i], m.bundle.vocabulary.vectors.data() + i * m.vectors.dim, m.vectors.dim);
  m.vectorizer = std::make_unique<text::WordVectorizer>(m.vectors);

  m.use_threads();
  torch::NoGradGuard no_grad;
  unsigned parts = nets::kGenerator;
  if (m.bundle.info.has(bundle::Component::LengthEstimator)) parts |= nets::kEstimator;
  // Only the parts sampling needs are built; the evaluator's tensors stay in the mapped file.
  m.nets = std::make_unique<nets::T2MNets>(m.bundle.info.network, parts);
  // float32 tensors as views of the mapped file: load_state copies them once, into the parameters
  // (float16 storage is decoded to float32 first).
  nets::TensorMap tensors;
  for (const auto& view : m.bundle.weights->tensors()) {
    const std::string prefix = view.name.substr(0, view.name.find('.'));
    auto in = [&](bundle::Component c) {
      const auto& prefixes = bundle::component_prefixes(c);
      return std::find(prefixes.begin(), prefixes.end(), prefix) != prefixes.end();
    };
    const bool wanted =
        in(bundle::Component::Generator) || ((parts & nets::kEstimator) && in(bundle::Component::LengthEstimator));
    if (wanted) tensors.emplace(view.name, mapped_tensor(view));
  }
  m.nets->load(tensors, (m.bundle.dir / bundle::kWeightsFile).string(), parts);
  m.nets->eval();
  if (m.options.precision == Precision::kAuto)
    m.options.precision = m.nets->generator->step_weights_fit_half() ? Precision::kFp16 : Precision::kFp32;
  m.nets->generator->set_step_precision(step_precision(m.options.precision));
  m.mean = torch::from_blob(m.bundle.mean.data(), {static_cast<std::int64_t>(m.bundle.mean.size())}, torch::kFloat32)
               .clone();
  m.std = torch::from_blob(m.bundle.std.data(), {static_cast<std::int64_t>(m.bundle.std.size())}, torch::kFloat32)
              .clone();
}

Sampler::~Sampler() = default;

const bundle::Bundle& Sampler::bundle() const { return impl_->bundle; }
int Sampler::threads() const { return impl_->threads; }
Precision Sampler::precision() const { return impl_->options.precision; }

TextInput Sampler::encode(const std::string& text) const {
  const bool blank = std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isspace(c); });
  if (blank) fail("--text", "", "the text is empty");
  std::call_once(impl_->tokenizer_once, [this] {
    text::CaptionTokenizerConfig cfg;
    cfg.wordnet.dir = impl_->options.wordnet_dir;
    impl_->tokenizer = std::make_unique<text::CaptionTokenizer>(cfg);
  });
  std::vector<std::string> tokens;
  for (const text::CaptionToken& t : impl_->tokenizer->tokenize(text, "--text")) tokens.push_back(t.token());
  return encode_tokens(text, tokens);
}

TextInput Sampler::encode_tokens(const std::string& label, const std::vector<std::string>& tokens) const {
  if (tokens.empty()) fail("--text", "", "the text has no words");
  TextInput in;
  in.text = label;
  const std::size_t kept = std::min(tokens.size(), text::kMaxTextTokens);
  in.tokens.assign(tokens.begin(), tokens.begin() + static_cast<std::ptrdiff_t>(kept));
  in.dropped_tokens = static_cast<int>(tokens.size() - kept);
  const text::EncodedText enc = text::encode_tokens(*impl_->vectorizer, in.tokens);
  in.cap_len = static_cast<int>(enc.cap_len);
  for (std::size_t i = 0; i < kept; ++i)
    if (!enc.features[i + 1].known) in.unknown_words.push_back(in.tokens[i].substr(0, in.tokens[i].find('/')));
  if (in.unknown_words.size() == kept) {
    std::string words;
    for (const auto& w : in.unknown_words) words += (words.empty() ? "" : ", ") + w;
    fail("--text", "", "none of its words is in the model's vocabulary (" + words + ")");
  }
  return in;
}

namespace {

struct TextTensors {
  torch::Tensor word_embs, pos_ohot, cap_lens;
};

TextTensors text_tensors(const text::WordVectorizer& vectorizer, const TextInput& in, std::int64_t batch) {
  text::EncodedText enc = text::encode_tokens(vectorizer, in.tokens);
  const auto len = static_cast<std::int64_t>(enc.length);
  TextTensors t;
  t.word_embs = torch::from_blob(enc.word_emb.data(), {1, len, static_cast<std::int64_t>(enc.dim)}, torch::kFloat32)
                    .clone()
                    .expand({batch, -1, -1})
                    .contiguous();
  t.pos_ohot = torch::from_blob(enc.pos_ohot.data(), {1, len, static_cast<std::int64_t>(text::kPosCategories)},
                                torch::kFloat32)
                   .clone()
                   .expand({batch, -1, -1})
                   .contiguous();
  t.cap_lens = torch::full({batch}, static_cast<std::int64_t>(enc.cap_len), torch::kInt64);
  return t;
}

}  // namespace

LengthDistribution Sampler::length_distribution(const TextInput& in) {
  Impl& m = *impl_;
  if (!m.bundle.info.has(bundle::Component::LengthEstimator))
    fail(m.bundle.dir.string(), "components",
         "the bundle has no length estimator; give the length (--length 64 or --length 3.2s)");
  m.use_threads();
  torch::NoGradGuard no_grad;
  const TextTensors t = text_tensors(*m.vectorizer, in, 1);
  const torch::Tensor probs = torch::softmax(m.nets->estimator(t.word_embs, t.pos_ohot, t.cap_lens), -1)
                                  .squeeze(0)
                                  .to(torch::kFloat64)
                                  .contiguous();
  LengthDistribution d;
  d.probabilities.assign(probs.data_ptr<double>(), probs.data_ptr<double>() + probs.numel());
  d.unit_length = m.bundle.info.unit_length;
  d.fps = m.bundle.info.fps;
  return d;
}

SampleResult Sampler::sample(const SampleRequest& request) {
  Impl& m = *impl_;
  const bundle::BundleInfo& info = m.bundle.info;
  if (request.num_samples < 1 || request.num_samples > kMaxSamples)
    fail("-n", "", std::to_string(request.num_samples) + " samples: ask for 1 to " + std::to_string(kMaxSamples));
  SampleResult result;
  result.threads = m.threads;
  result.precision = m.options.precision;
  result.text = request.tokens.empty() ? encode(request.text) : encode_tokens(request.text, request.tokens);
  const int n = request.num_samples;
  const int unit = info.unit_length;

  int given_codes = 0;
  if (request.length) given_codes = resolve_length_frames(*request.length, info.fps, unit) / unit;
  else result.length = length_distribution(result.text);

  m.use_threads();
  torch::NoGradGuard no_grad;

  // Each sample's own generator: its length first, then its noise, step by step.
  std::vector<at::Generator> gens;
  gens.reserve(n);
  for (int k = 0; k < n; ++k) gens.push_back(at::make_generator<at::CPUGeneratorImpl>(sample_seed(request.seed, k)));

  result.samples.resize(n);
  const int max_codes = kMaxFrames / unit;
  torch::Tensor probs;
  if (result.length) probs = torch::tensor(result.length->probabilities, torch::kFloat64);
  for (int k = 0; k < n; ++k) {
    Sample& s = result.samples[k];
    s.index = k;
    if (!result.length) {
      s.codes = given_codes;
      continue;
    }
    s.length_sampled = true;
    int cls = 0;
    for (int draw = 0; draw <= kMaxRedraws; ++draw) {
      cls = static_cast<int>(torch::multinomial(probs, 1, false, gens[k]).item<std::int64_t>());
      s.length_draws = draw + 1;
      if (cls >= info.min_sample_codes) break;
    }
    // Class 0 (kept by the official third draw) would be an empty motion: one code is the least we make.
    s.codes = std::clamp(cls, 1, max_codes);
  }
  for (Sample& s : result.samples) s.frames = s.codes * unit;

  // One text row for all samples: the text is encoded once (generate() shares it).
  const TextTensors t = text_tensors(*m.vectorizer, result.text, 1);
  std::vector<std::int64_t> m_lens;
  int steps = 0;
  for (const Sample& s : result.samples) {
    m_lens.push_back(s.frames);
    steps = std::max(steps, s.codes);
  }
  const std::int64_t dim_z = info.network.dim_z;
  const NoiseFn& user_noise = request.noise;
  torch::Tensor eps = torch::empty({n, dim_z}, torch::kFloat32);  // reused by every step
  auto noise = [&](std::int64_t step, const auto&) {
    for (int k = 0; k < n; ++k) {
      if (user_noise) {
        user_noise(k, static_cast<int>(step), eps[k].data_ptr<float>(), static_cast<int>(dim_z));
      } else {
        eps[k].copy_(torch::randn({dim_z}, gens[k], torch::kFloat32));
      }
    }
    return eps;
  };
  // Each sample is decoded on its own codes, on one thread (decode_each): a longer neighbour's codes
  // would run past this sample's end into the decoder's convolutions, and libtorch splits a
  // convolution over threads differently for a batch than for one sample (1-ulp differences), so
  // sample k would depend on N.
  nets::Generation g = m.nets->generator->generate(t.word_embs, t.pos_ohot, t.cap_lens,
                                                   torch::tensor(m_lens, torch::kInt64), noise, steps, false);
  std::vector<std::int64_t> code_counts;
  for (const Sample& s : result.samples) code_counts.push_back(s.codes);
  const std::vector<torch::Tensor> decoded = m.nets->generator->decode_each(g.codes, code_counts);

  const int dim = info.feature_dim;
  for (int k = 0; k < n; ++k) {
    Sample& s = result.samples[k];
    const torch::Tensor motion = (decoded[k] * m.std + m.mean).contiguous();
    s.features = FeatureMotion(s.frames, dim, static_cast<float>(info.fps));
    std::copy(motion.data_ptr<float>(), motion.data_ptr<float>() + motion.numel(), s.features.values.begin());
    RecoverFromRicJob job;
    job.features = &s.features;
    job.skeleton = m.skeleton;
    job.source = "sample " + std::to_string(k);
    s.joints = job.run();
    s.joints.fps = static_cast<float>(info.fps);
    const torch::Tensor att = g.att_weights[k]
                                  .index({torch::indexing::Slice(0, result.text.cap_len),
                                          torch::indexing::Slice(0, s.codes)})
                                  .t()
                                  .contiguous();
    s.attention.assign(att.data_ptr<float>(), att.data_ptr<float>() + att.numel());
  }
  return result;
}

}  // namespace t2m::sampler
