// exp, sigmoid and tanh of single floats written so that a loop calling them vectorises: the
// GRU gates of the step loop and the bidirectional GRU. Torch-free, header-only.
//
// Bit-exactness: only +, -, *, / on floats, compares and integer bit manipulation, no libm call,
// so every lane and the scalar remainder of a vectorised loop round alike and the bits do not
// depend on the machine. That holds as long as a * b + c is not contracted into an FMA: include
// this from units compiled without -mfma (the default x86-64 flags) or with -ffp-contract=off,
// never with -ffast-math.
#pragma once

#include <cstdint>
#include <cstring>

namespace t2m::vmath {

namespace detail {

inline std::uint32_t bits_of(float v) {
  std::uint32_t u;
  std::memcpy(&u, &v, sizeof u);
  return u;
}

inline float float_of(std::uint32_t u) {
  float v;
  std::memcpy(&v, &u, sizeof v);
  return v;
}

// cond ? if_set : otherwise as bit operations on a mask. GCC turns a float ?: here into branches
// (it folds the exp of the clamp's constant into one arm) and, under the default trapping math,
// then will not execute both arms, which stops the vectorising of the whole loop; the masks it
// keeps as packed compares, ands and ors. NaN in cond's compare is false.
inline float select(bool cond, float if_set, float otherwise) {
  const std::uint32_t mask = 0u - static_cast<std::uint32_t>(cond);
  return float_of((bits_of(if_set) & mask) | (bits_of(otherwise) & ~mask));
}

constexpr float kLog2e = 1.44269502f;
// 1.5 * 2^23: adding it rounds a float of magnitude below 2^22 to an integer (round to nearest
// even, the current mode) and leaves that integer in the low mantissa bits.
constexpr float kRoundMagic = 12582912.0f;
constexpr std::uint32_t kRoundMagicBits = 0x4B400000u;
// ln 2 = kLn2High + kLn2Low (Cody-Waite): kLn2High has 16 significant bits, so n * kLn2High is
// exact for |n| <= 256 and x - n * kLn2High is exact; the rounding is left to the small low part.
constexpr float kLn2High = 0.693145751953125f;
constexpr float kLn2Low = 1.42860677e-6f;
// exp(r) = 1 + r + r^2 q(r) on [-ln2/2, ln2/2]: q of degree 4, minimax in the relative error of
// exp (Remez, relative error 3.1e-9 before rounding, far below float's 6e-8).
constexpr float kExpQ0 = 0.49999994f;
constexpr float kExpQ1 = 0.166665211f;
constexpr float kExpQ2 = 0.0416683890f;
constexpr float kExpQ3 = 0.00836871006f;
constexpr float kExpQ4 = 0.00138146128f;
constexpr std::uint32_t kExponentBias = 127;
constexpr int kMantissaBits = 23;

}  // namespace detail

// The largest input whose 2^n still has a normal exponent (n = 127); larger inputs give exp of
// this, about 2.4e38: finite, so 1 + exp stays finite and a sigmoid saturates to 0 without inf.
constexpr float kExpMax = 88.3762589f;
// The smallest input with n >= -126; exp of anything below is 0 (std::exp's is a denormal below
// 8.3e-39 there, which no gate can tell from 0).
constexpr float kExpMin = -87.6831207f;

// e^x within 1 ulp of the exact value where that is a normal float (tests/vector_math_test.cpp
// measures 0.96; std::exp 0.50); NaN gives NaN, +inf kExpMax's value, -inf 0.
inline float exp(float x) {
  using namespace detail;
  // NaN passes the clamp (a compare with NaN is false), and NaN stays NaN through the rest.
  const float clamped = select(x > kExpMax, kExpMax, x);
  const float shifted = clamped * kLog2e + kRoundMagic;
  const float n = shifted - kRoundMagic;  // round(x log2 e)
  const float r = (clamped - n * kLn2High) - n * kLn2Low;
  float q = kExpQ4;
  q = q * r + kExpQ3;
  q = q * r + kExpQ2;
  q = q * r + kExpQ1;
  q = q * r + kExpQ0;
  const float e_r = (q * (r * r) + r) + 1.0f;
  // 2^n: n + 127 in the exponent bits. Unsigned, so the wrap for inputs below kExpMin (masked
  // below) is defined.
  const std::uint32_t n_bits = bits_of(shifted) - kRoundMagicBits;
  const float scale = float_of((n_bits + kExponentBias) << kMantissaBits);
  const float e = e_r * scale;
  return select(clamped < kExpMin, 0.0f, e);
}

// 1 / (1 + e^-x): in [0, 1], 0.5 at 0, NaN for NaN.
inline float sigmoid(float x) { return 1.0f / (1.0f + vmath::exp(-x)); }

// tanh x as 2 / (1 + e^-2x) - 1, one exp: in [-1, 1], NaN for NaN. Absolute error about 1e-7 (the
// rounding of 2 / (1 + e) next to 1), no relative accuracy near 0.
inline float tanh(float x) { return 2.0f / (1.0f + vmath::exp(-2.0f * x)) - 1.0f; }

}  // namespace t2m::vmath
