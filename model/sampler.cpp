#include "model/sampler.h"

#include <utility>

#include "skeleton/error.h"

namespace t2m::sampler {

struct Sampler::Impl {
  explicit Impl(bundle::Bundle b, const SamplerOptions& o)
      : pipeline(std::move(b), generation::PipelineOptions{o.threads, o.precision, o.wordnet_dir}) {}
  generation::Pipeline pipeline;
};

Sampler::Sampler(bundle::Bundle b, const SamplerOptions& options)
    : impl_(std::make_unique<Impl>(std::move(b), options)) {}

Sampler::~Sampler() = default;

const bundle::Bundle& Sampler::bundle() const { return impl_->pipeline.bundle(); }
int Sampler::threads() const { return impl_->pipeline.threads(); }
Precision Sampler::precision() const { return impl_->pipeline.precision(); }
generation::Pipeline& Sampler::pipeline() { return impl_->pipeline; }

TextInput Sampler::encode(const std::string& text) const { return impl_->pipeline.encode(text); }

TextInput Sampler::encode_tokens(const std::string& label, const std::vector<std::string>& tokens) const {
  return impl_->pipeline.encode_tokens(label, tokens);
}

LengthDistribution Sampler::length_distribution(const TextInput& in) { return impl_->pipeline.length_distribution(in); }

SampleResult Sampler::sample(const SampleRequest& request) {
  generation::Pipeline& p = impl_->pipeline;
  if (request.num_samples < 1 || request.num_samples > kMaxSamples)
    fail("-n", "", std::to_string(request.num_samples) + " samples: ask for 1 to " + std::to_string(kMaxSamples));
  SampleResult result;
  result.threads = p.threads();
  result.precision = p.precision();
  result.text = request.tokens.empty() ? encode(request.text) : encode_tokens(request.text, request.tokens);
  const bundle::BundleInfo& info = p.bundle().info;
  if (request.length) resolve_length_frames(*request.length, info.fps, info.unit_length);  // its error first
  else result.length = length_distribution(result.text);

  std::vector<generation::Item> items(static_cast<std::size_t>(request.num_samples));
  for (int k = 0; k < request.num_samples; ++k) {
    generation::Item& item = items[static_cast<std::size_t>(k)];
    item.seed = request.seed;
    item.sample = k;
    item.segments.push_back({0, request.length, "--length"});
  }
  generation::GenerateOptions o;
  if (request.noise) {
    // Item k is sample k.
    o.noise = [&request](int item, int step, float* out, int dim) { request.noise(item, step, out, dim); };
  }
  std::vector<generation::ItemResult> made = p.generate({result.text}, items, o);
  result.samples.resize(made.size());
  for (std::size_t k = 0; k < made.size(); ++k) {
    Sample& s = result.samples[k];
    generation::ItemResult& r = made[k];
    const generation::SegmentResult& seg = r.segments.front();
    s.index = static_cast<int>(k);
    s.codes = seg.codes;
    s.frames = seg.frames;
    s.length_sampled = seg.length_sampled;
    s.length_draws = seg.length_draws;
    s.features = std::move(r.features);
    s.joints = std::move(r.joints);
    s.attention = std::move(r.segments.front().attention);
  }
  return result;
}

}  // namespace t2m::sampler
