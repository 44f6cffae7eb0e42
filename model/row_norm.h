// The generator step's LayerNorm then LeakyReLU of one sample's row (then the positional row, the
// official emb(x) + pe[tta]), vectorised for each kernel path (gemv::Isa): torch-free.
//
// Torch's arithmetic: biased variance, eps inside the root, y = (x * rstd - mean * rstd) * gamma +
// beta, the sum and sum of squares in double in four lanes (column k into k % 4, then added
// pairwise). Every path gives the same bits: each lane of a vector rounds as the scalar code does
// and this unit is compiled without contraction into FMA (-ffp-contract=off). The portable build
// takes the four doubles in two SSE2 halves; AVX2 and AVX-512 in one vector, and the elementwise
// part 8 and 16 floats at a time (the norms were the step's largest serial part, between stages).
#pragma once

#include <cstdint>

#include "model/batched_gemv.h"

namespace t2m::rownorm {

struct Norm {
  const float* gamma = nullptr;  // n values
  const float* beta = nullptr;   // n values
  double eps = 1e-5;             // inside the root, > 0
  float slope = 0.2f;            // the LeakyReLU's negative slope, in (0, 1)
};

// y = leaky(LayerNorm(x)) (+ pe when given) over x's n values; y may not overlap x. n < 1, null
// data, eps <= 0 or a slope outside (0, 1): t2m::Error.
void norm_leaky(const float* x, std::int64_t n, const Norm& norm, const float* pe, float* y);
// The same on a given path; one the CPU lacks (gemv::supports): t2m::Error naming "isa".
void norm_leaky(gemv::Isa isa, const float* x, std::int64_t n, const Norm& norm, const float* pe, float* y);

}  // namespace t2m::rownorm
