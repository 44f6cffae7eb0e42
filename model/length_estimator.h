// text2length's estimator (the official MotionLenEstimatorBiGRU), torch-free: the text encoder's
// front (model/text_gru_encoder.h) to the caption's sentence state, then the official MLP (model/mlp_head.h:
// three Linear + LayerNorm + LeakyReLU blocks, 512 -> 256 -> 128, and a Linear to the length classes).
// It gives the logits of one caption; the pipeline takes their softmax. Weights are packed when it
// is built: a snapshot. Tested against the torch module (tests/length_estimator_test.cpp, within 1e-5).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/mlp_head.h"
#include "model/text_gru_encoder.h"

namespace t2m::lengthest {

struct Params {
  textenc::Params front;
  mlphead::Params mlp;  // the official model has 3 blocks; the first takes the 2 x hidden sentence state
  // Throws t2m::Error naming `source` and the field at fault: the front's faults, the MLP's
  // (mlphead::Params::validate: "blocks[i]", "output", ...).
  void validate(const std::string& source) const;
};

class Estimator {
 public:
  Estimator(const Params& params, const std::string& source);
  std::int64_t classes() const { return head_.outputs(); }
  std::int64_t word_size() const { return front_.word_size(); }
  std::int64_t pos_size() const { return front_.pos_size(); }
  // The logits (classes() values) of one caption of `length` words (rows of word_size() and
  // pos_size() floats). On the calling thread; bad input: t2m::Error naming `source`.
  std::vector<float> logits(const float* words, const float* pos, std::int64_t length, const std::string& source) const;

 private:
  textenc::Encoder front_;
  mlphead::Head head_;
};

}  // namespace t2m::lengthest
