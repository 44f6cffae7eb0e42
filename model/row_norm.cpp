#include "model/row_norm.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "skeleton/error.h"

namespace t2m::rownorm {

namespace {

// The row each path compiles with its own vector width; always inline, so each copy is vectorised
// for the target of the function it sits in. The four lanes as one vector of doubles (GCC/Clang
// vector extensions: each lane's arithmetic is the scalar one, so the same sums), which the
// compiler does not find in an array of four.
__attribute__((always_inline)) inline void row(const float* x, std::int64_t n, const Norm& ln, const float* pe,
                                               float* y) {
  typedef double Lanes __attribute__((vector_size(4 * sizeof(double))));
  typedef float Floats __attribute__((vector_size(4 * sizeof(float))));
  Lanes sum = {0.0, 0.0, 0.0, 0.0}, squares = {0.0, 0.0, 0.0, 0.0};
  std::int64_t k = 0;
  for (; k + 4 <= n; k += 4) {
    Floats f;
    std::memcpy(&f, x + k, sizeof f);
    const Lanes v = __builtin_convertvector(f, Lanes);
    sum += v;
    squares += v * v;
  }
  for (; k < n; ++k) {
    sum[0] += x[k];
    squares[0] += static_cast<double>(x[k]) * x[k];
  }
  const double count = static_cast<double>(n);
  const double mean = ((sum[0] + sum[1]) + (sum[2] + sum[3])) / count;
  const double variance = ((squares[0] + squares[1]) + (squares[2] + squares[3])) / count - mean * mean;
  const double rstd = 1.0 / std::sqrt(std::max(variance, 0.0) + ln.eps);
  const float scale = static_cast<float>(rstd), shift = static_cast<float>(-mean * rstd);
  const float slope = ln.slope;
  // One pass: the affine map, the LeakyReLU as max(v, v * slope) (slope in (0, 1)), the pe row.
  if (pe != nullptr) {
    for (k = 0; k < n; ++k) {
      const float v = (x[k] * scale + shift) * ln.gamma[k] + ln.beta[k];
      y[k] = std::max(v, v * slope) + pe[k];
    }
  } else {
    for (k = 0; k < n; ++k) {
      const float v = (x[k] * scale + shift) * ln.gamma[k] + ln.beta[k];
      y[k] = std::max(v, v * slope);
    }
  }
}

void row_portable(const float* x, std::int64_t n, const Norm& ln, const float* pe, float* y) { row(x, n, ln, pe, y); }

#if defined(__x86_64__) || defined(__i386__)
// No "fma" in either target: a * b + c must stay two roundings (see the header).
__attribute__((target("avx2"))) void row_avx2(const float* x, std::int64_t n, const Norm& ln, const float* pe,
                                              float* y) {
  row(x, n, ln, pe, y);
}
__attribute__((target("avx512f,avx512dq,avx512vl,avx512bw,avx2"))) void row_avx512(const float* x, std::int64_t n,
                                                                                 const Norm& ln, const float* pe,
                                                                                 float* y) {
  row(x, n, ln, pe, y);
}
#else
// No such paths off x86 (gemv::supports refuses them before any call).
constexpr auto row_avx2 = row_portable;
constexpr auto row_avx512 = row_portable;
#endif

}  // namespace

void norm_leaky(gemv::Isa isa, const float* x, std::int64_t n, const Norm& norm, const float* pe, float* y) {
  if (!gemv::supports(isa))
    fail("", "isa", std::string("the row norm has no ") + gemv::isa_name(isa) + " path on this CPU");
  if (n < 1) fail("", "row norm", std::to_string(n) + " values: give at least one");
  if (x == nullptr || y == nullptr || norm.gamma == nullptr || norm.beta == nullptr) fail("", "row norm", "no data");
  if (!(norm.eps > 0.0)) fail("", "row norm eps", "must be above 0");
  if (!(norm.slope > 0.0f && norm.slope < 1.0f)) fail("", "row norm slope", "must be in (0, 1)");
  switch (isa) {
    case gemv::Isa::kPortable: return row_portable(x, n, norm, pe, y);
    case gemv::Isa::kAvxVnni:  // the AVX2 code (only int8 products differ)
    case gemv::Isa::kAvx2: return row_avx2(x, n, norm, pe, y);
    case gemv::Isa::kAvx512: return row_avx512(x, n, norm, pe, y);
  }
}

void norm_leaky(const float* x, std::int64_t n, const Norm& norm, const float* pe, float* y) {
  norm_leaky(gemv::chosen_isa(), x, n, norm, pe, y);
}

}  // namespace t2m::rownorm
