// model/vector_math.h: every invalid and edge input first (NaN, infinities, signed zeros, huge
// magnitudes, the clamps, the denormal region), then a table of exact and known values, then a
// sweep of exp's error against the float64 exp, the ranges of sigmoid and tanh, and that a loop
// the compiler vectorises gives the bits of one call at a time.
#include "model/vector_math.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace {

namespace vmath = t2m::vmath;

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kDenormMin = std::numeric_limits<float>::denorm_min();
constexpr float kFloatMin = std::numeric_limits<float>::min();  // the smallest normal
// The promise: within 2 ulp of the exact exp wherever the result is a normal float.
constexpr double kMaxUlps = 2.0;

std::uint32_t bits(float v) {
  std::uint32_t u;
  std::memcpy(&u, &v, sizeof u);
  return u;
}

// |got - exact| in units of the last place of the float nearest exact (a normal float).
double ulps(float got, double exact) {
  const float nearest = static_cast<float>(exact);
  const double ulp = std::ldexp(1.0, std::ilogb(nearest) - std::numeric_limits<float>::digits + 1);
  return std::fabs(static_cast<double>(got) - exact) / ulp;
}

// One call at a time, kept out of any loop the compiler could vectorise.
[[gnu::noinline]] float exp_alone(float x) { return vmath::exp(x); }
[[gnu::noinline]] float sigmoid_alone(float x) { return vmath::sigmoid(x); }
[[gnu::noinline]] float tanh_alone(float x) { return vmath::tanh(x); }

TEST(VectorMathEdges, NaNInGivesNaNOut) {
  EXPECT_TRUE(std::isnan(vmath::exp(kNaN)));
  EXPECT_TRUE(std::isnan(vmath::exp(-kNaN)));
  EXPECT_TRUE(std::isnan(vmath::sigmoid(kNaN)));
  EXPECT_TRUE(std::isnan(vmath::tanh(kNaN)));
}

TEST(VectorMathEdges, InfinitiesSaturateWithoutInf) {
  EXPECT_EQ(vmath::exp(-kInf), 0.0f);
  EXPECT_TRUE(std::isfinite(vmath::exp(kInf)));
  EXPECT_EQ(vmath::exp(kInf), vmath::exp(vmath::kExpMax));
  EXPECT_EQ(vmath::sigmoid(kInf), 1.0f);
  const float low = vmath::sigmoid(-kInf);  // 1 / (1 + exp(kExpMax)): about 4e-39
  EXPECT_GE(low, 0.0f);
  EXPECT_LT(low, kFloatMin);
  EXPECT_EQ(vmath::tanh(kInf), 1.0f);
  EXPECT_EQ(vmath::tanh(-kInf), -1.0f);
}

TEST(VectorMathEdges, SignedZerosGiveExactValues) {
  EXPECT_EQ(vmath::exp(0.0f), 1.0f);
  EXPECT_EQ(vmath::exp(-0.0f), 1.0f);
  EXPECT_EQ(vmath::sigmoid(0.0f), 0.5f);
  EXPECT_EQ(vmath::sigmoid(-0.0f), 0.5f);
  EXPECT_EQ(vmath::tanh(0.0f), 0.0f);
  EXPECT_EQ(vmath::tanh(-0.0f), 0.0f);
}

TEST(VectorMathEdges, HugeMagnitudesSaturate) {
  for (const float big : {100.0f, 1e4f, 1e30f, std::numeric_limits<float>::max()}) {
    EXPECT_EQ(vmath::exp(-big), 0.0f) << big;
    EXPECT_TRUE(std::isfinite(vmath::exp(big))) << big;
    EXPECT_EQ(vmath::exp(big), vmath::exp(vmath::kExpMax)) << big;
    EXPECT_EQ(vmath::sigmoid(big), 1.0f) << big;
    const float low = vmath::sigmoid(-big);
    EXPECT_TRUE(std::isfinite(low)) << big;
    EXPECT_GE(low, 0.0f) << big;
    EXPECT_LT(low, kFloatMin) << big;
    EXPECT_EQ(vmath::tanh(big), 1.0f) << big;
    EXPECT_EQ(vmath::tanh(-big), -1.0f) << big;
  }
}

TEST(VectorMathEdges, ClampsSitAtTheEndsOfTheNormalExponents) {
  // The largest result is finite and 1 + it too (the sigmoid's denominator).
  const float top = vmath::exp(vmath::kExpMax);
  EXPECT_TRUE(std::isfinite(top));
  EXPECT_TRUE(std::isfinite(1.0f + top));
  EXPECT_LE(ulps(top, std::exp(static_cast<double>(vmath::kExpMax))), kMaxUlps);
  EXPECT_EQ(vmath::exp(std::nextafter(vmath::kExpMax, kInf)), top);
  // The smallest input still computed, and the first one below it, which gives 0.
  EXPECT_GT(vmath::exp(vmath::kExpMin), 0.0f);
  EXPECT_EQ(vmath::exp(std::nextafter(vmath::kExpMin, -kInf)), 0.0f);
}

TEST(VectorMathEdges, DenormalInputsGiveOne) {
  for (const float tiny : {kDenormMin, 1e-40f, kFloatMin}) {
    EXPECT_EQ(vmath::exp(tiny), 1.0f) << tiny;
    EXPECT_EQ(vmath::exp(-tiny), 1.0f) << tiny;
  }
}

TEST(VectorMathEdges, DenormalResultsAreWithinTwoOfTheirSteps) {
  // Below exp(x) = FLT_MIN the result loses precision (std::exp's too); kExpMin's 0 below is
  // within FLT_MIN of the exact value.
  for (float x = -103.0f; x < -87.33f; x += 0.001f) {
    const double exact = std::exp(static_cast<double>(x));
    const float got = vmath::exp(x);
    if (x < vmath::kExpMin) {
      EXPECT_EQ(got, 0.0f) << x;
      EXPECT_LT(exact, kFloatMin) << x;
    } else {
      EXPECT_LE(std::fabs(got - exact), 2.0 * kDenormMin) << x;
    }
  }
}

struct ExpCase {
  float x;
  double exact;
};

TEST(VectorMathTable, KnownValues) {
  const ExpCase cases[] = {
      {1.0f, 2.718281828459045},         {-1.0f, 0.36787944117144233},
      {0.5f, 1.6487212707001282},        {-0.5f, 0.6065306597126334},
      {0.34657359f, 1.414213563719889},   // about ln2 / 2, the end of the reduced range
      {0.69314718f, 2.0000000038093086},  // about ln2, where n steps to 1
      {2.0f, 7.38905609893065},          {10.0f, 22026.465794806718},
      {-10.0f, 4.5399929762484854e-05},  {50.0f, 5.184705528587072e+21},
      {80.0f, 5.54062238439351e+34},     {88.0f, 1.6516362549940018e+38},
      {-80.0f, 1.8048513878454153e-35},  {-87.0f, 1.6458114310822737e-38},
  };
  for (const ExpCase& c : cases) {
    const double exact = std::exp(static_cast<double>(c.x));  // exact for the float c.x
    EXPECT_NEAR(exact, c.exact, 1e-8 * c.exact) << c.x;       // the table is the intended input
    EXPECT_LE(ulps(vmath::exp(c.x), exact), kMaxUlps) << c.x;
  }
  EXPECT_EQ(vmath::sigmoid(100.0f), 1.0f);
  EXPECT_NEAR(vmath::sigmoid(1.0f), 0.7310585786300049, 1e-7);
  EXPECT_NEAR(vmath::sigmoid(-3.0f), 0.04742587317756678, 1e-8);
  EXPECT_NEAR(vmath::tanh(0.5f), 0.46211715726000974, 2e-7);
  EXPECT_NEAR(vmath::tanh(-2.0f), -0.9640275800758169, 2e-7);
}

TEST(VectorMathSweep, ExpIsWithinTwoUlpOfTheExactValue) {
  // Every 64th float of each sign from 2^-24 (below which exp rounds to 1) to the end of the normal
  // results: about 8 million points, as many in each binade.
  constexpr std::uint32_t kFrom = 0x33800000u;  // 2^-24
  constexpr std::uint32_t kStride = 64;
  constexpr std::uint32_t kSign = 0x80000000u;
  const float kLowestNormalResult = -87.33f;
  double worst = 0.0, worst_std = 0.0;
  float worst_at = 0.0f;
  for (const float end : {kLowestNormalResult, vmath::kExpMax}) {
    for (std::uint32_t u = kFrom;; u += kStride) {
      float x;
      const std::uint32_t signed_u = end < 0.0f ? (u | kSign) : u;
      std::memcpy(&x, &signed_u, sizeof x);
      if (std::fabs(x) > std::fabs(end)) break;
      const double exact = std::exp(static_cast<double>(x));
      const double e = ulps(vmath::exp(x), exact);
      if (e > worst) {
        worst = e;
        worst_at = x;
      }
      worst_std = std::max(worst_std, ulps(std::exp(x), exact));
    }
  }
  RecordProperty("max_ulps", std::to_string(worst));
  std::printf("vmath::exp: max %.3f ulp (at %.9g); std::exp: max %.3f ulp\n", worst, worst_at, worst_std);
  EXPECT_LE(worst, kMaxUlps) << "at " << worst_at;
}

TEST(VectorMathSweep, SigmoidAndTanhStayInRangeAndNearTheExactValues) {
  double worst_sigmoid = 0.0, worst_tanh = 0.0;
  for (float x = -200.0f; x <= 200.0f; x += 0.0037f) {
    const float s = vmath::sigmoid(x), t = vmath::tanh(x);
    ASSERT_TRUE(std::isfinite(s) && s >= 0.0f && s <= 1.0f) << x << " " << s;
    ASSERT_TRUE(std::isfinite(t) && t >= -1.0f && t <= 1.0f) << x << " " << t;
    const double xd = x;
    worst_sigmoid = std::max(worst_sigmoid, std::fabs(s - 1.0 / (1.0 + std::exp(-xd))));
    worst_tanh = std::max(worst_tanh, std::fabs(t - std::tanh(xd)));
  }
  std::printf("vmath::sigmoid: max abs error %.3g; vmath::tanh: %.3g\n", worst_sigmoid, worst_tanh);
  // Absolute errors: a few roundings of values at most 1 (2 / (1 + e) next to 1 for tanh).
  EXPECT_LE(worst_sigmoid, 1.2e-7);
  EXPECT_LE(worst_tanh, 2.5e-7);
}

TEST(VectorMathSweep, AVectorisedLoopGivesTheBitsOfOneCallAtATime) {
  // Values over every range the clamps split, and a length the vectors do not divide, so the loop
  // has a remainder.
  std::vector<float> x;
  for (float v = -120.0f; v <= 120.0f; v += 0.0173f) x.push_back(v);
  x.push_back(kNaN);
  while (x.size() % 8 != 7) x.push_back(0.25f);
  std::vector<float> e(x.size()), s(x.size()), t(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) e[i] = vmath::exp(x[i]);
  for (std::size_t i = 0; i < x.size(); ++i) s[i] = vmath::sigmoid(x[i]);
  for (std::size_t i = 0; i < x.size(); ++i) t[i] = vmath::tanh(x[i]);
  for (std::size_t i = 0; i < x.size(); ++i) {
    ASSERT_EQ(bits(e[i]), bits(exp_alone(x[i]))) << x[i];
    ASSERT_EQ(bits(s[i]), bits(sigmoid_alone(x[i]))) << x[i];
    ASSERT_EQ(bits(t[i]), bits(tanh_alone(x[i]))) << x[i];
  }
}

}  // namespace
