// A bidirectional GRU over one sequence, torch-free, on the runtime's batched products
// (model/batched_gemv.h): the recurrent core of every T2M text encoder (the generator's, the
// length estimator's, the evaluator's) and of the evaluator's motion encoder. torch's GRU equations
// (gates in the order r, z, n):
//   r = sigmoid(W_ir x + b_ir + W_hr h + b_hr)      z = sigmoid(W_iz x + b_iz + W_hz h + b_hz)
//   n = tanh(W_in x + b_in + r * (W_hn h + b_hn))   h' = (1 - z) * n + z * h
// The forward direction runs t = 0 .. steps-1 from its initial state, the backward one
// t = steps-1 .. 0 from its own: what torch computes for a packed sequence of that length.
// The input products of all steps are made first, 8 steps a product (each weight row read once for
// 8 of them); the recurrent ones one step at a time. A sequence's numbers depend on its own inputs
// only (no batch), the same on every kernel path.
//
// Weights are copied (packed) when the GRU is built: a snapshot. The torch module is the reference
// it is tested against (tests/bigru_test.cpp, within 1e-5).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/batched_gemv.h"

namespace t2m::bigru {

// One direction's parameters as torch stores them (weight_ih_l0, weight_hh_l0, bias_ih_l0,
// bias_hh_l0, and their _reverse twins), plus its initial state.
struct DirectionParams {
  const float* w_ih = nullptr;  // (3 hidden, input), rows r, z, n
  const float* w_hh = nullptr;  // (3 hidden, hidden)
  const float* b_ih = nullptr;  // (3 hidden)
  const float* b_hh = nullptr;  // (3 hidden)
  const float* h0 = nullptr;    // (hidden): the initial state
};

struct Params {
  DirectionParams forward, backward;
  std::int64_t input = 0, hidden = 0;
  // Throws t2m::Error naming `source` and the field at fault: sizes below 1, null data.
  void validate(const std::string& source) const;
};

class BiGru {
 public:
  // Validates (Params::validate) and packs the weights; non-finite weights are an error too.
  BiGru(const Params& params, const std::string& source);

  std::int64_t input() const { return input_; }
  std::int64_t hidden() const { return hidden_; }

  // x: `steps` rows of input() floats. sequence (or null): steps rows of 2 hidden() floats, the
  // forward state after step t then the backward state at t (torch's output layout). last (or
  // null): 2 hidden() floats, the forward state after the last step, then the backward state after
  // its last step (t = 0): torch's h_n[0], h_n[1]. Runs on the calling thread. steps < 1 or a null x:
  // t2m::Error naming `source`.
  void run(const float* x, std::int64_t steps, float* sequence, float* last, const std::string& source) const;

  // Several sequences of their own lengths at once, each `last` as run() gives it, bit for bit:
  // each step's recurrent product reads W_hh once for all the sequences still running (the
  // evaluator's motion encoder: 49 steps of a 12 MB W_hh per direction and motion, read from memory
  // for each motion alone). Runs on the calling thread, or the two directions on two of the pool's
  // threads. No sequence, steps < 1 or a null x or last: t2m::Error naming `source` and the sequence.
  struct Sequence {
    const float* x = nullptr;  // steps rows of input() floats
    std::int64_t steps = 0;
    float* last = nullptr;  // 2 hidden() floats
  };
  void run_many(const Sequence* sequences, std::size_t count, const std::string& source) const;

 private:
  struct Direction {
    gemv::PackedWeights ih, hh;  // with their biases
    std::vector<float> h0;
  };
  static Direction pack_direction(const DirectionParams& p, std::int64_t input, std::int64_t hidden,
                                  const std::string& source);
  // Runs one direction over the steps (backward: from the last), its states into sequence's half at
  // `offset`, its final state into *final.
  void run_direction(const Direction& d, const float* x, std::int64_t steps, bool backward, float* sequence,
                     std::int64_t offset, float* final_state) const;
  // run_many's one direction over x (every sequence's steps, sequence b's from row first[b]): every
  // sequence's final state into its last + offset.
  void run_direction_many(const Direction& d, const Sequence* sequences, std::size_t count, const float* x,
                          const std::int64_t* first, bool backward, std::int64_t offset) const;

  Direction fwd_, bwd_;
  std::int64_t input_ = 0, hidden_ = 0;
};

}  // namespace t2m::bigru
