// y = W x + b for a run of rows of x, through the batched products (model/batched_gemv.h), 8 rows a
// product: each row's numbers are its own (the fixed-order sums), whatever the number of rows.
// What the runtime's text and motion encoders, MLP heads and the generator's prologue compute their
// linear layers with.
#pragma once

#include <cstdint>

#include "model/batched_gemv.h"

namespace t2m::gemv {

// x: `rows` rows of w.cols floats -> y: `rows` rows of w.rows floats. On the calling thread.
void linear_rows(const PackedWeights& w, const float* x, std::int64_t rows, float* y);

// y = x W^T (no bias) for `rows` rows of x, float32 weights: one OpenBLAS SGEMM, for the longer runs
// of the snippet encoder and decoder (49-196 rows a sample), where a GEMM's blocking pays. Call it
// with BLAS held to one thread (the runtime's threads share out the samples). Every row is summed
// the same way whatever `rows` is, and no T2M_ISA path changes it.
void gemm_rows(const PackedWeights& w, const float* x, std::int64_t rows, float* y);

// The same product for the weight rows [row_begin, row_end) only: y's columns row_begin..row_end-1
// of `rows` rows of y_stride floats. An output depends on x and its block's weights only, so a
// fixed cut into blocks gives the same numbers on any thread; they may differ from the whole
// product's in the last bit (OpenBLAS's kernels treat a block's edges differently).
void gemm_rows(const PackedWeights& w, std::int64_t row_begin, std::int64_t row_end, const float* x, std::int64_t rows,
               float* y, std::int64_t y_stride);

}  // namespace t2m::gemv
