// text2length's estimator (the official MotionLenEstimatorBiGRU), torch-free: the text encoder's
// front (model/text_gru_encoder.h) to the caption's sentence state, then the official MLP (three
// Linear + LayerNorm + LeakyReLU blocks, 512 -> 256 -> 128, and a Linear to the length classes).
// It gives the logits of one caption; the pipeline takes their softmax. Weights are packed when it
// is built: a snapshot. Tested against the torch module (tests/length_estimator_test.cpp, within 1e-5).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/batched_gemv.h"
#include "model/text_gru_encoder.h"

namespace t2m::lengthest {

// One Linear + LayerNorm + LeakyReLU block of the MLP.
struct BlockParams {
  textenc::LinearParams linear;
  const float* norm_weight = nullptr;  // (linear.out)
  const float* norm_bias = nullptr;    // (linear.out)
};

struct Params {
  textenc::Params front;
  std::vector<BlockParams> blocks;  // the official model has 3
  textenc::LinearParams output;     // to the length classes
  float slope = 0.2f;               // LeakyReLU
  float norm_eps = 1e-5f;           // LayerNorm's epsilon (torch's default, the official one)
  // Throws t2m::Error naming `source` and the field at fault: the front's faults, no block, null
  // data, sizes that do not chain (the first block takes the 2 x hidden sentence state).
  void validate(const std::string& source) const;
};

class Estimator {
 public:
  Estimator(const Params& params, const std::string& source);

  std::int64_t classes() const { return output_.rows; }
  std::int64_t word_size() const { return front_.word_size(); }
  std::int64_t pos_size() const { return front_.pos_size(); }

  // The logits (classes() values) of one caption of `length` words (rows of word_size() and
  // pos_size() floats). On the calling thread; bad input: t2m::Error naming `source`.
  std::vector<float> logits(const float* words, const float* pos, std::int64_t length, const std::string& source) const;

 private:
  struct Block {
    gemv::PackedWeights linear;
    std::vector<float> norm_weight, norm_bias;
  };
  textenc::Encoder front_;
  std::vector<Block> blocks_;
  gemv::PackedWeights output_;
  float slope_ = 0.2f, eps_ = 1e-5f;
};

}  // namespace t2m::lengthest
