// The snippet decoder of text2motion (the official MovementConvDecoder: ConvTranspose1d(latent ->
// hidden, kernel 4, stride 2, padding 1), LeakyReLU(0.2), ConvTranspose1d(hidden -> pose, 4, 2, 1),
// LeakyReLU(0.2), Linear(pose -> pose), square), torch-free: it turns T snippet codes into 4 T
// frames of pose features.
//
// A transposed convolution with stride 2 and padding 1 is one matrix product of the T inputs with
// the weights laid out as (4 taps x out channels) rows of `in` columns, whose T x 4 results are
// added into the output frames 2t - 1 + tap. The products are the runtime's panel GEMM
// (model/panel_gemm.h: 49-196 rows a sample, where each weight serves many rows, unlike the step
// loop's batches of 1-8, model/batched_gemv.h), every output one sum in the order of k; every
// output frame then sums its two contributions in the order of t, adds the bias and applies the
// slope. So a sample's numbers depend on its own codes only (not on a batch, the threads, the
// T2M_ISA path or the machine).
//
// Weights are copied (packed) when the decoder is built: a snapshot, to be built again after the
// weights change. The torch module (model/nets.h MovementConvDecoder) is the reference it is tested
// against (tests/snippet_decoder_test.cpp, within 1e-5).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/panel_gemm.h"  // PanelWeights

namespace t2m::snippet {

// One transposed convolution's parameters as torch stores them: weight (in, out, 4), bias (out).
struct ConvTransposeParams {
  const float* weight = nullptr;
  const float* bias = nullptr;
  std::int64_t in = 0, out = 0;
};

// The decoder's parameters, borrowed (e.g. the module's own tensors, or a mapped bundle).
struct DecoderParams {
  ConvTransposeParams deconv1, deconv2;
  const float* linear_weight = nullptr;  // (pose, pose), torch's (out, in)
  const float* linear_bias = nullptr;    // (pose)
  float slope = 0.2f;                    // LeakyReLU's negative slope

  // Throws t2m::Error naming `source` and the field at fault: null data, sizes below 1, the second
  // layer's input not the first's output, a slope that is not finite. (The linear layer is
  // pose x pose, as in every T2M model.)
  void validate(const std::string& source) const;
};

class Decoder {
 public:
  // Validates (DecoderParams::validate) and packs the weights.
  Decoder(const DecoderParams& params, const std::string& source);

  std::int64_t latent() const { return latent_; }
  std::int64_t pose() const { return pose_; }
  static constexpr int kFramesPerCode = 4;

  // codes: `steps` rows of latent() floats; out: 4 * steps rows of pose() floats. Runs on the
  // calling thread. steps < 1 or null pointers: t2m::Error naming `source`.
  void run(const float* codes, std::int64_t steps, float* out, const std::string& source) const;

  // The same decoding in stages whose chunks a pool can share out, so that one sample's decoding
  // takes more than one thread: stage 0 the first layer's products, 1 the second's, 2 the linear
  // layer's, each cut into blocks of kRowBlock weight rows (a fixed cut: a sample's numbers do not
  // depend on which or how many threads run the chunks; they are run()'s, which runs the same
  // stages in order). After stages 0 and 1, gather() adds each output frame's taps (one call a
  // sample, after all chunks of the stage). A Work is one sample's buffers.
  static constexpr int kStages = 3;
  static constexpr std::int64_t kRowBlock = 128;
  struct Work {
    const float* codes = nullptr;
    float* out = nullptr;
    std::int64_t steps = 0;
    std::vector<float> taps, hidden, pose;
  };
  // Checks the inputs as run() does and sizes the buffers, growing them only: a Work kept and
  // used again (for any steps, by any Decoder) allocates and zeroes no new pages once grown.
  void prepare(Work& w, const float* codes, std::int64_t steps, float* out, const std::string& source) const;
  std::int64_t chunks(int stage) const;  // row blocks of the stage
  void run_chunk(int stage, std::int64_t chunk, Work& w) const;
  void gather(int stage, Work& w) const;  // stage 0 or 1
  void run(Work& w) const;                // every stage of a prepared Work, in order (what run() does)

 private:
  struct Layer {
    gemm::PanelWeights taps;  // (4 * out, in): row k * out + o is the tap k of output channel o
    std::vector<float> bias;
    std::int64_t in = 0, out = 0;
  };
  static Layer pack_layer(const ConvTransposeParams& p, const std::string& source);
  // taps: steps rows of 4 * out floats (the products) -> y: 2 * steps rows of out floats (bias and
  // slope applied).
  void gather_taps(const Layer& l, const float* taps, std::int64_t steps, float* y) const;

  Layer l1_, l2_;
  gemm::PanelWeights linear_;  // (pose, pose) with its bias
  float slope_ = 0.2f;
  std::int64_t latent_ = 0, hidden_ = 0, pose_ = 0;
};

}  // namespace t2m::snippet
