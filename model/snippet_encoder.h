// The snippet encoder of text2motion's autoencoder (the official MovementConvEncoder: Conv1d(pose
// -> hidden, kernel 4, stride 2, padding 1), LeakyReLU(0.2), Conv1d(hidden -> latent, 4, 2, 1),
// LeakyReLU(0.2), Linear(latent -> latent); its dropouts do nothing at inference), torch-free: it
// turns frames of pose features into one code per 4 frames. The evaluator's motion encoder reads a
// motion through it (model/matching_encoders.h).
//
// A convolution with stride 2 and padding 1 is one matrix product: output j takes the input rows
// 2j - 1 .. 2j + 2 side by side (4 taps x `in` columns, zero outside the motion) times the weights
// laid out as (out, 4 taps x in). The products are the runtime's panel GEMM, as in the decoder
// (model/snippet_decoder.h, model/panel_gemm.h): a motion's numbers depend on its own frames only
// (not on a batch, the threads, the T2M_ISA path or the machine).
//
// The official evaluation pads every motion with zero frames to 196 before encoding, so its last
// codes see the padding: the encoder is told the padded length and computes what torch computes
// for the padded motion, for the codes asked for only.
//
// Weights are copied (packed) when the encoder is built: a snapshot. The torch module
// (model/nets.h MovementConvEncoder) is the reference it is tested against
// (tests/snippet_encoder_test.cpp, within 1e-5).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/panel_gemm.h"       // PanelWeights
#include "model/text_gru_encoder.h"  // textenc::LinearParams

namespace t2m::snippet {

// One convolution's parameters as torch stores them: weight (out, in, 4), bias (out).
struct ConvParams {
  const float* weight = nullptr;
  const float* bias = nullptr;
  std::int64_t in = 0, out = 0;
};

struct EncoderParams {
  ConvParams conv1, conv2;
  textenc::LinearParams linear;  // (latent, latent)
  float slope = 0.2f;            // LeakyReLU's negative slope
  // Throws t2m::Error naming `source` and the field at fault: null data, sizes below 1, layers
  // that do not chain (conv2 takes conv1's output, linear takes and gives conv2's), a slope that
  // is not finite.
  void validate(const std::string& source) const;
};

class Encoder {
 public:
  // Validates (EncoderParams::validate) and packs the weights.
  Encoder(const EncoderParams& params, const std::string& source);
  std::int64_t input() const { return input_; }
  std::int64_t latent() const { return latent_; }
  static constexpr int kFramesPerCode = 4;

  // frames: `frames` rows of at least input() floats, `stride` floats apart (the first input() of
  // each row are read: the evaluator passes 263-d features and encodes their first 259). The motion
  // is taken as padded with zero frames to `padded` frames (>= frames). out: `codes` rows of
  // latent() floats, the first codes of the padded motion (codes <= (padded / 2) / 2, the codes
  // torch gives). On the calling thread. Bad sizes or null pointers: t2m::Error naming `source`.
  void run(const float* frames_in, std::int64_t frames, std::int64_t stride, std::int64_t padded,
           std::int64_t codes, float* out, const std::string& source) const;

 private:
  struct Layer {
    gemm::PanelWeights taps;  // (out, 4 * in): column k * in + c is tap k of input channel c
    std::vector<float> bias;
    std::int64_t in = 0, out = 0;
  };
  static Layer pack_layer(const ConvParams& p, const std::string& source);
  Layer l1_, l2_;
  gemm::PanelWeights linear_;  // (latent, latent) with its bias
  float slope_ = 0.2f;
  std::int64_t input_ = 0, latent_ = 0;
};

}  // namespace t2m::snippet
