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

}  // namespace t2m::gemv
