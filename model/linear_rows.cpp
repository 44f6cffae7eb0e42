#include "model/linear_rows.h"

#include <algorithm>

#include <cblas.h>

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

void gemm_rows(const PackedWeights& w, const float* x, std::int64_t rows, float* y) {
  gemm_rows(w, 0, w.rows, x, rows, y, w.rows);
}

void gemm_rows(const PackedWeights& w, std::int64_t row_begin, std::int64_t row_end, const float* x, std::int64_t rows,
               float* y, std::int64_t y_stride) {
  const auto m = static_cast<int>(rows), n = static_cast<int>(row_end - row_begin), k = static_cast<int>(w.cols);
  if (m < 1 || n < 1) return;
  cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, m, n, k, 1.0f, x, k, w.f32.data() + row_begin * w.cols, k, 0.0f,
              y + row_begin, static_cast<int>(y_stride));
}

}  // namespace t2m::gemv
