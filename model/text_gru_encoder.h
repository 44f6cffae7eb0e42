// The front of every T2M text encoder (the generator's TextEncoderBiGRU, the length estimator's,
// the evaluator's TextEncoderBiGRUCo), torch-free: each word's vector plus a linear embedding of its
// part-of-speech one-hot (pos_emb), a linear layer to the GRU's width (input_emb), then the
// bidirectional GRU (model/bigru.h) from the learned initial state. One caption at a time, its own
// length: what torch computes for that row of a packed batch.
//
// The linear layers go through the runtime's batched products (model/batched_gemv.h), 8 words a
// product. Weights are packed when the encoder is built: a snapshot. Tested against the torch
// modules (tests/text_gru_encoder_test.cpp, within 1e-5).
#pragma once

#include <cstdint>
#include <string>

#include "model/batched_gemv.h"
#include "model/bigru.h"

namespace t2m::textenc {

// A linear layer as torch stores it: weight (out, in), bias (out).
struct LinearParams {
  const float* weight = nullptr;
  const float* bias = nullptr;
  std::int64_t out = 0, in = 0;
  // Throws t2m::Error naming `source` and `name` (".weight", ".bias" for null data) for sizes below
  // 1 or null data.
  void validate(const std::string& source, const std::string& name) const;
};

struct Params {
  LinearParams pos_emb;    // (word, pos)
  LinearParams input_emb;  // (hidden, word)
  bigru::Params gru;       // input = hidden
  // Throws t2m::Error naming `source` and the field at fault: null data, sizes below 1, sizes that
  // do not chain (pos_emb's output is the word size input_emb takes, input_emb's output the GRU's input).
  void validate(const std::string& source) const;
};

class Encoder {
 public:
  Encoder(const Params& params, const std::string& source);

  std::int64_t word_size() const { return word_; }
  std::int64_t pos_size() const { return pos_; }
  std::int64_t hidden() const { return gru_.hidden(); }

  // words: `length` rows of word_size() floats; pos: `length` rows of pos_size(). sequence (or null):
  // length rows of 2 hidden() floats, torch's GRU output (forward state after word t, backward state
  // at t); last (or null): 2 hidden() floats, torch's h_n[0], h_n[1]. On the calling thread.
  // length < 1 or null inputs: t2m::Error naming `source`.
  void run(const float* words, const float* pos, std::int64_t length, float* sequence, float* last,
           const std::string& source) const;

 private:
  gemv::PackedWeights pos_emb_, input_emb_;
  bigru::BiGru gru_;
  std::int64_t word_ = 0, pos_ = 0;
};

}  // namespace t2m::textenc
