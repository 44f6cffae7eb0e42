#include "model/named_params.h"

#include <cstring>

#include "model/net_config.h"
#include "model/safetensors.h"
#include "skeleton/error.h"

namespace t2m::params {

namespace {
std::string shape_text(const std::vector<std::int64_t>& shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + ")";
}
constexpr std::int64_t kKernel = 4;  // every official Conv1d / ConvTranspose1d of the snippet codecs
}  // namespace

std::int64_t FloatTensor::numel() const {
  std::int64_t n = 1;
  for (std::int64_t d : shape) n *= d;
  return n;
}

const FloatTensor& TensorSource::get(const std::string& name) const {
  const FloatTensor* t = find(name);
  if (t == nullptr) fail(source(), name, "missing");
  return *t;
}

const float* TensorSource::at(const std::string& name, const std::vector<std::int64_t>& shape) const {
  const FloatTensor& t = get(name);
  if (t.shape != shape) fail(source(), name, "has shape " + shape_text(t.shape) + ", expected " + shape_text(shape));
  return t.data;
}

const FloatTensor* FileSource::find(const std::string& name) const {
  if (auto it = seen_.find(name); it != seen_.end()) return &it->second;
  const safetensors::TensorView* v = file_.find(name);
  if (v == nullptr) return nullptr;
  FloatTensor t;
  t.shape = v->shape;
  const bool in_place = v->dtype == safetensors::Dtype::F32 &&
                        reinterpret_cast<std::uintptr_t>(v->data) % alignof(float) == 0;
  if (in_place) {
    t.data = reinterpret_cast<const float*>(v->data);
  } else {
    decoded_.push_back(safetensors::decode_f32(*v));
    t.data = decoded_.back().data();
  }
  return &seen_.emplace(name, std::move(t)).first->second;
}

std::string FileSource::source() const { return file_.path().string(); }

const FloatTensor* MapSource::find(const std::string& name) const {
  auto it = tensors_.find(name);
  return it == tensors_.end() ? nullptr : &it->second;
}

textenc::LinearParams linear(const TensorSource& s, const std::string& prefix, std::int64_t out, std::int64_t in) {
  return {s.at(prefix + ".weight", {out, in}), s.at(prefix + ".bias", {out}), out, in};
}

textenc::Params text_front(const TensorSource& s, const std::string& prefix, std::int64_t word, std::int64_t pos,
                           std::int64_t hidden) {
  textenc::Params t;
  t.pos_emb = linear(s, prefix + ".pos_emb", word, pos);
  t.input_emb = linear(s, prefix + ".input_emb", hidden, word);
  t.gru.input = hidden;
  t.gru.hidden = hidden;
  const float* h0 = s.at(prefix + ".hidden", {2, 1, hidden});  // forward's, then backward's
  auto direction = [&](const std::string& suffix, const float* first) {
    const std::string g = prefix + ".gru.";
    return bigru::DirectionParams{s.at(g + "weight_ih_l0" + suffix, {3 * hidden, hidden}),
                                  s.at(g + "weight_hh_l0" + suffix, {3 * hidden, hidden}),
                                  s.at(g + "bias_ih_l0" + suffix, {3 * hidden}),
                                  s.at(g + "bias_hh_l0" + suffix, {3 * hidden}), first};
  };
  t.gru.forward = direction("", h0);
  t.gru.backward = direction("_reverse", h0 + hidden);
  return t;
}

lengthest::Params estimator(const TensorSource& s, std::int64_t word, std::int64_t pos, std::int64_t hidden,
                            std::int64_t classes) {
  lengthest::Params p;
  p.front = text_front(s, "estimator", word, pos, hidden);
  // output: (Linear, LayerNorm, LeakyReLU) x 3 at 0, 3, 6, then the Linear at 9; widths
  // 2 hidden -> 512 -> 256 -> 128 -> classes (MotionLenEstimatorBiGRU's fixed nd = 512).
  const std::int64_t nd = nets::kLengthMlpWidth;
  const std::int64_t widths[] = {2 * hidden, nd, nd / 2, nd / 4};
  for (int b = 0; b < 3; ++b) {
    const std::string at = "estimator.output." + std::to_string(3 * b);
    const std::string norm = "estimator.output." + std::to_string(3 * b + 1);
    mlphead::BlockParams block;
    block.linear = linear(s, at, widths[b + 1], widths[b]);
    block.norm_weight = s.at(norm + ".weight", {widths[b + 1]});
    block.norm_bias = s.at(norm + ".bias", {widths[b + 1]});
    p.mlp.blocks.push_back(block);
  }
  p.mlp.output = linear(s, "estimator.output.9", classes, widths[3]);
  return p;
}

snippet::EncoderParams movement_encoder(const TensorSource& s, const std::string& prefix, std::int64_t input,
                                        std::int64_t hidden, std::int64_t latent) {
  snippet::EncoderParams p;
  // main: Conv1d, Dropout, LeakyReLU, Conv1d, Dropout, LeakyReLU (the dropouts: identity here).
  p.conv1 = {s.at(prefix + ".main.0.weight", {hidden, input, kKernel}), s.at(prefix + ".main.0.bias", {hidden}), input,
             hidden};
  p.conv2 = {s.at(prefix + ".main.3.weight", {latent, hidden, kKernel}), s.at(prefix + ".main.3.bias", {latent}),
             hidden, latent};
  p.linear = linear(s, prefix + ".out_net", latent, latent);
  return p;
}

snippet::DecoderParams movement_decoder(const TensorSource& s, const std::string& prefix, std::int64_t latent,
                                        std::int64_t hidden, std::int64_t pose) {
  snippet::DecoderParams p;
  // ConvTranspose1d weights are (in, out, kernel).
  p.deconv1 = {s.at(prefix + ".main.0.weight", {latent, hidden, kKernel}), s.at(prefix + ".main.0.bias", {hidden}),
               latent, hidden};
  p.deconv2 = {s.at(prefix + ".main.2.weight", {hidden, pose, kKernel}), s.at(prefix + ".main.2.bias", {pose}), hidden,
               pose};
  p.linear_weight = s.at(prefix + ".out_net.weight", {pose, pose});
  p.linear_bias = s.at(prefix + ".out_net.bias", {pose});
  return p;
}

}  // namespace t2m::params
