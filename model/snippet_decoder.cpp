#include "model/snippet_decoder.h"

#include <algorithm>
#include <cmath>

#include "model/leaky_relu.h"
#include "model/panel_gemm.h"
#include "skeleton/error.h"

namespace t2m::snippet {
namespace {

constexpr int kTaps = 4;            // kernel size of both transposed convolutions
constexpr std::int64_t kStride = 2;
constexpr std::int64_t kPadding = 1;

void check_layer(const ConvTransposeParams& p, const std::string& source, const std::string& name) {
  if (p.in < 1 || p.out < 1) fail(source, name, "needs at least one input and one output channel");
  if (p.weight == nullptr) fail(source, name + ".weight", "no data");
  if (p.bias == nullptr) fail(source, name + ".bias", "no data");
}

}  // namespace

void DecoderParams::validate(const std::string& source) const {
  check_layer(deconv1, source, "deconv1");
  check_layer(deconv2, source, "deconv2");
  if (deconv2.in != deconv1.out)
    fail(source, "deconv2", "takes " + std::to_string(deconv2.in) + " channels, deconv1 gives " +
                                std::to_string(deconv1.out));
  if (linear_weight == nullptr) fail(source, "linear.weight", "no data");
  if (linear_bias == nullptr) fail(source, "linear.bias", "no data");
  if (!std::isfinite(slope)) fail(source, "slope", "not a finite number");
}

Decoder::Layer Decoder::pack_layer(const ConvTransposeParams& p, const std::string& source) {
  Layer l;
  l.in = p.in;
  l.out = p.out;
  // torch's (in, out, tap) to rows (tap, out) of `in` columns: a tap's outputs side by side.
  std::vector<float> rows(static_cast<std::size_t>(p.out * kTaps * p.in));
  for (std::int64_t c = 0; c < p.in; ++c)
    for (std::int64_t o = 0; o < p.out; ++o)
      for (int k = 0; k < kTaps; ++k)
        rows[static_cast<std::size_t>((k * p.out + o) * p.in + c)] = p.weight[(c * p.out + o) * kTaps + k];
  l.taps = gemm::pack(rows.data(), nullptr, p.out * kTaps, p.in, source);
  l.bias.assign(p.bias, p.bias + p.out);
  return l;
}

Decoder::Decoder(const DecoderParams& params, const std::string& source) {
  params.validate(source);
  l1_ = pack_layer(params.deconv1, source + " deconv1");
  l2_ = pack_layer(params.deconv2, source + " deconv2");
  latent_ = params.deconv1.in;
  hidden_ = params.deconv1.out;
  pose_ = params.deconv2.out;
  linear_ = gemm::pack(params.linear_weight, params.linear_bias, pose_, pose_, source + " linear");
  slope_ = params.slope;
}

void Decoder::gather_taps(const Layer& l, const float* taps, std::int64_t steps, float* y) const {
  const std::int64_t rows = l.out * kTaps;
  // Output frame j = stride * t - padding + k gathers (t, k) pairs in the order of t.
  const std::int64_t frames = steps * kStride;
  for (std::int64_t j = 0; j < frames; ++j) {
    float* yj = y + j * l.out;
    std::copy(l.bias.begin(), l.bias.end(), yj);
    for (int k = 0; k < kTaps; ++k) {
      const std::int64_t num = j + kPadding - k;  // stride * t
      if (num < 0 || num % kStride != 0) continue;
      const std::int64_t t = num / kStride;
      if (t >= steps) continue;
      const float* tk = taps + t * rows + k * l.out;
      for (std::int64_t o = 0; o < l.out; ++o) yj[o] += tk[o];
    }
    leaky_relu(yj, l.out, slope_);
  }
}

void Decoder::prepare(Work& w, const float* codes, std::int64_t steps, float* out, const std::string& source) const {
  if (steps < 1) fail(source, "codes", "needs at least one code");
  if (codes == nullptr || out == nullptr) fail(source, "codes", "no data");
  w.codes = codes;
  w.out = out;
  w.steps = steps;
  // One taps buffer serves both layers (the first's is gathered before the second's is made).
  // The buffers only grow: every value a stage reads was written by the one before it, so a Work
  // used again keeps its pages (fresh ones cost a page fault and a zeroing each: at 196 frames,
  // 1.2 MB a sample, about as long as the sample's products).
  auto at_least = [](std::vector<float>& v, std::int64_t n) {
    if (v.size() < static_cast<std::size_t>(n)) v.resize(static_cast<std::size_t>(n));
  };
  at_least(w.taps, std::max(steps * l1_.taps.rows, steps * kStride * l2_.taps.rows));
  at_least(w.hidden, steps * kStride * hidden_);
  at_least(w.pose, steps * kFramesPerCode * pose_);
}

std::int64_t Decoder::chunks(int stage) const {
  const std::int64_t rows = stage == 0 ? l1_.taps.rows : stage == 1 ? l2_.taps.rows : linear_.rows;
  return (rows + kRowBlock - 1) / kRowBlock;
}

void Decoder::run_chunk(int stage, std::int64_t chunk, Work& w) const {
  const gemm::PanelWeights& weights = stage == 0 ? l1_.taps : stage == 1 ? l2_.taps : linear_;
  const std::int64_t rows = stage == 0 ? w.steps : stage == 1 ? w.steps * kStride : w.steps * kFramesPerCode;
  float* y = stage == 2 ? w.out : w.taps.data();
  const std::int64_t r0 = chunk * kRowBlock, r1 = std::min(weights.rows, r0 + kRowBlock);
  gemm::Job job;
  job.weights = &weights;
  job.row_begin = r0;
  job.row_end = r1;
  job.x = stage == 0 ? w.codes : stage == 1 ? w.hidden.data() : w.pose.data();
  job.x_stride = weights.cols;
  job.count = rows;
  job.y = y;
  job.y_stride = weights.rows;
  job.run();
  if (stage != 2) return;
  for (std::int64_t t = 0; t < rows; ++t)
    for (std::int64_t r = r0; r < r1; ++r) y[t * weights.rows + r] += linear_.bias[static_cast<std::size_t>(r)];
}

void Decoder::gather(int stage, Work& w) const {
  if (stage == 0)
    gather_taps(l1_, w.taps.data(), w.steps, w.hidden.data());
  else
    gather_taps(l2_, w.taps.data(), w.steps * kStride, w.pose.data());
}

void Decoder::run(Work& w) const {
  for (int stage = 0; stage < kStages; ++stage) {
    for (std::int64_t c = 0; c < chunks(stage); ++c) run_chunk(stage, c, w);
    if (stage + 1 < kStages) gather(stage, w);
  }
}

void Decoder::run(const float* codes, std::int64_t steps, float* out, const std::string& source) const {
  Work w;
  prepare(w, codes, steps, out, source);
  run(w);
}

}  // namespace t2m::snippet
