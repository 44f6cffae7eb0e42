// model/batched_gemv.h: every invalid job and pack first, then products at the edges of the tiling
// (columns around multiples of 16, rows around the tiles, batches around 4) against a float64
// reference, and the promises the step loop rests on: a sample's result does not depend on the
// batch or the rows asked for, and the AVX2 code equals the portable code bit for bit. Then int8's
// integer path: its layout, sums past int32, zero and non-finite inputs, the cost of rounding the
// input and the input rounded once.
#include "model/batched_gemv.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <utility>
#include <vector>

#include "expect_error.h"
#include "random_values.h"
#include "model/safetensors.h"

namespace {

using t2m::test::random_values;

using t2m::gemv::Isa;
using t2m::gemv::isa_name;
using t2m::gemv::Job;
using t2m::gemv::PackedWeights;
using t2m::gemv::WeightType;
using t2m::test::expect_error_with;

constexpr WeightType kTypes[] = {WeightType::kF32, WeightType::kF16, WeightType::kI8, WeightType::kBF16};
constexpr Isa kIsas[] = {Isa::kPortable, Isa::kAvx2, Isa::kAvxVnni, Isa::kAvx512};

// Every row of `p` for `batch` inputs x (x_stride apart) into y (y_stride apart).
Job whole_job(const PackedWeights& p, std::int64_t batch, const float* x, std::int64_t x_stride, float* y,
              std::int64_t y_stride) {
  Job j;
  j.weights = p.view();
  j.row_begin = 0;
  j.row_end = p.rows;
  j.batch = batch;
  j.x = x;
  j.x_stride = x_stride;
  j.y = y;
  j.y_stride = y_stride;
  return j;
}

// A layer, its pack and inputs for `batch` samples (rows padded by 3 floats to test strides).
struct Case {
  std::int64_t rows, cols, batch;
  WeightType type;
  std::vector<float> w, bias, x;
  PackedWeights packed;
  std::int64_t x_stride, y_stride;

  Case(std::int64_t r, std::int64_t c, std::int64_t b, WeightType t, std::uint32_t seed = 1)
      : rows(r), cols(c), batch(b), type(t), x_stride(c + 3), y_stride(r + 5) {
    w = random_values(static_cast<std::size_t>(rows * cols), seed, 0.05f);
    bias = random_values(static_cast<std::size_t>(rows), seed + 1);
    x = random_values(static_cast<std::size_t>(batch * x_stride), seed + 2);
    packed = t2m::gemv::pack(w.data(), bias.data(), rows, cols, type, "layer");
  }
  // An output buffer for all samples, -1 where nothing may be written.
  std::vector<float> output() const { return std::vector<float>(static_cast<std::size_t>(batch * y_stride), -1.0f); }
  Job job(std::vector<float>& y) const {
    y = output();
    return whole_job(packed, batch, x.data(), x_stride, y.data(), y_stride);
  }
  // The weight the packed type holds, as a float.
  double weight(std::int64_t r, std::int64_t k) const {
    const std::size_t i = static_cast<std::size_t>(r * cols + k);
    switch (type) {
      case WeightType::kF32: return packed.f32[i];
      case WeightType::kF16: return t2m::safetensors::half_to_float(packed.f16[i]);
      case WeightType::kI8: {
        const t2m::gemv::Int8Layout layout{rows, cols};
        return static_cast<double>(packed.i8[static_cast<std::size_t>(layout.index(r, k))]) *
               packed.row_scale[static_cast<std::size_t>(r)];
      }
      case WeightType::kBF16: return t2m::gemv::bf16_to_float(packed.f16[i]);
    }
    return 0;
  }
  // The input the type's kernel multiplies: bfloat16 weights meet inputs rounded to bfloat16.
  double input(std::int64_t s, std::int64_t k) const {
    const float v = x[static_cast<std::size_t>(s * x_stride + k)];
    return type == WeightType::kBF16 ? t2m::gemv::bf16_to_float(t2m::gemv::float_to_bf16(v)) : v;
  }
  double reference(std::int64_t s, std::int64_t r) const {
    double sum = bias[static_cast<std::size_t>(r)];
    for (std::int64_t k = 0; k < cols; ++k) sum += weight(r, k) * input(s, k);
    return sum;
  }
};

Job valid_job(std::vector<float>& w, std::vector<float>& x, std::vector<float>& y) {
  w.assign(6, 0.5f);
  x.assign(6, 1.0f);
  y.assign(6, 0.0f);
  Job j;
  j.weights.rows = 2;
  j.weights.cols = 3;
  j.weights.data = w.data();
  j.row_begin = 0;
  j.row_end = 2;
  j.batch = 2;
  j.x = x.data();
  j.x_stride = 3;
  j.y = y.data();
  j.y_stride = 2;
  return j;
}

TEST(BatchedGemvValidate, EveryInvalidJobNamesItsField) {
  std::vector<float> w, x, y;
  const struct {
    const char* field;
    void (*change)(Job&);
  } cases[] = {
      {"weights", [](Job& j) { j.weights.rows = 0; }},
      {"weights", [](Job& j) { j.weights.cols = -1; }},
      {"weights", [](Job& j) { j.weights.data = nullptr; }},
      {"row_scale", [](Job& j) { j.weights.type = WeightType::kI8; }},
      {"row_sum", [](Job& j) {
         static const float scale[2] = {1.0f, 1.0f};
         j.weights.type = WeightType::kI8;
         j.weights.row_scale = scale;
       }},
      {"rows", [](Job& j) { j.row_begin = -1; }},
      {"rows", [](Job& j) { j.row_end = 3; }},
      {"rows", [](Job& j) { j.row_begin = j.row_end = 1; }},
      {"batch", [](Job& j) { j.batch = 0; }},
      {"x", [](Job& j) { j.x = nullptr; }},
      {"y", [](Job& j) { j.y = nullptr; }},
      {"x_stride", [](Job& j) { j.x_stride = 2; }},
      {"y_stride", [](Job& j) { j.y_stride = 1; }},
      {"xq", [](Job& j) {
         static const std::int16_t q[6] = {};
         static const float scale[2] = {1.0f, 1.0f};
         static const std::int32_t sum[2] = {};
         j.weights.type = WeightType::kI8;
         j.weights.row_scale = scale;
         j.weights.row_sum = sum;
         j.xq.q = q;  // without its scales
       }},
      {"xq", [](Job& j) {
         static const std::int16_t q[6] = {};
         static const float scale[2] = {};
         j.xq = {q, scale};  // float weights
       }},
  };
  for (const auto& c : cases) {
    Job j = valid_job(w, x, y);
    c.change(j);
    expect_error_with([&] { j.validate("att_layer.W_q"); }, {"att_layer.W_q", c.field});
  }
  Job ok = valid_job(w, x, y);
  EXPECT_NO_THROW(ok.validate("layer"));
  ok.run();
  EXPECT_FLOAT_EQ(y[0], 1.5f);
  EXPECT_FLOAT_EQ(y[3], 1.5f);
}

TEST(BatchedGemvValidate, PackRefusesEmptyNullAndNonFiniteWeights) {
  std::vector<float> w(6, 1.0f);
  expect_error_with([&] { t2m::gemv::pack(w.data(), nullptr, 0, 3, WeightType::kF16, "dec_ih"); },
                    {"dec_ih", "shape"});
  expect_error_with([&] { t2m::gemv::pack(nullptr, nullptr, 2, 3, WeightType::kF16, "dec_ih"); },
                    {"dec_ih", "weights", "no data"});
  w[4] = std::nanf("");
  expect_error_with([&] { t2m::gemv::pack(w.data(), nullptr, 2, 3, WeightType::kI8, "dec_ih"); },
                    {"dec_ih", "weights", "row 1, column 1"});
  w[4] = INFINITY;
  expect_error_with([&] { t2m::gemv::pack(w.data(), nullptr, 2, 3, WeightType::kF32, "dec_ih"); },
                    {"dec_ih", "non-finite"});
}

TEST(BatchedGemvPack, Int8KeepsEachWeightWithinHalfAStepOfItsRowScale) {
  const Case c(5, 37, 1, WeightType::kI8);
  for (std::int64_t r = 0; r < c.rows; ++r) {
    const float scale = c.packed.row_scale[static_cast<std::size_t>(r)];
    float peak = 0;
    for (std::int64_t k = 0; k < c.cols; ++k) peak = std::max(peak, std::fabs(c.w[static_cast<std::size_t>(r * c.cols + k)]));
    EXPECT_FLOAT_EQ(scale, peak / 127.0f);
    for (std::int64_t k = 0; k < c.cols; ++k)
      EXPECT_LE(std::fabs(c.weight(r, k) - c.w[static_cast<std::size_t>(r * c.cols + k)]), 0.5001 * scale);
  }
  const std::vector<float> zero(8, 0.0f);
  const PackedWeights z = t2m::gemv::pack(zero.data(), nullptr, 2, 4, WeightType::kI8, "zero");
  EXPECT_EQ(z.row_scale, (std::vector<float>{1.0f, 1.0f}));
  EXPECT_EQ(z.row_sum, (std::vector<std::int32_t>{0, 0}));
}

// int8 weights sit in blocks of 16 rows, 4 columns of a row together, zero past the last row and
// column; each row's sum is kept. Weights k/127 of a peak of 1 are stored exactly: W[r][k] is
// (r * 7 + k) % 255 - 127 steps.
TEST(BatchedGemvPack, Int8BlocksOf16RowsAnd4ColumnsPaddedWithZeros) {
  for (const auto& [rows, cols] : {std::pair<std::int64_t, std::int64_t>{1, 1}, {5, 37}, {16, 4}, {17, 5}, {33, 64}}) {
    std::vector<float> w(static_cast<std::size_t>(rows * cols));
    for (std::int64_t r = 0; r < rows; ++r) {
      w[static_cast<std::size_t>(r * cols)] = 1.0f;  // each row's peak
      for (std::int64_t k = 1; k < cols; ++k)
        w[static_cast<std::size_t>(r * cols + k)] = static_cast<float>((r * 7 + k) % 255 - 127) / 127.0f;
    }
    const PackedWeights p = t2m::gemv::pack(w.data(), nullptr, rows, cols, WeightType::kI8, "l");
    const t2m::gemv::Int8Layout layout{rows, cols};
    EXPECT_EQ(layout.padded_rows(), (rows + 15) / 16 * 16);
    EXPECT_EQ(layout.padded_cols(), (cols + 3) / 4 * 4);
    ASSERT_EQ(p.i8.size(), static_cast<std::size_t>(layout.padded_rows() * layout.padded_cols()));
    std::vector<int> seen(p.i8.size(), 0);
    for (std::int64_t r = 0; r < layout.padded_rows(); ++r)
      for (std::int64_t k = 0; k < layout.padded_cols(); ++k) {
        const std::int64_t i = layout.index(r, k);
        ASSERT_LT(i, static_cast<std::int64_t>(p.i8.size()));
        ++seen[static_cast<std::size_t>(i)];
        const int want = r >= rows || k >= cols ? 0 : k == 0 ? 127 : static_cast<int>((r * 7 + k) % 255 - 127);
        EXPECT_EQ(p.i8[static_cast<std::size_t>(i)], want) << "row " << r << " column " << k;
      }
    EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), static_cast<std::ptrdiff_t>(seen.size())) << "a byte per weight";
    // Row 1's first 4 columns follow row 0's: 4 columns of a row are one 32-bit lane.
    if (rows > 1 && cols > 1) {
      EXPECT_EQ(layout.index(1, 0), 4);
    }
    for (std::int64_t r = 0; r < rows; ++r) {
      std::int32_t sum = 127;
      for (std::int64_t k = 1; k < cols; ++k) sum += static_cast<std::int32_t>((r * 7 + k) % 255 - 127);
      EXPECT_EQ(p.row_sum[static_cast<std::size_t>(r)], sum) << "row " << r;
    }
  }
}

TEST(BatchedGemvPack, HalfRoundsToNearestAndCopiesTheBias) {
  const Case c(3, 20, 1, WeightType::kF16);
  for (std::size_t i = 0; i < c.w.size(); ++i)
    EXPECT_LE(std::fabs(t2m::safetensors::half_to_float(c.packed.f16[i]) - c.w[i]), std::fabs(c.w[i]) / 2048.0f + 1e-8f);
  EXPECT_EQ(c.packed.bias, c.bias);
  EXPECT_EQ(c.packed.view().bias, c.packed.bias.data());
}

// The AVX-512 kernels load 64 bytes at a time: a pack that started mid-line would make every load
// touch two lines. Large buffers (here 0.3 to 1.2 MB, where glibc maps pages and starts a block 16
// bytes into one) and small ones alike.
TEST(BatchedGemvPack, EveryWeightArrayStartsOnACacheLine) {
  for (WeightType type : kTypes)
    for (std::int64_t rows : {3, 300}) {
      const std::int64_t cols = 1000;
      std::vector<float> w(static_cast<std::size_t>(rows * cols), 0.25f);
      const PackedWeights p = t2m::gemv::pack(w.data(), nullptr, rows, cols, type, "l");
      const auto address = reinterpret_cast<std::uintptr_t>(p.view().data);
      EXPECT_EQ(address % 64, 0u) << t2m::gemv::weight_type_name(type) << ", " << rows << " rows";
    }
}

// Columns around the 16-column step, rows around the tiles (1, 2, 4), batches around 4.
TEST(BatchedGemvRun, MatchesFloat64AtTheEdgesOfTheTiling) {
  for (WeightType type : kTypes)
    for (std::int64_t cols : {1, 7, 8, 15, 16, 17, 33, 1024, 1027})
      for (std::int64_t rows : {1, 2, 3, 5, 9})
        for (std::int64_t batch : {1, 2, 3, 4, 5, 9}) {
          const Case c(rows, cols, batch, type, static_cast<std::uint32_t>(cols * 131 + rows * 7 + batch));
          std::vector<float> y;
          c.job(y).run();
          for (std::int64_t s = 0; s < batch; ++s) {
            for (std::int64_t r = 0; r < rows; ++r) {
              const double want = c.reference(s, r);
              EXPECT_NEAR(y[static_cast<std::size_t>(s * c.y_stride + r)], want, 1e-5 * (1.0 + std::sqrt(double(cols))))
                  << t2m::gemv::weight_type_name(type) << " cols " << cols << " rows " << rows << " batch " << batch;
            }
            // Padding between the samples' outputs stays untouched.
            for (std::int64_t r = rows; r < c.y_stride && s + 1 < batch; ++r)
              EXPECT_EQ(y[static_cast<std::size_t>(s * c.y_stride + r)], -1.0f);
          }
        }
}

// Sample k equals the same input alone, and a row equals itself computed in any row range.
TEST(BatchedGemvRun, SampleAndRowResultsDoNotDependOnTheBatchOrTheRowRange) {
  for (WeightType type : kTypes) {
    const Case all(37, 274, 8, type, 5);
    std::vector<float> y_all;
    all.job(y_all).run();
    for (std::int64_t s = 0; s < all.batch; ++s) {
      std::vector<float> y_one;
      Job one = all.job(y_one);
      one.batch = 1;
      one.x = all.x.data() + s * all.x_stride;
      one.y = y_one.data();
      one.run();
      for (std::int64_t r = 0; r < all.rows; ++r)
        EXPECT_EQ(y_one[static_cast<std::size_t>(r)], y_all[static_cast<std::size_t>(s * all.y_stride + r)])
            << t2m::gemv::weight_type_name(type) << " sample " << s << " row " << r;
    }
    for (std::int64_t split : {1, 3, 4, 7, 10, 16, 17, 31, 32, 36}) {  // int8: inside and between 16-row blocks
      std::vector<float> y_split;
      Job a = all.job(y_split);
      Job b = a;
      a.row_end = split;
      b.row_begin = split;
      a.run();
      b.run();
      EXPECT_EQ(y_split, y_all) << "split at " << split;
    }
  }
}

// Every kernel path the CPU has computes the portable code's bits, for every weight type, around
// the edges of every path's tiling (16 and 32 columns, int8's 2048-column chunks, 1 to 4 samples,
// the rows past the last whole tile), with the weights streamed or read from the cache (Job::cached:
// AVX-512's float32 tile of four rows).
void expect_path_equals_portable(Isa isa) {
  if (!t2m::gemv::supports(isa)) GTEST_SKIP() << "this CPU lacks what the " << isa_name(isa) << " path needs";
  for (WeightType type : kTypes)
    for (std::int64_t cols : {5, 16, 32, 48, 1152, 2064, 4111})
      for (std::int64_t batch : {1, 2, 3, 4, 6, 9})
        for (bool cached : {false, true}) {
          const Case c(cols < 100 ? 37 : 13, cols, batch, type, static_cast<std::uint32_t>(cols + batch));
          std::vector<float> y_path, y_portable;
          Job on_path = c.job(y_path);
          on_path.cached = cached;
          on_path.run(isa);
          c.job(y_portable).run(Isa::kPortable);
          EXPECT_EQ(std::memcmp(y_path.data(), y_portable.data(), y_path.size() * sizeof(float)), 0)
              << isa_name(isa) << " " << t2m::gemv::weight_type_name(type) << " cols " << cols << " batch " << batch
              << (cached ? " cached" : " streamed");
        }
}
TEST(BatchedGemvRun, Avx2EqualsPortableBitForBit) { expect_path_equals_portable(Isa::kAvx2); }
TEST(BatchedGemvRun, AvxVnniEqualsPortableBitForBit) { expect_path_equals_portable(Isa::kAvxVnni); }
TEST(BatchedGemvRun, Avx512EqualsPortableBitForBit) { expect_path_equals_portable(Isa::kAvx512); }

// T2M_ISA's values: auto (or unset) is the best path; a path the CPU lacks and any other word are
// errors naming the setting.
TEST(BatchedGemvIsa, SettingNamesAPathTheCpuHas) {
  EXPECT_EQ(t2m::gemv::isa_from_setting(nullptr), t2m::gemv::best_isa());
  EXPECT_EQ(t2m::gemv::isa_from_setting(""), t2m::gemv::best_isa());
  EXPECT_EQ(t2m::gemv::isa_from_setting("auto"), t2m::gemv::best_isa());
  // auto is the widest path the CPU has (all compute the same bits; AVX-512 measured fastest, then
  // AVX-VNNI's int8).
  const Isa widest = t2m::gemv::supports(Isa::kAvx512)    ? Isa::kAvx512
                     : t2m::gemv::supports(Isa::kAvxVnni) ? Isa::kAvxVnni
                     : t2m::gemv::supports(Isa::kAvx2)    ? Isa::kAvx2
                                                          : Isa::kPortable;
  EXPECT_EQ(t2m::gemv::best_isa(), widest);
  expect_error_with([] { t2m::gemv::isa_from_setting("sse2"); }, {"T2M_ISA", "sse2"});
  expect_error_with([] { t2m::gemv::isa_from_setting("AVX2"); }, {"not one of"});
  for (Isa isa : kIsas) {
    if (t2m::gemv::supports(isa)) {
      EXPECT_EQ(t2m::gemv::isa_from_setting(isa_name(isa)), isa);
    } else {
      expect_error_with([&] { t2m::gemv::isa_from_setting(isa_name(isa)); }, {"lacks"});
      std::vector<float> y;
      expect_error_with([&] { Case(2, 16, 1, WeightType::kF32).job(y).run(isa); }, {"lacks"});
    }
  }
  EXPECT_TRUE(t2m::gemv::supports(Isa::kPortable));
  EXPECT_TRUE(t2m::gemv::supports(t2m::gemv::chosen_isa()));
}

// bfloat16 rounding: nearest, ties to even, NaN stays NaN, infinities and zeros kept.
TEST(BatchedGemvBf16, RoundingIsNearestEven) {
  using t2m::gemv::bf16_to_float;
  using t2m::gemv::float_to_bf16;
  EXPECT_EQ(bf16_to_float(float_to_bf16(1.0f)), 1.0f);
  EXPECT_EQ(bf16_to_float(float_to_bf16(1.0f + 1.0f / 256)), 1.0f);             // tie: to even (1.0)
  EXPECT_EQ(bf16_to_float(float_to_bf16(1.0f + 3.0f / 256)), 1.0f + 4.0f / 256);  // tie: to even (up)
  EXPECT_EQ(bf16_to_float(float_to_bf16(1.0f + 1.0f / 256 + 1e-6f)), 1.0f + 2.0f / 256);
  EXPECT_EQ(bf16_to_float(float_to_bf16(-0.0f)), 0.0f);
  EXPECT_TRUE(std::signbit(bf16_to_float(float_to_bf16(-0.0f))));
  EXPECT_EQ(bf16_to_float(float_to_bf16(INFINITY)), INFINITY);
  EXPECT_TRUE(std::isnan(bf16_to_float(float_to_bf16(std::nanf("")))));
  std::vector<float> x = {1.0f + 1.0f / 256 + 1e-6f, 3.0f}, out(2);
  t2m::gemv::round_bf16_input(x.data(), 1, 2, 1, out.data());
  EXPECT_EQ(out[0], 1.0f + 2.0f / 256);
  EXPECT_EQ(out[1], 3.0f);
}

// int8 runs on integers: every weight 127 (scale 1/127 of a peak of 1) and every input at its
// peak gives sums past int32 (cols * 127 * 32767 > 2^31 for cols > 516, and the lanes' chunk of
// 2048 columns is crossed), which must come back exact: cols * 1.0 * peak. 5 rows and 1 to 4 samples
// take every tile (four rows and four samples sum their lanes together, 4 lanes at most in int32).
TEST(BatchedGemvInt8, SumsPastInt32AreExact) {
  constexpr std::int64_t kRows = 5;
  const float value[] = {0.5f, -2.0f, 1.0f, -0.25f};
  for (Isa isa : kIsas) {
    if (!t2m::gemv::supports(isa)) continue;
    for (std::int64_t cols : {517, 1024, 1025, 2048, 2049, 4111, 8192, 16389})
      for (std::int64_t batch = 1; batch <= 4; ++batch) {
        const std::vector<float> w(static_cast<std::size_t>(kRows * cols), 1.0f);
        const PackedWeights p = t2m::gemv::pack(w.data(), nullptr, kRows, cols, WeightType::kI8, "l");
        std::vector<float> x(static_cast<std::size_t>(batch * cols)), y(static_cast<std::size_t>(batch * kRows), 0.0f);
        for (std::int64_t s = 0; s < batch; ++s)
          std::fill(x.begin() + s * cols, x.begin() + (s + 1) * cols, value[s]);
        whole_job(p, batch, x.data(), cols, y.data(), kRows).run(isa);
        for (std::int64_t s = 0; s < batch; ++s)
          for (std::int64_t r = 0; r < kRows; ++r)
            EXPECT_FLOAT_EQ(y[static_cast<std::size_t>(s * kRows + r)], value[s] * static_cast<float>(cols))
                << isa_name(isa) << " cols " << cols << " batch " << batch << " sample " << s << " row " << r;
      }
  }
}

// A zero input gives the bias; an input with a NaN or an infinity gives NaN for that sample only,
// as float arithmetic would; the rounding of the input costs at most half a step of its peak / 32767
// per column on top of the weights' rounding.
TEST(BatchedGemvInt8, ZeroAndNonFiniteInputsAndTheInputRounding) {
  for (Isa isa : kIsas) {
    if (!t2m::gemv::supports(isa)) continue;
    for (float bad : {std::nanf(""), INFINITY, -INFINITY}) {
      Case c(6, 40, 3, WeightType::kI8, 9);
      std::fill(c.x.begin(), c.x.begin() + c.cols, 0.0f);
      c.x[static_cast<std::size_t>(c.x_stride + 17)] = bad;
      std::vector<float> y;
      c.job(y).run(isa);
      for (std::int64_t r = 0; r < c.rows; ++r) {
        EXPECT_EQ(y[static_cast<std::size_t>(r)], c.bias[static_cast<std::size_t>(r)]) << isa_name(isa);
        EXPECT_TRUE(std::isnan(y[static_cast<std::size_t>(c.y_stride + r)])) << isa_name(isa) << " " << bad;
        EXPECT_NEAR(y[static_cast<std::size_t>(2 * c.y_stride + r)], c.reference(2, r), 1e-4) << isa_name(isa);
      }
    }
    // The input rounding alone: weights exactly representable (k/127), so only x is rounded.
    const std::int64_t cols = 300;
    std::vector<float> w(static_cast<std::size_t>(cols));
    for (std::int64_t k = 0; k < cols; ++k) w[static_cast<std::size_t>(k)] = static_cast<float>(k % 255 - 127) / 127.0f;
    const PackedWeights p = t2m::gemv::pack(w.data(), nullptr, 1, cols, WeightType::kI8, "l");
    const std::vector<float> x = random_values(static_cast<std::size_t>(cols), 4, 3.0f);
    float peak = 0, y = 0;
    double exact = 0, bound = 0;
    for (std::int64_t k = 0; k < cols; ++k) {
      peak = std::max(peak, std::fabs(x[static_cast<std::size_t>(k)]));
      exact += double(w[static_cast<std::size_t>(k)]) * x[static_cast<std::size_t>(k)];
      bound += std::fabs(w[static_cast<std::size_t>(k)]);
    }
    bound *= 0.5 * peak / 32767.0;
    Job j;
    j.weights = p.view();
    j.row_end = 1;
    j.batch = 1;
    j.x = x.data();
    j.y = &y;
    j.run(isa);
    EXPECT_LE(std::fabs(y - exact), bound + 1e-6 * std::fabs(exact)) << isa_name(isa);
    EXPECT_GT(std::fabs(y - exact), 0.0) << "the input is rounded, so the result is not the float one";
  }
}

// Rounding the input once per layer (quantize_input, as the step loop does), with or without its
// byte planes, gives what every job would round itself, bit for bit; the planes are the low and
// high bytes of q + 32768, the padding columns those of 32768.
TEST(BatchedGemvInt8, InputRoundedOnceEqualsRoundedPerJob) {
  const Case c(9, 1043, 5, WeightType::kI8, 21);
  const std::int64_t plane = t2m::gemv::input_plane_bytes(c.cols);
  ASSERT_EQ(plane, 2 * 1044);
  std::vector<std::int16_t> q(static_cast<std::size_t>(c.batch * c.cols));
  std::vector<float> scale(static_cast<std::size_t>(c.batch));
  std::vector<std::uint8_t> planes(static_cast<std::size_t>(c.batch * plane), 0xAB);
  t2m::gemv::quantize_input(c.x.data(), c.x_stride, c.batch, c.cols, q.data(), scale.data(), planes.data());
  for (std::int64_t s = 0; s < c.batch; ++s)
    for (std::int64_t k = 0; k < plane / 2; ++k) {
      const auto u = static_cast<std::uint16_t>((k < c.cols ? q[static_cast<std::size_t>(s * c.cols + k)] : 0) + 32768);
      ASSERT_EQ(planes[static_cast<std::size_t>(s * plane + k)], u & 0xFF) << "sample " << s << " column " << k;
      ASSERT_EQ(planes[static_cast<std::size_t>(s * plane + plane / 2 + k)], u >> 8) << "sample " << s << " column " << k;
    }
  for (Isa isa : kIsas) {
    if (!t2m::gemv::supports(isa)) continue;
    std::vector<float> y_self, y_given, y_planes;
    c.job(y_self).run(isa);
    Job j = c.job(y_given);
    j.xq = {q.data(), scale.data()};
    j.validate("layer");
    j.run(isa);
    EXPECT_EQ(std::memcmp(y_self.data(), y_given.data(), y_self.size() * sizeof(float)), 0) << isa_name(isa);
    Job with_planes = c.job(y_planes);
    with_planes.xq = {q.data(), scale.data(), planes.data()};
    with_planes.validate("layer");
    with_planes.run(isa);
    EXPECT_EQ(std::memcmp(y_self.data(), y_planes.data(), y_self.size() * sizeof(float)), 0) << isa_name(isa);
  }
  for (std::int64_t s = 0; s < c.batch; ++s) {
    float peak = 0;
    for (std::int64_t k = 0; k < c.cols; ++k) peak = std::max(peak, std::fabs(c.x[static_cast<std::size_t>(s * c.x_stride + k)]));
    EXPECT_EQ(scale[static_cast<std::size_t>(s)], peak / 32767.0f);
  }
}

TEST(BatchedGemvRun, NoBiasMeansZeroBias) {
  const Case c(4, 40, 2, WeightType::kF32);
  const PackedWeights no_bias = t2m::gemv::pack(c.w.data(), nullptr, c.rows, c.cols, WeightType::kF32, "l");
  std::vector<float> y;
  Job j = c.job(y);
  j.weights = no_bias.view();
  j.run();
  for (std::int64_t s = 0; s < c.batch; ++s)
    for (std::int64_t r = 0; r < c.rows; ++r)
      EXPECT_NEAR(y[static_cast<std::size_t>(s * c.y_stride + r)], c.reference(s, r) - c.bias[static_cast<std::size_t>(r)], 1e-5);
}

}  // namespace
