// The MLP heads of the T2M networks, torch-free: blocks of Linear + LayerNorm + LeakyReLU, then a
// Linear. text2length's estimator ends in three blocks (512 -> 256 -> 128) and a Linear to the
// length classes; the evaluator's text and motion encoders (TextEncoderBiGRUCo,
// MotionEncoderBiGRUCo's output_net) in one block and a Linear to the co-embedding. One input at a
// time, through the runtime's products (model/batched_gemv.h); LayerNorm's mean and variance in
// double. Weights are packed when the head is built: a snapshot. Tested through the networks that
// use it (tests/length_estimator_test.cpp, tests/matching_encoders_test.cpp, within 1e-5 of torch).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/batched_gemv.h"
#include "model/text_gru_encoder.h"  // textenc::LinearParams

namespace t2m::mlphead {

// One Linear + LayerNorm + LeakyReLU block.
struct BlockParams {
  textenc::LinearParams linear;
  const float* norm_weight = nullptr;  // (linear.out)
  const float* norm_bias = nullptr;    // (linear.out)
};

struct Params {
  std::vector<BlockParams> blocks;
  textenc::LinearParams output;
  float slope = 0.2f;      // LeakyReLU
  float norm_eps = 1e-5f;  // LayerNorm's epsilon (torch's default, the official one)
  // Throws t2m::Error naming `source` and the field at fault ("blocks[i]", "blocks[i].norm",
  // "output", "slope", "norm_eps"): no block, null data, sizes below 1, sizes that do not chain
  // (the first block takes `input` values).
  void validate(const std::string& source, std::int64_t input) const;
};

class Head {
 public:
  // Validates (Params::validate) and packs the weights.
  Head(const Params& params, std::int64_t input, const std::string& source);
  std::int64_t input() const { return input_; }
  std::int64_t outputs() const { return output_.rows; }
  // x: input() floats -> y: outputs() floats. On the calling thread.
  void run(const float* x, float* y) const;

 private:
  struct Block {
    gemv::PackedWeights linear;
    std::vector<float> norm_weight, norm_bias;
  };
  std::vector<Block> blocks_;
  gemv::PackedWeights output_;
  float slope_ = 0.2f, eps_ = 1e-5f;
  std::int64_t input_ = 0;
};

}  // namespace t2m::mlphead
