// y = W x + b for a run of rows of x, through the batched products (model/batched_gemv.h), 8 rows a
// product: each row's numbers are its own (the fixed-order sums), whatever the number of rows.
// What the runtime's text and motion encoders, MLP heads and the generator's prologue compute their
// linear layers with.
#pragma once

#include <cstdint>

#include "model/batched_gemv.h"

namespace t2m::gemv {

// x: `rows` rows of w.cols floats -> y: `rows` rows of w.rows floats. A layer of 2^18 weights or
// more (1 MB in float32: the generator's initial states and word keys, read once from memory) is
// cut into blocks of 128 weight rows shared over the runtime's pool (model/runtime/thread_pool.h;
// inside a chunk of it, all on the calling thread); a smaller one runs on the calling thread.
void linear_rows(const PackedWeights& w, const float* x, std::int64_t rows, float* y);

}  // namespace t2m::gemv
