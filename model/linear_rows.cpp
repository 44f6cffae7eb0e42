#include "model/linear_rows.h"

#include <algorithm>

namespace t2m::gemv {

void linear_rows(const PackedWeights& w, const float* x, std::int64_t rows, float* y) {
  constexpr std::int64_t kChunk = 8;  // rows per product: each weight row read once for 8 of them
  for (std::int64_t r0 = 0; r0 < rows; r0 += kChunk) {
    Job job;
    job.weights = w.view();
    job.row_begin = 0;
    job.row_end = w.rows;
    job.batch = std::min(kChunk, rows - r0);
    job.x = x + r0 * w.cols;
    job.x_stride = w.cols;
    job.y = y + r0 * w.rows;
    job.y_stride = w.rows;
    job.run();
  }
}

}  // namespace t2m::gemv
