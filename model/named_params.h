// The inference networks' parameters read by their official names (the state-dict names of the
// T2M modules, which a bundle's weights.safetensors keeps), torch-free: a bundle feeds the runtime
// straight from its mapped file, and the torch modules (the reference) feed it through the same
// names, so both build the runtime the same way.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <vector>

#include "model/length_estimator.h"
#include "model/snippet_decoder.h"
#include "model/snippet_encoder.h"
#include "model/text_gru_encoder.h"

namespace t2m::safetensors {
class File;
}

namespace t2m::params {

// A float32 tensor, row-major and contiguous, owned by its source.
struct FloatTensor {
  const float* data = nullptr;
  std::vector<std::int64_t> shape;
  std::int64_t numel() const;
};

// Tensors by name. `at` fails (t2m::Error naming the source and the tensor) for a missing name or
// a shape other than the one given.
class TensorSource {
 public:
  virtual ~TensorSource() = default;
  virtual const FloatTensor* find(const std::string& name) const = 0;
  virtual std::string source() const = 0;
  const float* at(const std::string& name, const std::vector<std::int64_t>& shape) const;
  const FloatTensor& get(const std::string& name) const;
};

// A safetensors file's tensors as float32: float32 views whose bytes are aligned are used in place,
// the others (float16, bfloat16, unaligned) decoded once, on first use. The file must outlive it.
class FileSource final : public TensorSource {
 public:
  explicit FileSource(const safetensors::File& file) : file_(file) {}
  const FloatTensor* find(const std::string& name) const override;
  std::string source() const override;

 private:
  const safetensors::File& file_;
  mutable std::map<std::string, FloatTensor> seen_;
  mutable std::deque<std::vector<float>> decoded_;
};

// Tensors handed over by the caller (a torch module's state, kept alive by it).
class MapSource final : public TensorSource {
 public:
  explicit MapSource(std::string source) : source_(std::move(source)) {}
  void add(const std::string& name, FloatTensor t) { tensors_[name] = std::move(t); }
  const FloatTensor* find(const std::string& name) const override;
  std::string source() const override { return source_; }

 private:
  std::string source_;
  std::map<std::string, FloatTensor> tensors_;
};

// Linear `prefix` (weight (out, in), bias (out)).
textenc::LinearParams linear(const TensorSource& s, const std::string& prefix, std::int64_t out, std::int64_t in);
// The text front of text_enc / estimator / text_encoder: pos_emb, input_emb, the bidirectional GRU
// and its two initial states (`prefix`.hidden).
textenc::Params text_front(const TensorSource& s, const std::string& prefix, std::int64_t word, std::int64_t pos,
                           std::int64_t hidden);
// The length estimator (estimator.*): the text front, then 3 blocks of Linear, LayerNorm, LeakyReLU
// and the output Linear (estimator.output.0 .. .9).
lengthest::Params estimator(const TensorSource& s, std::int64_t word, std::int64_t pos, std::int64_t hidden,
                            std::int64_t classes);
// MovementConvEncoder `prefix` (main.0, main.3 Conv1d of kernel 4, out_net).
snippet::EncoderParams movement_encoder(const TensorSource& s, const std::string& prefix, std::int64_t input,
                                        std::int64_t hidden, std::int64_t latent);
// MovementConvDecoder `prefix` (main.0, main.2 ConvTranspose1d of kernel 4, out_net).
snippet::DecoderParams movement_decoder(const TensorSource& s, const std::string& prefix, std::int64_t latent,
                                        std::int64_t hidden, std::int64_t pose);

}  // namespace t2m::params
