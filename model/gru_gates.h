// The step loop's GRU update, vectorised for each kernel path (gemv::Isa): torch-free. at::gru_cell's
// arithmetic op for op on gates computed outside, but for exp and tanh: vmath's inline arithmetic
// (glibc's expf, three calls a unit, and tanhf through expm1f cost more than all the rest of a
// step's elementwise work, and stop the loop from vectorising).
//
// Every path gives the same bits: vmath's exp, sigmoid and tanh use +, -, *, / only, this unit is
// compiled without contraction into FMA (-ffp-contract=off), and each lane of a vector rounds as
// the scalar code does. The portable build vectorises for SSE2 (4 lanes); AVX2 takes 8, AVX-512 16
// (the gates were 6-8 % of generating 4 motions at the official sizes on 4 lanes).
#pragma once

#include <cstdint>

#include "model/batched_gemv.h"

namespace t2m::gru {

// One sample's units [begin, end) of a GRU cell of `hidden` units: gi = W_ih x + b_ih and
// gh = W_hh h + b_hh (3 * hidden each: reset, update, new), h the state before,
// h_next[j] = (h[j] - n) * z + n with r = sigmoid(gi_r + gh_r), z = sigmoid(gi_z + gh_z),
// n = tanh(gi_n + gh_n * r). h_next may be h. Units outside 0 <= begin <= end <= hidden, or null
// data: t2m::Error.
void update(const float* gi, const float* gh, std::int64_t hidden, std::int64_t begin, std::int64_t end,
            const float* h, float* h_next);
// The same on a given path; one the CPU lacks (gemv::supports): t2m::Error naming "isa".
void update(gemv::Isa isa, const float* gi, const float* gh, std::int64_t hidden, std::int64_t begin,
            std::int64_t end, const float* h, float* h_next);

}  // namespace t2m::gru
