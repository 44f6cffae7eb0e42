// The evaluator's two encoders, torch-free: the text-motion matching model that R-precision, FID,
// MM-Dist, Diversity and MultiModality are measured with (the official TextEncoderBiGRUCo and
// MovementConvEncoder + MotionEncoderBiGRUCo).
//   text:   pos_emb + input_emb + BiGRU over the words (model/text_gru_encoder.h), then output_net
//           (one Linear + LayerNorm + LeakyReLU block and a Linear, model/mlp_head.h) of the
//           sentence state;
//   motion: the snippet encoder over the features without the 4 foot contacts (model/snippet_encoder.h,
//           the motion padded to 196 frames as the official batches are), input_emb, a BiGRU over
//           frames / 4 codes (model/bigru.h), then output_net.
// One caption or motion at a time, its own length: what torch computes for that row of a packed
// batch, so an embedding does not depend on the batch it came in or on the threads (t2m eval shares
// its rows over the runtime's pool). Weights are packed when an encoder is built: a snapshot.
// Tested against the torch modules (tests/matching_encoders_test.cpp, within 1e-5).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/bigru.h"
#include "model/mlp_head.h"
#include "model/snippet_encoder.h"
#include "model/text_gru_encoder.h"

namespace t2m::matching {

struct TextParams {
  textenc::Params front;
  mlphead::Params head;  // takes the 2 x hidden sentence state
  // Throws t2m::Error naming `source` and the field at fault (the front's, the head's).
  void validate(const std::string& source) const;
};

class TextEncoder {
 public:
  TextEncoder(const TextParams& params, const std::string& source);
  std::int64_t word_size() const { return front_.word_size(); }
  std::int64_t pos_size() const { return front_.pos_size(); }
  std::int64_t outputs() const { return head_.outputs(); }
  // words, pos: `length` rows of word_size() and pos_size() floats -> out: outputs() floats.
  // On the calling thread; bad input: t2m::Error naming `source`.
  void run(const float* words, const float* pos, std::int64_t length, float* out, const std::string& source) const;

 private:
  textenc::Encoder front_;
  mlphead::Head head_;
};

struct MotionParams {
  snippet::EncoderParams movement;
  textenc::LinearParams input_emb;  // (hidden, latent)
  bigru::Params gru;                // input = hidden
  mlphead::Params head;             // takes 2 x the GRU's hidden
  // Throws t2m::Error naming `source` and the field at fault: the parts' own faults, sizes that do
  // not chain (input_emb takes the movement encoder's codes, the GRU input_emb's output).
  void validate(const std::string& source) const;
};

class MotionEncoder {
 public:
  MotionEncoder(const MotionParams& params, const std::string& source);
  std::int64_t input() const { return movement_.input(); }  // the features read of each frame (259)
  std::int64_t outputs() const { return head_.outputs(); }
  static constexpr int kFramesPerCode = snippet::Encoder::kFramesPerCode;
  // features: `frames` rows `stride` floats apart (normalised; the first input() of each are read),
  // taken as padded with zero frames to `padded` (the official 196) -> out: outputs() floats. The
  // GRU reads frames / 4 codes (at least 1). On the calling thread; bad input: t2m::Error naming
  // `source`.
  void run(const float* features, std::int64_t frames, std::int64_t stride, std::int64_t padded, float* out,
           const std::string& source) const;

  // Several motions at once, each out as run() gives it, bit for bit: their GRUs share each step's
  // read of W_hh (bigru::BiGru::run_many). Bad input: t2m::Error naming `source` and the motion.
  struct Motion {
    const float* features = nullptr;  // frames rows `stride` floats apart
    std::int64_t frames = 0;
    float* out = nullptr;  // outputs() floats
  };
  void run_many(const Motion* motions, std::size_t count, std::int64_t stride, std::int64_t padded,
                const std::string& source) const;

 private:
  // One motion's GRU inputs (frames / 4 rows): the movement encoder, then input_emb. Checks the
  // motion (out, frames) as run() promises.
  std::vector<float> gru_inputs(const float* features, std::int64_t frames, std::int64_t stride, std::int64_t padded,
                                const float* out, const std::string& source) const;

  snippet::Encoder movement_;
  gemv::PackedWeights input_emb_;
  bigru::BiGru gru_;
  mlphead::Head head_;
};

}  // namespace t2m::matching
