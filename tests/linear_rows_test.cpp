// model/linear_rows.h: y = W x + b over a run of rows, 8 rows a product, the weight rows of a large
// layer cut into blocks shared over the pool. What its callers (the BiGRUs' input products, the
// heads, the generator's prologue) rest on: each row's numbers are its own, whatever the number of
// rows, the row's place among them, the weights' size or type and the kernel path; and they are the
// batched product's for that row alone. (Inside a block, the chunks after the first read the block
// from the cache with AVX-512's four-row float32 tile: the same sums.)
#include "model/linear_rows.h"

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "model/runtime/thread_pool.h"
#include "random_values.h"

namespace {

using t2m::test::random_values;

using t2m::gemv::Job;
using t2m::gemv::PackedWeights;
using t2m::gemv::WeightType;

// Row r of x alone through the batched product: the reference every row must equal bit for bit.
std::vector<float> alone(const PackedWeights& p, const float* x) {
  std::vector<float> y(static_cast<std::size_t>(p.rows));
  Job j;
  j.weights = p.view();
  j.row_begin = 0;
  j.row_end = p.rows;
  j.batch = 1;
  j.x = x;
  j.x_stride = p.cols;
  j.y = y.data();
  j.y_stride = p.rows;
  j.run();
  return y;
}

TEST(LinearRows, EachRowIsItsOwnWhateverTheRowsAroundItAndTheThreads) {
  struct Size {
    std::int64_t out, in;
  };
  // Below and above the size whose row blocks are shared over the pool (2^18 weights), with rows
  // that are no multiple of a tile (4) or of a block (128).
  const Size sizes[] = {{37, 300}, {1539, 512}, {514, 1029}};
  const WeightType types[] = {WeightType::kF32, WeightType::kF16, WeightType::kBF16};
  for (int threads : {1, 2}) {
    t2m::runtime::set_threads(threads);
    for (const Size& s : sizes)
      for (WeightType type : types) {
        const std::vector<float> w = random_values(static_cast<std::size_t>(s.out * s.in), 11);
        const std::vector<float> b = random_values(static_cast<std::size_t>(s.out), 12);
        const PackedWeights p = t2m::gemv::pack(w.data(), b.data(), s.out, s.in, type, "test");
        for (std::int64_t rows : {1, 7, 8, 9, 17, 49, 130}) {
          SCOPED_TRACE(std::to_string(s.out) + " x " + std::to_string(s.in) + " " +
                       t2m::gemv::weight_type_name(type) + ", " + std::to_string(rows) + " rows, " +
                       std::to_string(threads) + " threads");
          const std::vector<float> x = random_values(static_cast<std::size_t>(rows * s.in), 13 + rows);
          std::vector<float> y(static_cast<std::size_t>(rows * s.out), -1.0f);
          t2m::gemv::linear_rows(p, x.data(), rows, y.data());
          for (std::int64_t r = 0; r < rows; ++r) {
            const std::vector<float> want = alone(p, x.data() + r * s.in);
            ASSERT_EQ(std::memcmp(want.data(), y.data() + r * s.out, want.size() * sizeof(float)), 0) << "row " << r;
          }
        }
      }
  }
  t2m::runtime::set_threads(0);
}

}  // namespace
