#include "model/snippet_decoder.h"

#include <algorithm>
#include <cmath>

#include "model/linear_rows.h"
#include "skeleton/error.h"

namespace t2m::snippet {
namespace {

constexpr int kTaps = 4;            // kernel size of both transposed convolutions
constexpr std::int64_t kStride = 2;
constexpr std::int64_t kPadding = 1;
// y (steps, rows) = x (steps, cols) W^T (+ b), W (rows, cols) row-major: one single-threaded
// OpenBLAS GEMM (the caller holds BLAS to one thread; the runtime's threads share out the samples).
// Every row of y is summed the same way whatever `steps` is, so a sample's numbers are its own.
void products(const gemv::PackedWeights& w, const float* x, std::int64_t steps, float* y, const float* bias) {
  gemv::gemm_rows(w, x, steps, y);
  if (bias == nullptr) return;
  for (std::int64_t t = 0; t < steps; ++t)
    for (std::int64_t r = 0; r < w.rows; ++r) y[t * w.rows + r] += bias[r];
}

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
  l.taps = gemv::pack(rows.data(), nullptr, p.out * kTaps, p.in, gemv::WeightType::kF32, source);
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
  linear_ = gemv::pack(params.linear_weight, params.linear_bias, pose_, pose_, gemv::WeightType::kF32, source + " linear");
  slope_ = params.slope;
}

void Decoder::deconv(const Layer& l, const float* x, std::int64_t steps, float* y, std::vector<float>& taps) const {
  const std::int64_t rows = l.out * kTaps;
  taps.resize(static_cast<std::size_t>(steps * rows));
  products(l.taps, x, steps, taps.data(), nullptr);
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
      const float* tk = taps.data() + t * rows + k * l.out;
      for (std::int64_t o = 0; o < l.out; ++o) yj[o] += tk[o];
    }
    for (std::int64_t o = 0; o < l.out; ++o) yj[o] = yj[o] >= 0.0f ? yj[o] : yj[o] * slope_;
  }
}

void Decoder::run(const float* codes, std::int64_t steps, float* out, const std::string& source) const {
  if (steps < 1) fail(source, "codes", "needs at least one code");
  if (codes == nullptr || out == nullptr) fail(source, "codes", "no data");
  std::vector<float> taps, hidden(static_cast<std::size_t>(steps * kStride * hidden_)),
      pose(static_cast<std::size_t>(steps * kFramesPerCode * pose_));
  deconv(l1_, codes, steps, hidden.data(), taps);
  deconv(l2_, hidden.data(), steps * kStride, pose.data(), taps);
  products(linear_, pose.data(), steps * kFramesPerCode, out, linear_.bias.data());
}

}  // namespace t2m::snippet
