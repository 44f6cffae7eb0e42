// Every expression below is evaluated in the type and order torch 1.13 evaluates it (float where
// torch computes in float, double where in double), so the results are the same bits on every
// machine. The file is built with -ffp-contract=off (model/runtime/CMakeLists.txt): each fused
// multiply-add of torch's AVX2 build is written out as one (fused_mul_add), and no other product is
// fused. (Each place a product feeds a sum and is not written fused has an exact product, so even a
// compiler that contracted it anyway would give the same bits.)
#include "model/runtime/torch_random.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

// The float arithmetic below must round each operation to float (SSE2, AArch64, ...), not keep
// extended precision as x87 code does.
#if defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD != 0
#error "torch_random.cpp needs float and double operations rounded to their type (FLT_EVAL_METHOD 0)"
#endif

namespace t2m::runtime {
namespace {

constexpr double kPi = 3.14159265358979323846;  // c10::pi<double> and M_PI
// randn is torch::randn: normal_(mean 0, std 1). Kept as torch applies them (`v * std + mean`):
// adding 0 turns a -0 into +0, which a bitwise comparison sees.
constexpr float kMeanF = 0.0f, kStdF = 1.0f;
constexpr double kMean = 0.0, kStd = 1.0;
constexpr std::int64_t kBlock = 16;  // normal_fill's Box-Muller block: pairs (j, j + 8), j < 8
constexpr int kLanes = 8;            // one __m256 of floats

// ---- normal_fill_16_AVX2 (torch's AVX2 capability, and AVX512's, which falls back to it) ----------
// avx_mathfun.h (ATen/native/cpu, after Pommier's sse_mathfun and the Cephes logf/sinf/cosf):
// log256_ps and sincos256_ps operation by operation, on 8 float lanes as the __m256 code does.
// The lanes are GCC vector extensions (also Clang's): plain IEEE arithmetic lane by lane, which the
// compiler maps onto whatever the target has (SSE2, NEON, or scalar code) with the same bits.
//
// torch's AVX2 kernels are compiled by GCC with -mavx2 -mfma, whose _mm256_mul_ps/_mm256_add_ps are
// plain vector arithmetic, and GCC contracted every product that feeds a sum into an FMA (found
// against libtorch 1.13.1: fusing all of them gives torch's bits for 67M draws; unfusing any single
// one whose product is inexact gives differences). The fused_mul_add calls are those contractions;
// where the product is exact (Cephes' DP1 and DP2 times a small integer, e times q2, z times 0.5)
// fused and unfused are the same, and it is written unfused.
//
// Four lanes at a time (the __m256's two halves): 16-byte vectors are what SSE2 and NEON have, so
// the compiler keeps every operation in vector registers.
using F4 = float __attribute__((vector_size(16)));
using U4 = std::uint32_t __attribute__((vector_size(16)));
using I4 = std::int32_t __attribute__((vector_size(16)));
using F2 = float __attribute__((vector_size(8)));
using D2 = double __attribute__((vector_size(16)));
// (Comparisons give 0 or all ones per lane.)

// The bits of `from` as a To of the same size (std::bit_cast, C++20).
template <typename To, typename From>
To bit_as(const From& from) {
  static_assert(sizeof(To) == sizeof(From));
  To to;
  std::memcpy(&to, &from, sizeof to);
  return to;
}

F4 splat(float v) { return F4{v, v, v, v}; }
U4 splat_bits(std::uint32_t v) { return U4{v, v, v, v}; }
D2 low_half(F4 v) { return __builtin_convertvector((F2{v[0], v[1]}), D2); }
D2 high_half(F4 v) { return __builtin_convertvector((F2{v[2], v[3]}), D2); }
F4 join(D2 low, D2 high) {
  const F2 l = __builtin_convertvector(low, F2), h = __builtin_convertvector(high, F2);
  return F4{l[0], l[1], h[0], h[1]};
}

// Each inexact double sum s = p + c rounded to odd instead (the rare case of fused_mul_add below).
D2 round_to_odd(D2 p, D2 c, D2 s) {
  for (int i = 0; i < 2; ++i) {
    const double pv = s[i] - p[i];  // TwoSum (Knuth): s + err == p + c exactly
    const double err = (p[i] - (s[i] - pv)) + (c[i] - pv);
    auto u = bit_as<std::uint64_t>(s[i]);
    if (err != 0.0 && (u & 1) == 0) u = (err > 0.0) == (s[i] > 0.0) ? u + 1 : u - 1;  // away from / toward 0
    s[i] = bit_as<double>(u);
  }
  return s;
}

// Whether a double of s is a float tie: its 29 mantissa bits that a float drops are 1 followed by
// 28 zeros; they are all in the low 32-bit word of the double's bits. Nonzero words where so.
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
constexpr int kLowWord = 1;
#else
constexpr int kLowWord = 0;
#endif
I4 float_ties(D2 s) {
  constexpr std::uint32_t kDropped = (std::uint32_t{1} << 29) - 1, kTie = std::uint32_t{1} << 28;
  U4 keep = {0, 0, 0, 0}, tie = {1, 1, 1, 1};  // the high words never match
  keep[kLowWord] = keep[kLowWord + 2] = kDropped;
  tie[kLowWord] = tie[kLowWord + 2] = kTie;
  return (bit_as<U4>(s) & keep) == tie;
}

bool any_lane(I4 mask) { return (mask[0] | mask[1] | mask[2] | mask[3]) != 0; }

// a * b + c rounded once to float, as the FMA instruction (vfmadd) computes it, without needing
// one. The product of two floats is exact in double (24 + 24 bits < 53), so s = p + c is the exact
// sum rounded once to double, and rounding s to float gives the exact sum's float unless s sits on a
// float tie (double rounding can go wrong nowhere else: no double lies strictly between the exact
// sum and s). There the TwoSum error decides: an inexact s moved one double ulp toward the exact
// sum ("round to odd") rounds to the right float (53 >= 2 * 24 + 2), anywhere. Exact for finite
// operands whose result does not overflow, which is all this file computes. (std::fma would give
// the same bits, but is a libm call per lane without -mfma, and slow software without an FMA unit.)
//
// Ties are rare (about 2^-28 of the sums), so the lanes are first computed the quick way, which
// marks in `doubt` each lane whose sum lands on a tie or near the subnormal floats (whose ties lie
// elsewhere); a computation with any doubt is done again with kExact, which rounds every sum to odd.
template <bool kExact>
F4 fused_mul_add(F4 a, F4 b, F4 c, I4& doubt) {
  const D2 c_low = low_half(c), c_high = high_half(c);
  const D2 p_low = low_half(a) * low_half(b), p_high = high_half(a) * high_half(b);  // exact
  D2 s_low = p_low + c_low, s_high = p_high + c_high;
  if constexpr (kExact) {
    s_low = round_to_odd(p_low, c_low, s_low);
    s_high = round_to_odd(p_high, c_high, s_high);
  }
  const F4 f = join(s_low, s_high);
  if constexpr (!kExact) {
    const I4 tiny = bit_as<I4>(bit_as<U4>(f) & 0x7fffffffu) <= 0x01000000;  // |f| <= 2^-125
    doubt |= float_ties(s_low) | float_ties(s_high) | tiny;
  }
  return f;
}

// The constants are avx_mathfun's: double literals rounded to float, or bit patterns.
constexpr float kSqrtHalf = static_cast<float>(0.707106781186547524);  // cephes_SQRTHF
constexpr float kLogP[9] = {static_cast<float>(7.0376836292E-2),  static_cast<float>(-1.1514610310E-1),
                            static_cast<float>(1.1676998740E-1),  static_cast<float>(-1.2420140846E-1),
                            static_cast<float>(1.4249322787E-1),  static_cast<float>(-1.6668057665E-1),
                            static_cast<float>(2.0000714765E-1),  static_cast<float>(-2.4999993993E-1),
                            static_cast<float>(3.3333331174E-1)};
constexpr float kLogQ1 = static_cast<float>(-2.12194440e-4);
constexpr float kLogQ2 = static_cast<float>(0.693359375);
constexpr std::uint32_t kMinNormPos = 0x00800000u;  // the smallest normal float
constexpr std::uint32_t kInvMantMask = ~0x7f800000u;
constexpr std::uint32_t kSignMask = 0x80000000u;
constexpr std::uint32_t kHalfBits = 0x3f000000u;  // 0.5f
constexpr std::uint32_t kOneBits = 0x3f800000u;   // 1.0f
constexpr float kMinusDP1 = static_cast<float>(-0.78515625);
constexpr float kMinusDP2 = static_cast<float>(-2.4187564849853515625e-4);
constexpr float kMinusDP3 = static_cast<float>(-3.77489497744594108e-8);
constexpr float kSinP0 = static_cast<float>(-1.9515295891E-4);
constexpr float kSinP1 = static_cast<float>(8.3321608736E-3);
constexpr float kSinP2 = static_cast<float>(-1.6666654611E-1);
constexpr float kCosP0 = static_cast<float>(2.443315711809948E-005);
constexpr float kCosP1 = static_cast<float>(-1.388731625493765E-003);
constexpr float kCosP2 = static_cast<float>(4.166664568298827E-002);
constexpr float kFourOverPi = static_cast<float>(1.27323954473516);  // cephes_FOPI

U4 bits(F4 v) { return bit_as<U4>(v); }
F4 floats(U4 v) { return bit_as<F4>(v); }

// log256_ps: NaN (all bits set) for x <= 0; normal_fill only passes (0, 1].
template <bool kExact>
F4 log_avx2(F4 x, I4& doubt) {
  const U4 invalid = bit_as<U4>(x <= 0.0f);  // _CMP_LE_OS: false for NaN
  const F4 min_norm = floats(splat_bits(kMinNormPos));
  const U4 greater = bit_as<U4>(x > min_norm);  // _mm256_max_ps(x, min_norm): x only where greater
  x = floats((bits(x) & greater) | (bits(min_norm) & ~greater));
  U4 exponent = bits(x) >> 23;
  x = floats((bits(x) & kInvMantMask) | kHalfBits);  // the mantissa, in [0.5, 1)
  exponent -= 0x7f;
  F4 e = __builtin_convertvector(bit_as<I4>(exponent), F4);  // _mm256_cvtepi32_ps: exact here
  e = e + 1.0f;
  // if (x < SQRTHF) { e -= 1; x = x + x - 1; } else { x = x - 1; }
  const U4 below = bit_as<U4>(x < kSqrtHalf);
  const F4 tmp = floats(bits(x) & below);
  x = x - 1.0f;
  e = e - floats(kOneBits & below);
  x = x + tmp;
  const F4 z = x * x;
  F4 y = splat(kLogP[0]);
  for (int k = 1; k < 9; ++k) y = fused_mul_add<kExact>(y, x, splat(kLogP[k]), doubt);  // y = y * x + p_k
  y = y * x;
  y = fused_mul_add<kExact>(y, z, e * kLogQ1, doubt);  // y * z + e * q1 (the y * z fused)
  y = y - z * 0.5f;
  x = x + y;
  x = x + e * kLogQ2;
  return floats(bits(x) | invalid);
}

// sincos256_ps (Cephes' reduction by pi/4 and its two polynomials), for 0 <= x < 2^31 pi / 4 (the
// conversion to int below is C's truncation, _mm256_cvttps_epi32's in that range); normal_fill
// passes [0, 2 pi).
template <bool kExact>
void sincos_avx2(F4 x, F4& sine, F4& cosine, I4& doubt) {
  U4 sign_sin = bits(x) & kSignMask;
  x = floats(bits(x) & ~kSignMask);
  F4 y = x * kFourOverPi;
  U4 j = bit_as<U4>(__builtin_convertvector(y, I4));  // _mm256_cvttps_epi32
  j = (j + 1) & ~1u;                                        // j = (j + 1) & ~1
  y = __builtin_convertvector(bit_as<I4>(j), F4);
  const U4 swap_sign_sin = (j & 4) << 29;
  const U4 poly_mask = bit_as<U4>((j & 2) == 0);
  // x = ((x - y * DP1) - y * DP2) - y * DP3, each step fused (only the DP3 product is inexact)
  x = x + y * kMinusDP1;
  x = x + y * kMinusDP2;
  x = fused_mul_add<kExact>(y, splat(kMinusDP3), x, doubt);
  const U4 sign_cos = (~(j - 2) & 4) << 29;
  sign_sin ^= swap_sign_sin;

  const F4 z = x * x;
  F4 yc = splat(kCosP0);  // the cosine polynomial, for 0 <= x <= pi/4
  yc = fused_mul_add<kExact>(yc, z, splat(kCosP1), doubt);
  yc = fused_mul_add<kExact>(yc, z, splat(kCosP2), doubt);
  yc = yc * z;
  const F4 half_z = z * 0.5f;
  yc = fused_mul_add<kExact>(yc, z, -half_z, doubt);  // yc * z - z * 0.5 (the yc * z fused)
  yc = yc + 1.0f;
  F4 ys = splat(kSinP0);  // the sine polynomial
  ys = fused_mul_add<kExact>(ys, z, splat(kSinP1), doubt);
  ys = fused_mul_add<kExact>(ys, z, splat(kSinP2), doubt);
  ys = ys * z;
  ys = fused_mul_add<kExact>(ys, x, x, doubt);

  // Each result picks one polynomial by the mask: with and/andnot, then subtractions and sums.
  const F4 sin2 = floats(poly_mask & bits(ys));
  const F4 sin1 = floats(~poly_mask & bits(yc));
  ys = ys - sin2;
  yc = yc - sin1;
  sine = floats(bits(sin1 + sin2) ^ sign_sin);
  cosine = floats(bits(yc + ys) ^ sign_cos);
}

// normal_fill_16_AVX2: Box-Muller on 16 uniforms, lanes j < 8 giving the radii, j + 8 the angles.
// The angle is a float product by 2 pi rounded to float (_mm256_set1_ps(2.0f * c10::pi<double>)).
// The result is _mm256_fmadd_ps(n, std, mean); with std = 1 the product is exact, so unfused.
// Four lanes of it: the radii from u1, the angles from u2; what fused_mul_add doubted in `doubt`.
template <bool kExact>
void box_muller_4_avx2(F4 u1, F4 u2, F4& n1, F4& n2, I4& doubt) {
  constexpr auto kTwoPiF = static_cast<float>(2.0f * kPi);
  u1 = 1.0f - u1;  // [0, 1) -> (0, 1] for the log
  const F4 minus_two_log = -2.0f * log_avx2<kExact>(u1, doubt);
  F4 radius = {0, 0, 0, 0};
  for (int j = 0; j < 4; ++j) radius[j] = std::sqrt(minus_two_log[j]);  // _mm256_sqrt_ps: correctly rounded
  F4 sine, cosine;
  sincos_avx2<kExact>(kTwoPiF * u2, sine, cosine, doubt);
  n1 = radius * cosine * kStdF + kMeanF;
  n2 = radius * sine * kStdF + kMeanF;
}

void box_muller_16_avx2(float* v) {
  for (int half = 0; half < kLanes; half += 4) {
    F4 u1, u2, n1, n2;
    std::memcpy(&u1, v + half, sizeof u1);
    std::memcpy(&u2, v + kLanes + half, sizeof u2);
    I4 doubt = {0, 0, 0, 0};
    box_muller_4_avx2<false>(u1, u2, n1, n2, doubt);
    if (any_lane(doubt)) [[unlikely]]
      box_muller_4_avx2<true>(u1, u2, n1, n2, doubt);
    std::memcpy(v + half, &n1, sizeof n1);
    std::memcpy(v + kLanes + half, &n2, sizeof n2);
  }
}

// ---- normal_fill_16<float> (torch's DEFAULT capability) ----------------------------------------
// The scalar kernel: glibc's logf, cosf, sinf; `2.0f * M_PI * u2` is a double product (M_PI is a
// double) rounded to float.
void box_muller_16_default(float* v) {
  for (int j = 0; j < kLanes; ++j) {
    const float u1 = 1.0f - v[j];
    const float u2 = v[j + kLanes];
    const float radius = std::sqrt(-2.0f * std::log(u1));
    const auto theta = static_cast<float>(2.0 * kPi * static_cast<double>(u2));
    v[j] = radius * std::cos(theta) * kStdF + kMeanF;
    v[j + kLanes] = radius * std::sin(theta) * kStdF + kMeanF;
  }
}

[[noreturn]] void refuse(const char* function, const std::string& what) {
  throw std::invalid_argument(std::string("TorchCpuGenerator::") + function + ": " + what);
}

}  // namespace

// The reference MT19937 (Matsumoto and Nishimura's mt19937ar.c), which at::mt19937 is.
TorchCpuGenerator::Mt19937::Mt19937(std::uint32_t seed) : index_(kStateSize) {
  state_[0] = seed;
  for (int i = 1; i < kStateSize; ++i)
    state_[i] = 1812433253u * (state_[i - 1] ^ (state_[i - 1] >> 30)) + static_cast<std::uint32_t>(i);
}

// The next 624 words, in three loops so that each can be vectorized: word i mixes words i, i + 1
// and i + 397 (mod 624), the last two already new where they wrapped around.
void TorchCpuGenerator::Mt19937::twist() {
  constexpr int kShift = 397;
  constexpr std::uint32_t kUpper = 0x80000000u, kLower = 0x7fffffffu, kMatrix = 0x9908b0dfu;
  auto mix = [](std::uint32_t upper, std::uint32_t lower, std::uint32_t far) {
    const std::uint32_t y = (upper & kUpper) | (lower & kLower);
    return far ^ (y >> 1) ^ ((0u - (y & 1u)) & kMatrix);
  };
  std::uint32_t* mt = state_.data();
  for (int i = 0; i < kStateSize - kShift; ++i) mt[i] = mix(mt[i], mt[i + 1], mt[i + kShift]);
  for (int i = kStateSize - kShift; i < kStateSize - 1; ++i)
    mt[i] = mix(mt[i], mt[i + 1], mt[i + kShift - kStateSize]);
  mt[kStateSize - 1] = mix(mt[kStateSize - 1], mt[0], mt[kShift - 1]);
  index_ = 0;
}

namespace {
std::uint32_t temper(std::uint32_t y) {
  y ^= y >> 11;
  y ^= (y << 7) & 0x9d2c5680u;
  y ^= (y << 15) & 0xefc60000u;
  return y ^ (y >> 18);
}
constexpr std::uint32_t kLow24 = (1u << 24) - 1;
constexpr float kTwoToMinus24 = 1.0f / static_cast<float>(1u << 24);
}  // namespace

std::uint32_t TorchCpuGenerator::Mt19937::next() {
  if (index_ == kStateSize) twist();
  return temper(state_[static_cast<std::size_t>(index_++)]);
}

// n at::uniform_real_distribution<float>(0, 1) draws (transformation::uniform_real<float>): the low
// 24 bits of one output each, times 2^-24 (exact), tempered straight from the state.
void TorchCpuGenerator::Mt19937::uniform_floats(float* out, std::int64_t n) {
  while (n > 0) {
    if (index_ == kStateSize) twist();
    const int k = static_cast<int>(std::min<std::int64_t>(n, kStateSize - index_));
    const std::uint32_t* words = state_.data() + index_;
    for (int i = 0; i < k; ++i) out[i] = static_cast<float>(temper(words[i]) & kLow24) * kTwoToMinus24;
    index_ += k;
    out += k;
    n -= k;
  }
}

// at::mt19937 keeps the whole 64-bit seed (current_seed()) but fills its state from seed & 0xffffffff.
TorchCpuGenerator::TorchCpuGenerator(std::uint64_t seed) : engine_(static_cast<std::uint32_t>(seed)) {}

// CPUGeneratorImpl::random64: the first 32-bit output is the high half.
std::uint64_t TorchCpuGenerator::random64() {
  const std::uint64_t hi = random();
  const std::uint64_t lo = random();
  return (hi << 32) | lo;
}

// transformation::uniform_real<double>: the low 53 bits of one random64(), times 2^-53 (exact).
double TorchCpuGenerator::uniform_double() {
  constexpr double kScale = 1.0 / static_cast<double>(std::uint64_t{1} << 53);
  return static_cast<double>(random64() & ((std::uint64_t{1} << 53) - 1)) * kScale;
}

// at::normal_distribution<double>: a cached value first; else u1 (the angle) then u2 (the radius),
// the cosine returned and the sine cached.
double TorchCpuGenerator::normal_double() {
  if (cached_normal_) {
    const double v = *cached_normal_;
    cached_normal_.reset();
    return v * kStd + kMean;
  }
  const double u1 = uniform_double();
  const double u2 = uniform_double();
  const double r = std::sqrt(-2.0 * std::log(1.0 - u2));
  const double theta = 2.0 * kPi * u1;
  cached_normal_ = r * std::sin(theta);
  return r * std::cos(theta) * kStd + kMean;
}

void TorchCpuGenerator::randn(float* out, std::int64_t n) { fill_normal(out, n, NormalKernel::kAvx2); }

void TorchCpuGenerator::fill_normal(float* out, std::int64_t n, NormalKernel kernel) {
  if (n < 1) refuse("randn", "argument n must be at least 1, got " + std::to_string(n));
  if (out == nullptr) refuse("randn", "argument out is null");
  if (n < kBlock) {
    // normal_kernel below 16 elements: the serial per-element double path, rounded to float.
    for (std::int64_t i = 0; i < n; ++i) out[i] = static_cast<float>(normal_double());
    return;
  }
  // normal_fill_AVX2 and normal_fill alike: all n uniforms first, then Box-Muller block by block; a
  // partial last block is not done alone: the last 16 values are redrawn (16 fresh uniforms) and
  // transformed again.
  const auto box_muller_16 = [kernel](float* v) {
    if (kernel == NormalKernel::kAvx2)
      box_muller_16_avx2(v);
    else
      box_muller_16_default(v);
  };
  engine_.uniform_floats(out, n);
  for (std::int64_t i = 0; i + kBlock <= n; i += kBlock) box_muller_16(out + i);
  if (n % kBlock != 0) {
    float* last = out + n - kBlock;
    engine_.uniform_floats(last, kBlock);
    box_muller_16(last);
  }
}

std::int64_t TorchCpuGenerator::multinomial_one(const double* p, std::int64_t n) {
  // multinomial_out's checks, made before anything is drawn: max < inf and min >= 0 (so no NaN),
  // and sum != 0.
  if (n < 1) refuse("multinomial_one", "argument n must be at least 1, got " + std::to_string(n));
  if (p == nullptr) refuse("multinomial_one", "argument p is null");
  bool any_positive = false;
  for (std::int64_t i = 0; i < n; ++i) {
    if (!(p[i] >= 0.0) || std::isinf(p[i]))
      refuse("multinomial_one", "argument p has an entry that is negative, infinite or NaN (p[" + std::to_string(i) +
                                    "] = " + std::to_string(p[i]) + ")");
    any_positive = any_positive || p[i] > 0.0;
  }
  if (!any_positive) refuse("multinomial_one", "argument p has no positive entry (its sum is 0)");

  // The no-replacement fast path: q = empty_like(p).exponential_(1) (the serial default kernel,
  // one at::exponential_distribution<double> per entry in order: -1/lambda * log(1 - u)), then
  // argmax(p / q). argmax's order (ArgMaxOps, greater_or_nan): a NaN beats everything and the
  // first NaN stays; otherwise the larger value, and on a tie the lower index. Zero entries give
  // 0 / q = 0 and never win over a positive one; a NaN needs u = 0 exactly (q = -0) on a zero p.
  constexpr double kLambda = 1.0;
  std::int64_t best = 0;
  double best_value = -INFINITY;  // the reduction's identity: (lower_bound, index 0)
  for (std::int64_t i = 0; i < n; ++i) {
    const double u = uniform_double();
    const double q = -1.0 / kLambda * std::log(1.0 - u);
    const double v = p[i] / q;
    if (!std::isnan(best_value) && (std::isnan(v) || v > best_value)) {
      best = i;
      best_value = v;
    }
  }
  return best;
}

}  // namespace t2m::runtime
