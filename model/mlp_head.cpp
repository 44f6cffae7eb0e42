#include "model/mlp_head.h"

#include <cmath>

#include "model/leaky_relu.h"
#include "model/linear_rows.h"
#include "skeleton/error.h"

namespace t2m::mlphead {
void Params::validate(const std::string& source, std::int64_t input) const {
  if (blocks.empty()) fail(source, "blocks", "the MLP needs at least one block");
  std::int64_t width = input;
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    const std::string name = "blocks[" + std::to_string(i) + "]";
    blocks[i].linear.validate(source, name);
    if (blocks[i].linear.in != width)
      fail(source, name, "takes " + std::to_string(blocks[i].linear.in) + " values, the layer before gives " +
                             std::to_string(width));
    if (blocks[i].norm_weight == nullptr || blocks[i].norm_bias == nullptr) fail(source, name + ".norm", "no data");
    width = blocks[i].linear.out;
  }
  output.validate(source, "output");
  if (output.in != width)
    fail(source, "output", "takes " + std::to_string(output.in) + " values, the last block gives " + std::to_string(width));
  if (!std::isfinite(slope)) fail(source, "slope", "not a finite number");
  if (!(norm_eps > 0.0f) || !std::isfinite(norm_eps)) fail(source, "norm_eps", "must be a positive number");
}

Head::Head(const Params& params, std::int64_t input, const std::string& source)
    : slope_(params.slope), eps_(params.norm_eps), input_(input) {
  params.validate(source, input);
  for (std::size_t i = 0; i < params.blocks.size(); ++i) {
    const BlockParams& b = params.blocks[i];
    Block k;
    k.linear = gemv::pack(b.linear.weight, b.linear.bias, b.linear.out, b.linear.in, gemv::WeightType::kF32,
                          source + " blocks[" + std::to_string(i) + "]");
    k.norm_weight.assign(b.norm_weight, b.norm_weight + b.linear.out);
    k.norm_bias.assign(b.norm_bias, b.norm_bias + b.linear.out);
    blocks_.push_back(std::move(k));
  }
  output_ = gemv::pack(params.output.weight, params.output.bias, params.output.out, params.output.in,
                       gemv::WeightType::kF32, source + " output");
}

void Head::run(const float* x_in, float* out) const {
  std::vector<float> x(x_in, x_in + input_), y;
  for (const Block& b : blocks_) {
    y.assign(static_cast<std::size_t>(b.linear.rows), 0.0f);
    gemv::linear_rows(b.linear, x.data(), 1, y.data());
    // LayerNorm over the block's outputs: the mean, the biased variance, in double.
    double mean = 0.0, var = 0.0;
    for (float v : y) mean += v;
    mean /= static_cast<double>(y.size());
    for (float v : y) var += (v - mean) * (v - mean);
    var /= static_cast<double>(y.size());
    const double inv = 1.0 / std::sqrt(var + static_cast<double>(eps_));
    for (std::size_t i = 0; i < y.size(); ++i)
      y[i] = static_cast<float>((y[i] - mean) * inv) * b.norm_weight[i] + b.norm_bias[i];
    leaky_relu(y.data(), static_cast<std::int64_t>(y.size()), slope_);
    x.swap(y);
  }
  gemv::linear_rows(output_, x.data(), 1, out);
}

}  // namespace t2m::mlphead
