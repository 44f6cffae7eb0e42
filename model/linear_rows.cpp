#include "model/linear_rows.h"

#include <algorithm>

#include "model/runtime/thread_pool.h"

namespace t2m::gemv {

namespace {
constexpr std::int64_t kChunk = 8;          // rows of x per product: each weight row read once for 8 of them
constexpr std::int64_t kRowBlock = 128;     // weight rows a pool chunk
constexpr std::int64_t kShared = 1 << 18;   // weights from which the row blocks are shared out
}  // namespace

void linear_rows(const PackedWeights& w, const float* x, std::int64_t rows, float* y) {
  const std::int64_t blocks = w.rows * w.cols >= kShared ? (w.rows + kRowBlock - 1) / kRowBlock : 1;
  const std::int64_t per_block = blocks > 1 ? kRowBlock : w.rows;
  auto block = [&](std::int64_t b, int) {
    for (std::int64_t r0 = 0; r0 < rows; r0 += kChunk) {
      Job job;
      job.weights = w.view();
      job.row_begin = b * per_block;
      job.row_end = std::min(w.rows, job.row_begin + per_block);
      job.batch = std::min(kChunk, rows - r0);
      job.x = x + r0 * w.cols;
      job.x_stride = w.cols;
      job.y = y + r0 * w.rows;
      job.y_stride = w.rows;
      job.cached = r0 > 0;  // the block was read by the chunk before
      job.run();
    }
  };
  if (blocks == 1) return block(0, 0);
  runtime::pool().run(blocks, block);
}

}  // namespace t2m::gemv
