// model/panel_gemm.h: every invalid pack and job first, then products at the edges of the tiling
// (rows of x around the AVX2 tile of 6 and the AVX-512 tile of 12, weight rows around panels of 16
// and pairs of panels, one column and odd column counts) against the reference order in float64
// terms, and the promises the snippet decoder rests on: every path gives the portable path's bits,
// an output does not depend on the rows asked for or the rows of x beside it, and nothing outside
// the rows asked for is written.
#include "model/panel_gemm.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "expect_error.h"
#include "random_values.h"

namespace {

using t2m::test::random_values;

using t2m::gemm::Job;
using t2m::gemm::PanelWeights;
using t2m::gemv::Isa;
using t2m::test::expect_error_with;

constexpr Isa kIsas[] = {Isa::kPortable, Isa::kAvx2, Isa::kAvxVnni, Isa::kAvx512};
constexpr float kUnwritten = -12345.0f;

// Weights (rows, cols), `count` input rows with padded strides, an output buffer marked unwritten.
struct Case {
  std::int64_t rows, cols, count, x_stride, y_stride;
  std::vector<float> w, x, y;
  PanelWeights packed;
  Case(std::int64_t r, std::int64_t c, std::int64_t n, std::uint32_t seed = 3)
      : rows(r), cols(c), count(n), x_stride(c + 3), y_stride(r + 5) {
    w = random_values(static_cast<std::size_t>(rows * cols), seed);
    x = random_values(static_cast<std::size_t>(count * x_stride), seed + 1);
    packed = t2m::gemm::pack(w.data(), nullptr, rows, cols, "layer");
  }
  Job job(std::int64_t row_begin, std::int64_t row_end) {
    y.assign(static_cast<std::size_t>(count * y_stride), kUnwritten);
    Job j;
    j.weights = &packed;
    j.row_begin = row_begin;
    j.row_end = row_end;
    j.x = x.data();
    j.x_stride = x_stride;
    j.count = count;
    j.y = y.data();
    j.y_stride = y_stride;
    return j;
  }
  // The documented order: fused multiply-adds from zero in the order of k.
  float expected(std::int64_t m, std::int64_t r) const {
    float acc = 0.0f;
    for (std::int64_t k = 0; k < cols; ++k) acc = std::fma(x[m * x_stride + k], w[r * cols + k], acc);
    return acc;
  }
  float at(std::int64_t m, std::int64_t r) const { return y[static_cast<std::size_t>(m * y_stride + r)]; }
};

std::uint32_t bits(float v) {
  std::uint32_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

TEST(PanelGemm, PackRejectsEmptyNullAndNonFinite) {
  const std::vector<float> w(6, 1.0f);
  expect_error_with([&] { t2m::gemm::pack(w.data(), nullptr, 0, 6, "deconv1"); }, {"deconv1", "weights", "at least one row"});
  expect_error_with([&] { t2m::gemm::pack(w.data(), nullptr, 6, 0, "deconv1"); }, {"deconv1", "weights", "at least one row"});
  expect_error_with([&] { t2m::gemm::pack(nullptr, nullptr, 2, 3, "deconv1"); }, {"deconv1", "weights", "no data"});
  for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    std::vector<float> v(6, 1.0f);
    v[4] = bad;
    expect_error_with([&] { t2m::gemm::pack(v.data(), nullptr, 2, 3, "linear"); }, {"linear", "non-finite value at row 1, column 1"});
  }
}

TEST(PanelGemm, JobValidateNamesEveryInvalidField) {
  Case c(40, 7, 3);
  const auto bad = [&](auto change, std::vector<std::string> parts) {
    Job j = c.job(0, c.rows);
    change(j);
    parts.insert(parts.begin(), "decoder");
    expect_error_with([&] { j.validate("decoder"); }, parts);
  };
  bad([](Job& j) { j.weights = nullptr; }, {"weights", "no weights"});
  PanelWeights unpacked;
  unpacked.rows = 40;
  unpacked.cols = 7;
  bad([&](Job& j) { j.weights = &unpacked; }, {"weights", "not packed"});
  bad([](Job& j) { j.row_end = 41; }, {"rows", "[0, 41)", "40 rows"});
  bad([](Job& j) { j.row_begin = 16, j.row_end = 16; }, {"rows", "non-empty"});
  bad([](Job& j) { j.row_begin = -16; }, {"rows", "non-empty"});
  bad([](Job& j) { j.row_begin = 8; }, {"rows", "panels of 16"});
  bad([](Job& j) { j.row_end = 20; }, {"rows", "panels of 16"});
  bad([](Job& j) { j.count = 0; }, {"count", "at least one"});
  bad([](Job& j) { j.x = nullptr; }, {"x", "no input"});
  bad([](Job& j) { j.y = nullptr; }, {"y", "no output"});
  bad([](Job& j) { j.x_stride = 6; }, {"x_stride", "shorter than a row of 7"});
  bad([](Job& j) { j.y_stride = 39; }, {"y_stride", "shorter than the 40"});
  Job fine = c.job(16, 40);
  EXPECT_NO_THROW(fine.validate("decoder"));
  fine = c.job(0, 32);
  EXPECT_NO_THROW(fine.validate("decoder"));
}

TEST(PanelGemm, PackHoldsEveryWeightAndZeroPadsTheLastPanel) {
  Case c(19, 5, 1);
  EXPECT_EQ(c.packed.panels(), 2);
  ASSERT_EQ(c.packed.data.size(), static_cast<std::size_t>(2 * 5 * 16));
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(c.packed.data.data()) % 64, 0u);
  for (std::int64_t r = 0; r < 19; ++r)
    for (std::int64_t k = 0; k < 5; ++k) EXPECT_EQ(c.packed.at(r, k), c.w[r * 5 + k]);
  for (std::int64_t r = 19; r < 32; ++r)
    for (std::int64_t k = 0; k < 5; ++k) EXPECT_EQ(c.packed.at(r, k), 0.0f);
  EXPECT_TRUE(c.packed.bias.empty());
}

TEST(PanelGemm, UnsupportedPathIsAnError) {
  if (t2m::gemv::supports(Isa::kAvx512)) GTEST_SKIP() << "this CPU has every path: none to refuse";
  for (Isa isa : kIsas) {
    if (t2m::gemv::supports(isa)) continue;
    Case c(16, 4, 1);
    const Job j = c.job(0, 16);
    expect_error_with([&] { j.run(isa); }, {"lacks"});
  }
}

// The edges of the tiling: rows of x 1..25 (AVX2 tiles of 6, AVX-512 tiles of 12), weight rows
// within a panel, on a panel, past one and past a pair, columns 1, odd and the decoder's.
struct Shape {
  std::int64_t rows, cols, count;
};
constexpr Shape kShapes[] = {{1, 1, 1},   {16, 1, 1},  {15, 3, 5},   {17, 9, 6},  {31, 16, 7},  {32, 33, 11},
                             {33, 8, 12}, {48, 5, 13}, {64, 17, 23}, {65, 2, 24}, {259, 37, 25}, {1036, 12, 49}};

TEST(PanelGemm, EveryPathGivesTheReferenceOrdersBitsAndWritesOnlyItsRows) {
  for (const Shape& s : kShapes)
    for (Isa isa : kIsas) {
      if (!t2m::gemv::supports(isa)) continue;
      Case c(s.rows, s.cols, s.count);
      const Job j = c.job(0, s.rows);
      j.validate("layer");
      j.run(isa);
      for (std::int64_t m = 0; m < s.count; ++m) {
        for (std::int64_t r = 0; r < s.rows; ++r)
          ASSERT_EQ(bits(c.at(m, r)), bits(c.expected(m, r)))
              << t2m::gemv::isa_name(isa) << " " << s.rows << "x" << s.cols << " count " << s.count << ": row " << m
              << ", output " << r;
        for (std::int64_t r = s.rows; r < c.y_stride; ++r) ASSERT_EQ(c.at(m, r), kUnwritten) << "past the last output";
      }
    }
}

TEST(PanelGemm, RowBlocksAndLonelyInputRowsEqualTheWholeProduct) {
  Case whole(100, 20, 17);
  const Job all = whole.job(0, 100);
  all.run();
  // The decoder's cut: blocks of whole panels run separately, in any order.
  Case blocks(100, 20, 17);
  Job j = blocks.job(0, 100);
  for (std::int64_t b : {64, 0, 96, 32}) {
    j.row_begin = b;
    j.row_end = std::min<std::int64_t>(100, b + 32);
    j.validate("block");
    j.run();
  }
  for (std::int64_t m = 0; m < 17; ++m)
    for (std::int64_t r = 0; r < 100; ++r) ASSERT_EQ(bits(blocks.at(m, r)), bits(whole.at(m, r))) << "row " << m << " output " << r;
  // One input row alone gives its row of the whole product.
  for (std::int64_t m : {0, 11, 16}) {
    Case one(100, 20, 1);
    std::copy(whole.x.begin() + m * whole.x_stride, whole.x.begin() + (m + 1) * whole.x_stride, one.x.begin());
    const Job j = one.job(0, 100);
    j.run();
    for (std::int64_t r = 0; r < 100; ++r) ASSERT_EQ(bits(one.at(0, r)), bits(whole.at(m, r))) << "row " << m;
  }
}

TEST(PanelGemm, NonFiniteInputsGiveNonFiniteOutputsOnEveryPath) {
  for (Isa isa : kIsas) {
    if (!t2m::gemv::supports(isa)) continue;
    Case c(20, 4, 3);
    c.x[1 * c.x_stride + 2] = std::numeric_limits<float>::quiet_NaN();
    c.x[2 * c.x_stride + 0] = std::numeric_limits<float>::infinity();
    const Job j = c.job(0, 20);
    j.run(isa);
    for (std::int64_t r = 0; r < 20; ++r) {
      EXPECT_TRUE(std::isfinite(c.at(0, r)));
      EXPECT_TRUE(std::isnan(c.at(1, r)));
      EXPECT_FALSE(std::isfinite(c.at(2, r)));
    }
  }
}

TEST(PanelGemm, MultiplyIsTheWholeJob) {
  Case c(37, 11, 9);
  std::vector<float> x(static_cast<std::size_t>(9 * 11)), y(static_cast<std::size_t>(9 * 37));
  for (std::int64_t m = 0; m < 9; ++m)
    std::copy(c.x.begin() + m * c.x_stride, c.x.begin() + m * c.x_stride + 11, x.begin() + m * 11);
  t2m::gemm::multiply(c.packed, x.data(), 9, y.data());
  for (std::int64_t m = 0; m < 9; ++m)
    for (std::int64_t r = 0; r < 37; ++r) ASSERT_EQ(bits(y[static_cast<std::size_t>(m * 37 + r)]), bits(c.expected(m, r)));
  t2m::gemm::multiply(c.packed, x.data(), 0, y.data());  // nothing to do
}

}  // namespace
