#include "model/snippet_encoder.h"

#include <algorithm>
#include <cmath>

#include "model/leaky_relu.h"
#include "model/panel_gemm.h"
#include "skeleton/error.h"

namespace t2m::snippet {
namespace {

constexpr int kTaps = 4;  // kernel size of both convolutions
constexpr std::int64_t kStride = 2;
constexpr std::int64_t kPadding = 1;

void check_conv(const ConvParams& p, const std::string& source, const std::string& name) {
  if (p.in < 1 || p.out < 1) fail(source, name, "needs at least one input and one output channel");
  if (p.weight == nullptr) fail(source, name + ".weight", "no data");
  if (p.bias == nullptr) fail(source, name + ".bias", "no data");
}

// Output j of a convolution over `rows_in` rows (zero beyond them): the rows 2j - 1 + k side by
// side, `in` columns each, read from x with `stride` floats between rows.
void gather(const float* x, std::int64_t rows_in, std::int64_t stride, std::int64_t in, std::int64_t outputs,
            std::vector<float>& cols) {
  cols.assign(static_cast<std::size_t>(outputs * kTaps * in), 0.0f);
  for (std::int64_t j = 0; j < outputs; ++j)
    for (int k = 0; k < kTaps; ++k) {
      const std::int64_t f = kStride * j - kPadding + k;
      if (f < 0 || f >= rows_in) continue;
      std::copy(x + f * stride, x + f * stride + in, cols.begin() + static_cast<std::ptrdiff_t>((j * kTaps + k) * in));
    }
}

}  // namespace

void EncoderParams::validate(const std::string& source) const {
  check_conv(conv1, source, "conv1");
  check_conv(conv2, source, "conv2");
  if (conv2.in != conv1.out)
    fail(source, "conv2", "takes " + std::to_string(conv2.in) + " channels, conv1 gives " + std::to_string(conv1.out));
  linear.validate(source, "linear");
  if (linear.in != conv2.out || linear.out != conv2.out)
    fail(source, "linear", "is " + std::to_string(linear.out) + " x " + std::to_string(linear.in) + ", conv2 gives " +
                               std::to_string(conv2.out) + " channels");
  if (!std::isfinite(slope)) fail(source, "slope", "not a finite number");
}

Encoder::Layer Encoder::pack_layer(const ConvParams& p, const std::string& source) {
  Layer l;
  l.in = p.in;
  l.out = p.out;
  // torch's (out, in, tap) to rows of (tap, in): the layout gather() puts the inputs in.
  std::vector<float> rows(static_cast<std::size_t>(p.out * kTaps * p.in));
  for (std::int64_t o = 0; o < p.out; ++o)
    for (std::int64_t c = 0; c < p.in; ++c)
      for (int k = 0; k < kTaps; ++k)
        rows[static_cast<std::size_t>((o * kTaps + k) * p.in + c)] = p.weight[(o * p.in + c) * kTaps + k];
  l.taps = gemm::pack(rows.data(), nullptr, p.out, kTaps * p.in, source);
  l.bias.assign(p.bias, p.bias + p.out);
  return l;
}

Encoder::Encoder(const EncoderParams& params, const std::string& source) {
  params.validate(source);
  l1_ = pack_layer(params.conv1, source + " conv1");
  l2_ = pack_layer(params.conv2, source + " conv2");
  linear_ = gemm::pack(params.linear.weight, params.linear.bias, params.linear.out, params.linear.in, source + " linear");
  slope_ = params.slope;
  input_ = params.conv1.in;
  latent_ = params.conv2.out;
}

void Encoder::run(const float* frames_in, std::int64_t frames, std::int64_t stride, std::int64_t padded,
                  std::int64_t codes, float* out, const std::string& source) const {
  if (frames_in == nullptr || out == nullptr) fail(source, "frames", "no data");
  if (frames < 0 || stride < input_)
    fail(source, "frames", std::to_string(frames) + " rows " + std::to_string(stride) + " floats apart: rows of " +
                               std::to_string(input_) + " features expected");
  if (padded < frames) fail(source, "padded", "shorter than the motion (" + std::to_string(frames) + " frames)");
  // torch's output lengths: floor((L + 2 - 4) / 2) + 1 = floor(L / 2) for each layer.
  const std::int64_t half = padded / kStride, quarter = half / kStride;
  if (codes < 1 || codes > quarter)
    fail(source, "codes", std::to_string(codes) + " asked, a motion padded to " + std::to_string(padded) +
                              " frames gives 1.." + std::to_string(quarter));
  auto activate = [this](const Layer& l, std::int64_t rows, float* y) {
    const float* bias = l.bias.data();
    for (std::int64_t r = 0; r < rows; ++r) {
      float* yr = y + r * l.out;
      for (std::int64_t o = 0; o < l.out; ++o) yr[o] += bias[o];
      leaky_relu(yr, l.out, slope_);
    }
  };
  // Code i reads the first layer's outputs 2i - 1 .. 2i + 2: those below `half` are the layer's,
  // the rest (and -1) its padding.
  const std::int64_t hidden_rows = std::min(kStride * codes + 1, half);
  std::vector<float> cols, hidden(static_cast<std::size_t>(hidden_rows * l1_.out)),
      latent(static_cast<std::size_t>(codes * l2_.out));
  gather(frames_in, frames, stride, l1_.in, hidden_rows, cols);
  gemm::multiply(l1_.taps, cols.data(), hidden_rows, hidden.data());
  activate(l1_, hidden_rows, hidden.data());
  gather(hidden.data(), hidden_rows, l1_.out, l2_.in, codes, cols);
  gemm::multiply(l2_.taps, cols.data(), codes, latent.data());
  activate(l2_, codes, latent.data());
  gemm::multiply(linear_, latent.data(), codes, out);
  for (std::int64_t i = 0; i < codes; ++i)
    for (std::int64_t o = 0; o < latent_; ++o) out[i * latent_ + o] += linear_.bias[static_cast<std::size_t>(o)];
}

}  // namespace t2m::snippet
