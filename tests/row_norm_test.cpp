// model/row_norm.h: every invalid input first (a path the CPU lacks, no values, no data, eps and
// slope out of range), then cases at the edges (lengths the vectors do not divide, with and
// without the positional row, constant rows, large offsets, non-finite values), each path against
// a plain scalar row, bit for bit, and against torch's LayerNorm + LeakyReLU formula in double.
#include "model/row_norm.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "expect_error.h"

namespace {

using t2m::gemv::Isa;
namespace rownorm = t2m::rownorm;

constexpr Isa kIsas[] = {Isa::kPortable, Isa::kAvx2, Isa::kAvxVnni, Isa::kAvx512};

std::uint32_t bits(float v) {
  std::uint32_t u;
  std::memcpy(&u, &v, sizeof u);
  return u;
}

// The arithmetic the header promises, one scalar operation at a time: four double lanes (column k
// into k % 4), added pairwise; y = max(v, v * slope) (+ pe) with v = (x * scale + shift) * gamma + beta.
[[gnu::noinline]] std::vector<float> scalar_row(const std::vector<float>& x, const rownorm::Norm& ln,
                                                const float* pe) {
  const auto n = static_cast<std::int64_t>(x.size());
  double sum[4] = {0.0, 0.0, 0.0, 0.0}, squares[4] = {0.0, 0.0, 0.0, 0.0};
  const std::int64_t whole = n / 4 * 4;
  for (std::int64_t k = 0; k < whole; ++k) {
    const double v = x[static_cast<std::size_t>(k)];
    sum[k % 4] += v;
    squares[k % 4] += v * v;
  }
  for (std::int64_t k = whole; k < n; ++k) {
    const double v = x[static_cast<std::size_t>(k)];
    sum[0] += v;
    squares[0] += v * v;
  }
  const double count = static_cast<double>(n);
  const double mean = ((sum[0] + sum[1]) + (sum[2] + sum[3])) / count;
  const double variance = ((squares[0] + squares[1]) + (squares[2] + squares[3])) / count - mean * mean;
  const double rstd = 1.0 / std::sqrt(std::max(variance, 0.0) + ln.eps);
  const float scale = static_cast<float>(rstd), shift = static_cast<float>(-mean * rstd);
  std::vector<float> y(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) {
    const float a = x[k] * scale;
    const float b = a + shift;
    const float c = b * ln.gamma[k];
    const float v = c + ln.beta[k];
    const float w = v * ln.slope;
    y[k] = std::max(v, w);
    if (pe != nullptr) y[k] = y[k] + pe[k];
  }
  return y;
}

struct Row {
  std::vector<float> x, gamma, beta, pe;
  rownorm::Norm norm() const {
    rownorm::Norm n;
    n.gamma = gamma.data();
    n.beta = beta.data();
    n.eps = 1e-5;
    n.slope = 0.2f;
    return n;
  }
};

Row random_row(std::int64_t n, unsigned seed, float offset, float spread) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  Row r;
  for (std::int64_t k = 0; k < n; ++k) {
    r.x.push_back(offset + spread * normal(rng));
    r.gamma.push_back(1.0f + 0.3f * normal(rng));
    r.beta.push_back(0.2f * normal(rng));
    r.pe.push_back(std::sin(0.37f * static_cast<float>(k)));
  }
  return r;
}

TEST(RowNormInvalid, APathTheCpuLacksIsAnError) {
  const Row r = random_row(8, 1, 0.0f, 1.0f);
  std::vector<float> out(8);
  bool any = false;
  for (Isa isa : kIsas) {
    if (t2m::gemv::supports(isa)) continue;
    any = true;
    t2m::test::expect_error_with([&] { rownorm::norm_leaky(isa, r.x.data(), 8, r.norm(), nullptr, out.data()); },
                                 {"isa", t2m::gemv::isa_name(isa)});
  }
  if (!any) GTEST_SKIP() << "this CPU has every path";
}

TEST(RowNormInvalid, NoValuesNoDataAndSettingsOutOfRangeAreErrors) {
  const Row r = random_row(8, 2, 0.0f, 1.0f);
  std::vector<float> out(8, 5.0f);
  for (std::int64_t n : {0, -3}) {
    SCOPED_TRACE(n);
    t2m::test::expect_error_with([&] { rownorm::norm_leaky(r.x.data(), n, r.norm(), nullptr, out.data()); },
                                 {"row norm", std::to_string(n) + " values"});
  }
  for (int missing = 0; missing < 4; ++missing) {
    SCOPED_TRACE(missing);
    rownorm::Norm ln = r.norm();
    if (missing == 2) ln.gamma = nullptr;
    if (missing == 3) ln.beta = nullptr;
    t2m::test::expect_error_with(
        [&] {
          rownorm::norm_leaky(missing == 0 ? nullptr : r.x.data(), 8, ln, nullptr, missing == 1 ? nullptr : out.data());
        },
        {"row norm", "no data"});
  }
  for (double eps : {0.0, -1e-5, std::numeric_limits<double>::quiet_NaN()}) {
    SCOPED_TRACE(eps);
    rownorm::Norm ln = r.norm();
    ln.eps = eps;
    t2m::test::expect_error_with([&] { rownorm::norm_leaky(r.x.data(), 8, ln, nullptr, out.data()); },
                                 {"row norm eps", "above 0"});
  }
  for (float slope : {0.0f, 1.0f, -0.2f, 1.5f, std::numeric_limits<float>::quiet_NaN()}) {
    SCOPED_TRACE(slope);
    rownorm::Norm ln = r.norm();
    ln.slope = slope;
    t2m::test::expect_error_with([&] { rownorm::norm_leaky(r.x.data(), 8, ln, nullptr, out.data()); },
                                 {"row norm slope", "(0, 1)"});
  }
  for (float v : out) EXPECT_EQ(v, 5.0f);  // nothing written by a refused call
}

// Table: lengths that 4, 8 and 16 do and do not divide (the step's 512 and 1024 among them), rows
// near zero, far from it and nearly constant, with and without the positional row. Every path
// gives the scalar row's bits, and the values are torch's formula within float rounding.
TEST(RowNormTable, EveryPathGivesTheScalarBitsAndTorchsValues) {
  struct Case {
    std::int64_t n;
    float offset, spread;
  };
  const Case cases[] = {{1, 0.0f, 1.0f},   {3, 0.5f, 1.0f},    {4, 0.0f, 2.0f},     {5, -1.0f, 1.0f},
                        {17, 0.0f, 0.01f}, {64, 100.0f, 1.0f}, {511, 0.0f, 3.0f},   {512, 0.2f, 1.0f},
                        {1023, 0.0f, 1.0f}, {1024, -3.0f, 5.0f}, {1024, 1000.0f, 0.5f}};
  unsigned seed = 10;
  for (const Case& c : cases) {
    for (bool with_pe : {false, true}) {
      SCOPED_TRACE("n " + std::to_string(c.n) + " offset " + std::to_string(c.offset) + (with_pe ? " pe" : ""));
      const Row r = random_row(c.n, seed++, c.offset, c.spread);
      const float* pe = with_pe ? r.pe.data() : nullptr;
      const std::vector<float> want = scalar_row(r.x, r.norm(), pe);
      // torch: (x - mean) / sqrt(var + eps) * gamma + beta, LeakyReLU, + pe, all in double.
      double mean = 0.0, var = 0.0;
      for (float v : r.x) mean += v;
      mean /= static_cast<double>(c.n);
      for (float v : r.x) var += (v - mean) * (v - mean);
      var /= static_cast<double>(c.n);
      for (std::int64_t k = 0; k < c.n; ++k) {
        const auto i = static_cast<std::size_t>(k);
        double v = (r.x[i] - mean) / std::sqrt(var + 1e-5) * r.gamma[i] + r.beta[i];
        v = v >= 0.0 ? v : 0.2 * v;
        if (with_pe) v += r.pe[i];
        // The float affine map rounds x * scale + shift: relative to the row's offset over its spread.
        const double tolerance = 1e-5 * (1.0 + std::abs(v)) * (1.0 + std::abs(c.offset) / std::max(c.spread, 1e-3f));
        EXPECT_NEAR(want[i], v, tolerance) << "value " << k;
      }
      for (Isa isa : kIsas) {
        if (!t2m::gemv::supports(isa)) continue;
        SCOPED_TRACE(t2m::gemv::isa_name(isa));
        std::vector<float> out(static_cast<std::size_t>(c.n), 5.0f);
        rownorm::norm_leaky(isa, r.x.data(), c.n, r.norm(), pe, out.data());
        for (std::int64_t k = 0; k < c.n; ++k) ASSERT_EQ(bits(out[k]), bits(want[k])) << "value " << k;
      }
    }
  }
}

TEST(RowNormEdges, AConstantRowIsBetaAfterTheLeakyRelu) {
  // Variance 0: the row is its mean. With x a power of two, x * scale and shift = -x * rstd round
  // to opposite values, so x * scale + shift is 0 and y = leaky(beta) on every path.
  Row r = random_row(37, 3, 0.0f, 1.0f);
  std::fill(r.x.begin(), r.x.end(), 2.0f);
  for (Isa isa : kIsas) {
    if (!t2m::gemv::supports(isa)) continue;
    SCOPED_TRACE(t2m::gemv::isa_name(isa));
    std::vector<float> out(37);
    rownorm::norm_leaky(isa, r.x.data(), 37, r.norm(), nullptr, out.data());
    for (std::size_t k = 0; k < out.size(); ++k)
      EXPECT_EQ(out[k], std::max(r.beta[k], r.beta[k] * 0.2f)) << "value " << k;
  }
}

TEST(RowNormEdges, NonFiniteValuesGiveTheSameBitsOnEveryPath) {
  for (float bad : {std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
                    std::numeric_limits<float>::quiet_NaN()}) {
    SCOPED_TRACE(bad);
    Row r = random_row(21, 4, 0.0f, 1.0f);
    r.x[19] = bad;  // in the lanes' tail
    const std::vector<float> want = scalar_row(r.x, r.norm(), r.pe.data());
    EXPECT_TRUE(std::isnan(want[0]));  // the mean and variance are not finite: the row is NaN
    for (Isa isa : kIsas) {
      if (!t2m::gemv::supports(isa)) continue;
      SCOPED_TRACE(t2m::gemv::isa_name(isa));
      std::vector<float> out(21);
      rownorm::norm_leaky(isa, r.x.data(), 21, r.norm(), r.pe.data(), out.data());
      for (std::size_t k = 0; k < out.size(); ++k) ASSERT_EQ(bits(out[k]), bits(want[k])) << "value " << k;
    }
  }
}

}  // namespace
