#include "model/batched_gemv.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <type_traits>
#include <utility>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define T2M_GEMV_X86 1
// GCC 12's AVX-512 intrinsics pass _mm512_undefined_*() as the merge source of unmasked
// operations, which -W(maybe-)uninitialized reports wherever they are inlined: a false alarm.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#endif

#include "model/safetensors.h"
#include "model/unrolled.h"
#include "skeleton/error.h"

namespace t2m::gemv {

const char* weight_type_name(WeightType type) {
  switch (type) {
    case WeightType::kF32: return "f32";
    case WeightType::kF16: return "f16";
    case WeightType::kI8: return "i8";
    case WeightType::kBF16: return "bf16";
  }
  return "?";
}

const char* isa_name(Isa isa) {
  switch (isa) {
    case Isa::kPortable: return "portable";
    case Isa::kAvx2: return "avx2";
    case Isa::kAvxVnni: return "avxvnni";
    case Isa::kAvx512: return "avx512";
  }
  return "?";
}

std::uint16_t float_to_bf16(float x) {
  std::uint32_t u;
  std::memcpy(&u, &x, sizeof u);
  if ((u & 0x7fffffffu) > 0x7f800000u) return static_cast<std::uint16_t>((u >> 16) | 0x40u);  // quiet NaN
  u += 0x7fffu + ((u >> 16) & 1u);
  return static_cast<std::uint16_t>(u >> 16);
}

float bf16_to_float(std::uint16_t h) {
  const std::uint32_t u = static_cast<std::uint32_t>(h) << 16;
  float x;
  std::memcpy(&x, &u, sizeof x);
  return x;
}

void round_bf16_input(const float* x, std::int64_t x_stride, std::int64_t batch, std::int64_t cols, float* out) {
  for (std::int64_t s = 0; s < batch; ++s)
    for (std::int64_t k = 0; k < cols; ++k) out[s * cols + k] = bf16_to_float(float_to_bf16(x[s * x_stride + k]));
}

Weights PackedWeights::view() const {
  Weights w;
  w.type = type;
  w.rows = rows;
  w.cols = cols;
  w.data = type == WeightType::kF32 ? static_cast<const void*>(f32.data())
           : type == WeightType::kI8 ? static_cast<const void*>(i8.data())
                                     : static_cast<const void*>(f16.data());
  w.row_scale = type == WeightType::kI8 ? row_scale.data() : nullptr;
  w.row_sum = type == WeightType::kI8 ? row_sum.data() : nullptr;
  w.bias = bias.empty() ? nullptr : bias.data();
  return w;
}

PackedWeights pack(const float* weights, const float* bias, std::int64_t rows, std::int64_t cols, WeightType type,
                   const std::string& source) {
  check_weights(source, weights, rows, cols);
  PackedWeights p;
  p.type = type;
  p.rows = rows;
  p.cols = cols;
  const std::size_t n = static_cast<std::size_t>(rows * cols);
  if (bias != nullptr) p.bias.assign(bias, bias + rows);
  switch (type) {
    case WeightType::kF32:
      p.f32.assign(weights, weights + n);
      break;
    case WeightType::kF16:
      p.f16.resize(n);
      for (std::size_t i = 0; i < n; ++i) p.f16[i] = safetensors::float_to_half(weights[i]);
      break;
    case WeightType::kBF16:
      p.f16.resize(n);
      for (std::size_t i = 0; i < n; ++i) p.f16[i] = float_to_bf16(weights[i]);
      break;
    case WeightType::kI8: {
      const Int8Layout layout{rows, cols};
      p.i8.assign(static_cast<std::size_t>(layout.bytes()), std::int8_t{0});
      p.row_scale.resize(static_cast<std::size_t>(rows));
      p.row_sum.resize(static_cast<std::size_t>(rows));
      for (std::int64_t r = 0; r < rows; ++r) {
        const float* row = weights + r * cols;
        float peak = 0.0f;
        for (std::int64_t k = 0; k < cols; ++k) peak = std::max(peak, std::fabs(row[k]));
        const float scale = peak > 0.0f ? peak / 127.0f : 1.0f;
        p.row_scale[static_cast<std::size_t>(r)] = scale;
        std::int64_t sum = 0;
        for (std::int64_t k = 0; k < cols; ++k) {
          const float q = std::nearbyint(row[k] / scale);
          const auto v = static_cast<std::int8_t>(std::clamp(q, -127.0f, 127.0f));
          p.i8[static_cast<std::size_t>(layout.index(r, k))] = v;
          sum += v;
        }
        if (sum > std::numeric_limits<std::int32_t>::max() || sum < std::numeric_limits<std::int32_t>::min())
          fail(source, "shape", std::to_string(cols) + " columns are too many for int8 weights");
        p.row_sum[static_cast<std::size_t>(r)] = static_cast<std::int32_t>(sum);
      }
      break;
    }
  }
  return p;
}

void Job::validate(const std::string& source) const {
  const Weights& w = weights;
  if (w.rows < 1 || w.cols < 1) fail(source, "weights", "needs at least one row and one column");
  if (w.data == nullptr) fail(source, "weights", "no data");
  if (w.type == WeightType::kI8 && w.row_scale == nullptr) fail(source, "row_scale", "int8 weights need row scales");
  if (w.type == WeightType::kI8 && w.row_sum == nullptr) fail(source, "row_sum", "int8 weights need row sums");
  if ((xq.q == nullptr) != (xq.scale == nullptr)) fail(source, "xq", "a rounded input needs both its values and its scales");
  if (xq.q != nullptr && w.type != WeightType::kI8) fail(source, "xq", "a rounded input is for int8 weights only");
  if (xr != nullptr && w.type != WeightType::kBF16) fail(source, "xr", "a bfloat16-rounded input is for bfloat16 weights only");
  check_product(source, w.rows, w.cols, row_begin, row_end, batch, "batch", x, x_stride, y, y_stride);
}

void check_weights(const std::string& source, const float* weights, std::int64_t rows, std::int64_t cols) {
  if (rows < 1 || cols < 1) fail(source, "shape", "the weights need at least one row and one column");
  if (weights == nullptr) fail(source, "weights", "no data");
  const std::size_t n = static_cast<std::size_t>(rows * cols);
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(weights[i]))
      fail(source, "weights", "non-finite value at row " + std::to_string(i / static_cast<std::size_t>(cols)) +
                                  ", column " + std::to_string(i % static_cast<std::size_t>(cols)));
}

void check_product(const std::string& source, std::int64_t rows, std::int64_t cols, std::int64_t row_begin,
                   std::int64_t row_end, std::int64_t inputs, const char* inputs_field, const float* x,
                   std::int64_t x_stride, const float* y, std::int64_t y_stride) {
  if (row_begin < 0 || row_end > rows || row_begin >= row_end)
    fail(source, "rows", "[" + std::to_string(row_begin) + ", " + std::to_string(row_end) +
                             ") is not a non-empty range of the " + std::to_string(rows) + " rows");
  if (inputs < 1) fail(source, inputs_field, "needs at least one input");
  if (x == nullptr) fail(source, "x", "no input");
  if (y == nullptr) fail(source, "y", "no output");
  if (inputs > 1 && x_stride < cols)
    fail(source, "x_stride", std::to_string(x_stride) + " is shorter than a row of " + std::to_string(cols));
  if (inputs > 1 && y_stride < row_end)
    fail(source, "y_stride", std::to_string(y_stride) + " is shorter than the " + std::to_string(row_end) +
                                 " outputs it must hold");
}

namespace {

constexpr std::int64_t kLanes = 8;
constexpr std::int64_t kStep = 2 * kLanes;  // columns per iteration: two accumulators

float weight_at(const Weights& w, std::int64_t index) {
  switch (w.type) {
    case WeightType::kF32: return static_cast<const float*>(w.data)[index];
    case WeightType::kF16: return safetensors::half_to_float(static_cast<const std::uint16_t*>(w.data)[index]);
    case WeightType::kBF16: return bf16_to_float(static_cast<const std::uint16_t*>(w.data)[index]);
    case WeightType::kI8: break;  // the integer path (below)
  }
  return 0.0f;
}

// The fixed order's last part, shared by both paths: tail columns, bias (float weights).
float tail_sum(const Weights& w, std::int64_t r, float sum, const float* x) {
  const std::int64_t cols = w.cols, body = cols - cols % kStep;
  for (std::int64_t k = body; k < cols; ++k) sum = std::fma(weight_at(w, r * cols + k), x[k], sum);
  return sum;
}
// Inline, the tail out of line: the kernels call this once per row and sample, and the step loop's
// layers have no tail (their widths are multiples of 16).
inline float finish_row(const Weights& w, std::int64_t r, float sum, const float* x) {
  if (w.cols % kStep != 0) sum = tail_sum(w, r, sum, x);
  if (w.bias != nullptr) sum += w.bias[r];
  return sum;
}

// ---- int8: integer products --------------------------------------------------------------------
// Each sample's input is rounded to int16 against its own peak (max |x| -> 32767), so a product of
// int8 weights and the input is a sum of integer products: exact, in any order, on any ISA. int32
constexpr std::int64_t kInputPeak = 32767;

// One input value rounded: nearest even of x * (32767 / peak), held within +-32767.
inline std::int16_t round_input(float x, float inv) {
  const float v = std::nearbyint(x * inv);
  return static_cast<std::int16_t>(std::clamp(v, -static_cast<float>(kInputPeak), static_cast<float>(kInputPeak)));
}

// q = round(x * 32767 / peak); returns the input scale peak / 32767, 0 for a zero input and NaN
// for a non-finite one (q is then all 0 and every output NaN, as a float product would be).
float quantize_portable(const float* x, std::int64_t cols, std::int16_t* q) {
  float peak = 0.0f;
  bool finite = true;
  for (std::int64_t k = 0; k < cols; ++k) {
    finite = finite && std::isfinite(x[k]);
    peak = std::max(peak, std::fabs(x[k]));
  }
  if (!finite || peak == 0.0f) {
    std::fill(q, q + cols, std::int16_t{0});
    return finite ? 0.0f : std::numeric_limits<float>::quiet_NaN();
  }
  const float inv = static_cast<float>(kInputPeak) / peak;
  for (std::int64_t k = 0; k < cols; ++k) q[k] = round_input(x[k], inv);
  return peak / static_cast<float>(kInputPeak);
}

// A row's exact integer sum, then the scales and the bias (the order every path keeps).
inline float finish_int(const Weights& w, std::int64_t r, std::int64_t sum, float x_scale) {
  float v = static_cast<float>(sum) * w.row_scale[r] * x_scale;
  if (w.bias != nullptr) v += w.bias[r];
  return v;
}

// One sample's planes (QuantizedInput::planes) from its rounded values, columns [from, padded).
void split_planes_from(const std::int16_t* q, std::int64_t cols, std::int64_t from, std::uint8_t* planes) {
  const std::int64_t padded = input_plane_bytes(cols) / 2;
  for (std::int64_t k = from; k < padded; ++k) {
    const auto u = static_cast<std::uint16_t>((k < cols ? q[k] : 0) + 32768);
    planes[k] = static_cast<std::uint8_t>(u & 0xFFu);
    planes[padded + k] = static_cast<std::uint8_t>(u >> 8);
  }
}
void split_planes(const std::int16_t* q, std::int64_t cols, std::uint8_t* planes) { split_planes_from(q, cols, 0, planes); }

// The job's rounded inputs: given, or rounded here into a per-thread buffer reused between jobs.
// With a `split` function, the planes too (split here from q when the job was given q alone).
using SplitPlanes = void (*)(const std::int16_t* q, std::int64_t cols, std::uint8_t* planes);
template <typename Quantize>
QuantizedInput quantized_inputs(const Job& j, Quantize quantize, SplitPlanes split_one = nullptr) {
  const std::int64_t cols = j.weights.cols, plane = input_plane_bytes(cols);
  thread_local std::vector<std::int16_t> q;
  thread_local std::vector<float> scale;
  thread_local std::vector<std::uint8_t> split;
  QuantizedInput in = j.xq;
  if (in.q == nullptr) {
    q.resize(static_cast<std::size_t>(j.batch * cols));
    scale.resize(static_cast<std::size_t>(j.batch));
    for (std::int64_t s = 0; s < j.batch; ++s)
      scale[static_cast<std::size_t>(s)] = quantize(j.x + s * j.x_stride, cols, q.data() + s * cols);
    in = {q.data(), scale.data(), nullptr};
  }
  if (split_one != nullptr && in.planes == nullptr) {
    split.resize(static_cast<std::size_t>(j.batch * plane));
    for (std::int64_t s = 0; s < j.batch; ++s) split_one(in.q + s * cols, cols, split.data() + s * plane);
    in.planes = split.data();
  }
  return in;
}

void run_portable_int8(const Job& j) {
  const Weights& w = j.weights;
  const QuantizedInput in = quantized_inputs(j, quantize_portable);
  const auto* data = static_cast<const std::int8_t*>(w.data);
  const Int8Layout layout{w.rows, w.cols};
  for (std::int64_t s = 0; s < j.batch; ++s) {
    const std::int16_t* q = in.q + s * w.cols;
    for (std::int64_t r = j.row_begin; r < j.row_end; ++r) {
      std::int64_t sum = 0;
      for (std::int64_t k = 0; k < w.cols; ++k) sum += std::int64_t{data[layout.index(r, k)]} * q[k];
      j.y[s * j.y_stride + r] = finish_int(w, r, sum, in.scale[s]);
    }
  }
}

// The job's input as the kernels read it: x itself, or for bfloat16 weights x rounded to bfloat16
// (given, or rounded here into a per-thread buffer). Returns the input and sets its stride.
const float* float_inputs(const Job& j, std::int64_t& stride) {
  stride = j.x_stride;
  if (j.weights.type != WeightType::kBF16) return j.x;
  stride = j.weights.cols;
  if (j.xr != nullptr) return j.xr;
  thread_local std::vector<float> rounded;
  rounded.resize(static_cast<std::size_t>(j.batch * j.weights.cols));
  round_bf16_input(j.x, j.x_stride, j.batch, j.weights.cols, rounded.data());
  return rounded.data();
}

// The same arithmetic one lane at a time (CPUs without AVX2, and the tests' reference).
void run_portable(const Job& j) {
  const Weights& w = j.weights;
  if (w.type == WeightType::kI8) return run_portable_int8(j);
  const std::int64_t body = w.cols - w.cols % kStep;
  std::int64_t x_stride = 0;
  const float* xs = float_inputs(j, x_stride);
  for (std::int64_t s = 0; s < j.batch; ++s) {
    const float* x = xs + s * x_stride;
    float* y = j.y + s * j.y_stride;
    for (std::int64_t r = j.row_begin; r < j.row_end; ++r) {
      float acc[2][kLanes] = {};
      const std::int64_t base = r * w.cols;
      for (std::int64_t k = 0; k < body; k += kStep)
        for (int a = 0; a < 2; ++a)
          for (std::int64_t l = 0; l < kLanes; ++l) {
            const std::int64_t c = k + a * kLanes + l;
            acc[a][l] = std::fma(weight_at(w, base + c), x[c], acc[a][l]);
          }
      float v[kLanes];
      for (std::int64_t l = 0; l < kLanes; ++l) v[l] = acc[0][l] + acc[1][l];
      float u[4];
      for (int l = 0; l < 4; ++l) u[l] = v[l] + v[l + 4];
      const float sum = (u[0] + u[2]) + (u[1] + u[3]);
      y[r] = finish_row(w, r, sum, x);
    }
  }
}

#ifdef T2M_GEMV_X86

#define T2M_AVX2 __attribute__((target("avx2,fma,f16c")))

template <WeightType T>
T2M_AVX2 inline __m256 load8(const void* data, std::int64_t index) {
  if constexpr (T == WeightType::kF32) {
    return _mm256_loadu_ps(static_cast<const float*>(data) + index);
  } else if constexpr (T == WeightType::kBF16) {
    const __m128i h = _mm_loadu_si128(reinterpret_cast<const __m128i*>(static_cast<const std::uint16_t*>(data) + index));
    return _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_cvtepu16_epi32(h), 16));
  } else {
    static_assert(T == WeightType::kF16, "int8 weights take the integer path");
    return _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(static_cast<const std::uint16_t*>(data) + index)));
  }
}

// (acc0 + acc1) summed lanes 0-3 with 4-7, then 0-1 with 2-3, then 0 with 1: the portable order.
T2M_AVX2 inline float reduce(__m256 acc0, __m256 acc1) {
  const __m256 v = _mm256_add_ps(acc0, acc1);
  const __m128 u = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  const __m128 p = _mm_add_ps(u, _mm_movehl_ps(u, u));
  return _mm_cvtss_f32(_mm_add_ss(p, _mm_shuffle_ps(p, p, 1)));
}

// A one-row tile (4 samples) reads its weights as one stream, which the hardware prefetcher alone
// did not keep at the memory's rate: 4 KB ahead, fp32 x 4 motions took 72-76 ms against 82-87 on
// Zen 5 with the AVX-512 tile (1 KB ahead: 77; 8 KB: 73-77), 72-73 against 77-80 with the AVX2
// one (T2M_ISA=avx2, the same machine). A tile of several rows in half precision (fp16, bf16)
// prefetches the same columns of the next tile's rows: their widening holds the loads back, and
// without it 1 motion took 32-35 ms against 25-27 (fp16) and 27-31 against 24-26 (bf16) on Zen 5,
// both paths alike. fp32's tiles of several rows move no faster with it (measured), and int8's
// prefetch each row 4 KB ahead (below).
constexpr std::int64_t kPrefetchAhead = 4096;
// AVX-512's one-row tile also asks for the line 16 KB ahead into L2, so that the 4 KB prefetch
// finds it there: each core then keeps more of the stream in flight than its L1 misses allow.
// fp32 x 4 motions 66-69 -> 60-61 ms on Zen 5 (8, 24 and 32 KB, or into L3, 60-63; into L2 alone
// at 8 KB, without the 4 KB one, slower than either); 1 motion, already under its bound, and the
// other precisions unchanged. The AVX2 tile (T2M_ISA=avx2 on the same machine) gained nothing in
// fp32 and lost 5 % in fp16 x 4 (its one-row tile there), so it keeps the one prefetch.
constexpr std::int64_t kPrefetchL2Ahead = 16384;
template <WeightType T>
constexpr std::int64_t kWeightBytes = T == WeightType::kF32 ? 4 : 2;

// R rows x S samples at once: 2*R*S accumulators stay in the 16 registers for R*S <= 4. Each weight
// vector is loaded once and used for the S samples.
template <WeightType T, int R, int S>
T2M_AVX2 void tile(const Weights& w, std::int64_t r0, const float* x, std::int64_t x_stride, float* y,
                   std::int64_t y_stride) {
  const std::int64_t cols = w.cols, body = cols - cols % kStep;
  __m256 acc[R][S][2];
  for (int r = 0; r < R; ++r)
    for (int s = 0; s < S; ++s) acc[r][s][0] = acc[r][s][1] = _mm256_setzero_ps();
  for (std::int64_t k = 0; k < body; k += kStep) {
    for (int r = 0; r < R; ++r) {
      if constexpr (R == 1)
        _mm_prefetch(static_cast<const char*>(w.data) + ((r0 + r) * cols + k) * kWeightBytes<T> + kPrefetchAhead,
                     _MM_HINT_T0);
      else if constexpr (T != WeightType::kF32)
        _mm_prefetch(static_cast<const char*>(w.data) + ((r0 + R + r) * cols + k) * kWeightBytes<T>, _MM_HINT_T0);
      const __m256 w0 = load8<T>(w.data, (r0 + r) * cols + k);
      const __m256 w1 = load8<T>(w.data, (r0 + r) * cols + k + kLanes);
      for (int s = 0; s < S; ++s) {
        const float* xs = x + s * x_stride + k;
        acc[r][s][0] = _mm256_fmadd_ps(w0, _mm256_loadu_ps(xs), acc[r][s][0]);
        acc[r][s][1] = _mm256_fmadd_ps(w1, _mm256_loadu_ps(xs + kLanes), acc[r][s][1]);
      }
    }
  }
  for (int r = 0; r < R; ++r)
    for (int s = 0; s < S; ++s)
      y[s * y_stride + r0 + r] = finish_row(w, r0 + r, reduce(acc[r][s][0], acc[r][s][1]), x + s * x_stride);
}

// Rows in tiles of R for S samples, the last rows one at a time.
template <WeightType T, int R, int S>
T2M_AVX2 void rows_of(const Job& j, const float* xs, std::int64_t x_stride, std::int64_t s0) {
  const float* x = xs + s0 * x_stride;
  float* y = j.y + s0 * j.y_stride;
  std::int64_t r = j.row_begin;
  for (; r + R <= j.row_end; r += R) tile<T, R, S>(j.weights, r, x, x_stride, y, j.y_stride);
  for (; r < j.row_end; ++r) tile<T, 1, S>(j.weights, r, x, x_stride, y, j.y_stride);
}

// The rounding of quantize_portable, 8 inputs at a time (cvtps rounds to nearest even, as
// nearbyint does in the default mode).
T2M_AVX2 float quantize_avx2(const float* x, std::int64_t cols, std::int16_t* q) {
  const __m256 sign = _mm256_set1_ps(-0.0f), zero = _mm256_setzero_ps();
  __m256 peak8 = zero, bad8 = zero;  // bad8 sums x * 0: NaN once any x is infinite or NaN
  std::int64_t k = 0;
  for (; k + kLanes <= cols; k += kLanes) {
    const __m256 v = _mm256_loadu_ps(x + k);
    peak8 = _mm256_max_ps(peak8, _mm256_andnot_ps(sign, v));
    bad8 = _mm256_add_ps(bad8, _mm256_mul_ps(v, zero));
  }
  float peaks[kLanes], bads[kLanes];
  _mm256_storeu_ps(peaks, peak8);
  _mm256_storeu_ps(bads, bad8);
  float peak = 0.0f;
  bool finite = true;
  for (std::int64_t l = 0; l < kLanes; ++l) {
    peak = std::max(peak, peaks[l]);
    finite = finite && bads[l] == 0.0f;
  }
  for (; k < cols; ++k) {
    finite = finite && std::isfinite(x[k]);
    peak = std::max(peak, std::fabs(x[k]));
  }
  if (!finite || peak == 0.0f) return quantize_portable(x, cols, q);
  const float inv = static_cast<float>(kInputPeak) / peak;
  const __m256 inv8 = _mm256_set1_ps(inv);
  const __m256i hi = _mm256_set1_epi32(kInputPeak), lo = _mm256_set1_epi32(-kInputPeak);
  k = 0;
  for (; k + 2 * kLanes <= cols; k += 2 * kLanes) {
    __m256i a = _mm256_cvtps_epi32(_mm256_mul_ps(_mm256_loadu_ps(x + k), inv8));
    __m256i b = _mm256_cvtps_epi32(_mm256_mul_ps(_mm256_loadu_ps(x + k + kLanes), inv8));
    a = _mm256_max_epi32(_mm256_min_epi32(a, hi), lo);
    b = _mm256_max_epi32(_mm256_min_epi32(b, hi), lo);
    // packs works within 128-bit lanes: restore the order with a 64-bit permute.
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(q + k), _mm256_permute4x64_epi64(_mm256_packs_epi32(a, b), 0xD8));
  }
  for (; k < cols; ++k) q[k] = round_input(x[k], inv);
  return peak / static_cast<float>(kInputPeak);
}

// A lane of vpmaddwd takes 2 products a group of 4 columns: 256 groups (1024 columns) are at most
// 512 products of 127 * 32767 < 2^31, then go into int64.
constexpr std::int64_t kAvx2GroupsPerChunk = 256;

// Four exact int64 sums as floats, static_cast<float>'s one rounding: below 2^51 in magnitude
// (every row's sum: cols * 127 * 65535 at most) an int64 added to the bits of 1.5 * 2^52 is that
// double plus the integer, exactly, and the double's conversion is the only rounding. AVX2 has no
// int64 -> float instruction.
T2M_AVX2 inline __m128 int64_to_float(__m256i v) {
  const __m256i magic_bits = _mm256_set1_epi64x(0x4338000000000000LL);
  const __m256d magic = _mm256_castsi256_pd(magic_bits);
  return _mm256_cvtpd_ps(_mm256_sub_pd(_mm256_castsi256_pd(_mm256_add_epi64(v, magic_bits)), magic));
}

// Rows [row_begin, row_end) of one 16-row block from S samples' exact sums (sums[s][row - the
// block's first]; with `offset`, sums of W.u, u = q + 32768, from which 32768 sum(W) is taken):
// finish_int's float(sum) * row scale * input scale + bias, 8 rows at a time where all 8 are asked
// for (the scalar loop was 5 % of int8 x 4 motions on the AVX2 path).
template <int S>
T2M_AVX2 void finish_block_avx2(const Weights& w, std::int64_t block, const std::int64_t (&sums)[S][16], bool offset,
                                const float* x_scale, float* y, std::int64_t y_stride, std::int64_t row_begin,
                                std::int64_t row_end) {
  const std::int64_t r0 = block * Int8Layout::kBlockRows;
  for (std::int64_t a = r0; a < r0 + Int8Layout::kBlockRows; a += 8) {
    const std::int64_t i = a - r0;
    if (a >= row_begin && a + 8 <= row_end) {
      const __m256 rs = _mm256_loadu_ps(w.row_scale + a);
      __m256i c0 = _mm256_setzero_si256(), c1 = _mm256_setzero_si256();
      if (offset) {
        const __m256i rsum = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(w.row_sum + a));
        c0 = _mm256_slli_epi64(_mm256_cvtepi32_epi64(_mm256_castsi256_si128(rsum)), 15);
        c1 = _mm256_slli_epi64(_mm256_cvtepi32_epi64(_mm256_extracti128_si256(rsum, 1)), 15);
      }
      for (int s = 0; s < S; ++s) {
        const __m256i s0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(sums[s] + i));
        const __m256i s1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(sums[s] + i + 4));
        const __m256 f = _mm256_set_m128(int64_to_float(_mm256_sub_epi64(s1, c1)), int64_to_float(_mm256_sub_epi64(s0, c0)));
        __m256 v = _mm256_mul_ps(_mm256_mul_ps(f, rs), _mm256_set1_ps(x_scale[s]));
        if (w.bias != nullptr) v = _mm256_add_ps(v, _mm256_loadu_ps(w.bias + a));
        _mm256_storeu_ps(y + s * y_stride + a, v);
      }
      continue;
    }
    const std::int64_t first = std::max(row_begin, a), end = std::min({row_end, a + 8, w.rows});
    for (int s = 0; s < S; ++s)
      for (std::int64_t r = first; r < end; ++r) {
        const std::int64_t sum = sums[s][r - r0] - (offset ? std::int64_t{w.row_sum[r]} * 32768 : 0);
        y[s * y_stride + r] = finish_int(w, r, sum, x_scale[s]);
      }
  }
}

// One 16-row block of int8 weights (Int8Layout) for S samples, as the AVX2 tiles read it: its
// bytes and each sample's last group of 4 input values (the columns past cols zero).
template <int S>
struct Avx2Int8Block {
  Avx2Int8Block(const Weights& w, std::int64_t block, const std::int16_t* inputs)
      : cols(w.cols), full(w.cols / Int8Layout::kGroupCols), q(inputs) {
    const Int8Layout layout{w.rows, w.cols};
    groups = layout.padded_cols() / Int8Layout::kGroupCols;
    data = static_cast<const std::int8_t*>(w.data) + block * Int8Layout::kBlockRows * layout.padded_cols();
    for (int s = 0; s < S; ++s)
      for (std::int64_t k = full * 4; k < cols; ++k) last[s][k - full * 4] = q[s * cols + k];
  }
  std::int64_t cols, full, groups = 0;
  const std::int16_t* q;
  const std::int8_t* data = nullptr;
  alignas(8) std::int16_t last[S][4] = {};
};

// Rows [row_begin, row_end) of one 16-row block (Int8Layout) for S samples. Each group's 64 bytes
// are widened a quarter (4 rows x 4 columns) at a time and multiplied by the sample's 4 values
// repeated: lanes 2i and 2i+1 of the product are row i's two pairs of columns.
template <int S>
T2M_AVX2 void int8_block(const Weights& w, std::int64_t block, const std::int16_t* q, const float* x_scale, float* y,
                         std::int64_t y_stride, std::int64_t row_begin, std::int64_t row_end) {
  const Avx2Int8Block<S> b(w, block, q);
  // As locals, so that the compiler keeps them in registers and splits the loop at `full`.
  const std::int64_t groups = b.groups, full = b.full, cols = b.cols;
  const std::int8_t* data = b.data;
  std::int64_t sums[S][16] = {};
  for (std::int64_t g0 = 0; g0 < groups; g0 += kAvx2GroupsPerChunk) {
    const std::int64_t g1 = std::min(groups, g0 + kAvx2GroupsPerChunk);
    __m256i acc[4][S];
    for (int i = 0; i < 4; ++i)
      for (int s = 0; s < S; ++s) acc[i][s] = _mm256_setzero_si256();
    for (std::int64_t g = g0; g < g1; ++g) {
      const std::int8_t* p = data + g * 64;
      _mm_prefetch(reinterpret_cast<const char*>(p) + kPrefetchAhead, _MM_HINT_T0);
      __m256i x[S];
      for (int s = 0; s < S; ++s) {
        std::int64_t v;
        std::memcpy(&v, g < full ? q + s * cols + g * 4 : b.last[s], sizeof v);
        x[s] = _mm256_set1_epi64x(v);
      }
      for (int i = 0; i < 4; ++i) {
        const __m256i wv = _mm256_cvtepi8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 16 * i)));
        for (int s = 0; s < S; ++s) acc[i][s] = _mm256_add_epi32(acc[i][s], _mm256_madd_epi16(wv, x[s]));
      }
    }
    for (int i = 0; i < 4; ++i)
      for (int s = 0; s < S; ++s) {
        alignas(32) std::int32_t lanes[8];
        _mm256_store_si256(reinterpret_cast<__m256i*>(lanes), acc[i][s]);
        for (int r = 0; r < 4; ++r) sums[s][4 * i + r] += std::int64_t{lanes[2 * r]} + lanes[2 * r + 1];
      }
  }
  finish_block_avx2<S>(w, block, sums, false, x_scale, y, y_stride, row_begin, row_end);
}

// Four samples of one 16-row block, a half block (8 rows: quarters 2h, 2h + 1 of each group) at a
// time: 8 accumulators, 2 widened quarters and 4 inputs fit the 16 registers, and each quarter is
// widened once for all four samples (two pairs of samples widened it twice). vpmovsxbw and
// vpmaddwd share the two vector multiply/shuffle pipes of the CPUs measured, so the widening was a
// third of their work. A chunk's groups (256: 16 KB of the block) are read from memory by the first
// half and from L1 by the second.
T2M_AVX2 void int8_block4(const Weights& w, std::int64_t block, const std::int16_t* q, const float* x_scale, float* y,
                          std::int64_t y_stride, std::int64_t row_begin, std::int64_t row_end) {
  constexpr int S = 4;
  const Avx2Int8Block<S> b(w, block, q);
  // As locals, so that the compiler keeps them in registers and splits the loop at `full`.
  const std::int64_t groups = b.groups, full = b.full, cols = b.cols;
  const std::int8_t* data = b.data;
  std::int64_t sums[S][16] = {};
  for (std::int64_t g0 = 0; g0 < groups; g0 += kAvx2GroupsPerChunk) {
    const std::int64_t g1 = std::min(groups, g0 + kAvx2GroupsPerChunk);
    for (int h = 0; h < 2; ++h) {
      __m256i acc[2][S];
      for (int i = 0; i < 2; ++i)
        for (int s = 0; s < S; ++s) acc[i][s] = _mm256_setzero_si256();
      for (std::int64_t g = g0; g < g1; ++g) {
        const std::int8_t* p = data + g * 64 + 32 * h;
        if (h == 0) _mm_prefetch(reinterpret_cast<const char*>(p) + kPrefetchAhead, _MM_HINT_T0);
        const __m256i w0 = _mm256_cvtepi8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
        const __m256i w1 = _mm256_cvtepi8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 16)));
        for (int s = 0; s < S; ++s) {
          std::int64_t v;
          std::memcpy(&v, g < full ? q + s * cols + g * 4 : b.last[s], sizeof v);
          const __m256i x = _mm256_set1_epi64x(v);
          acc[0][s] = _mm256_add_epi32(acc[0][s], _mm256_madd_epi16(w0, x));
          acc[1][s] = _mm256_add_epi32(acc[1][s], _mm256_madd_epi16(w1, x));
        }
      }
      for (int i = 0; i < 2; ++i)
        for (int s = 0; s < S; ++s) {
          alignas(32) std::int32_t lanes[8];
          _mm256_store_si256(reinterpret_cast<__m256i*>(lanes), acc[i][s]);
          for (int r = 0; r < 4; ++r) sums[s][8 * h + 4 * i + r] += std::int64_t{lanes[2 * r]} + lanes[2 * r + 1];
        }
    }
  }
  finish_block_avx2<S>(w, block, sums, false, x_scale, y, y_stride, row_begin, row_end);
}

// Block by block, four samples at a time by half blocks (int8_block4), then pairs and one, so a
// block's 16 rows are read from memory once and from the cache for the other samples.
T2M_AVX2 void run_avx2_int8(const Job& j) {
  const QuantizedInput in = quantized_inputs(j, quantize_avx2);
  const std::int64_t cols = j.weights.cols;
  for (std::int64_t b = j.row_begin / Int8Layout::kBlockRows; b * Int8Layout::kBlockRows < j.row_end; ++b) {
    std::int64_t s = 0;
    for (; s + 4 <= j.batch; s += 4)
      int8_block4(j.weights, b, in.q + s * cols, in.scale + s, j.y + s * j.y_stride, j.y_stride, j.row_begin, j.row_end);
    for (; s + 2 <= j.batch; s += 2)
      int8_block<2>(j.weights, b, in.q + s * cols, in.scale + s, j.y + s * j.y_stride, j.y_stride, j.row_begin, j.row_end);
    if (s < j.batch)
      int8_block<1>(j.weights, b, in.q + s * cols, in.scale + s, j.y + s * j.y_stride, j.y_stride, j.row_begin, j.row_end);
  }
}

template <WeightType T>
T2M_AVX2 void run_avx2_typed(const Job& j) {
  std::int64_t x_stride = 0;
  const float* xs = float_inputs(j, x_stride);
  std::int64_t s = 0;
  for (; s + 4 <= j.batch; s += 4) rows_of<T, 1, 4>(j, xs, x_stride, s);
  switch (j.batch - s) {
    case 3: rows_of<T, 1, 3>(j, xs, x_stride, s); break;
    case 2: rows_of<T, 2, 2>(j, xs, x_stride, s); break;
    case 1: rows_of<T, 4, 1>(j, xs, x_stride, s); break;
    default: break;
  }
}

void run_avx2(const Job& j) {
  switch (j.weights.type) {
    case WeightType::kF32: run_avx2_typed<WeightType::kF32>(j); break;
    case WeightType::kF16: run_avx2_typed<WeightType::kF16>(j); break;
    case WeightType::kBF16: run_avx2_typed<WeightType::kBF16>(j); break;
    case WeightType::kI8: run_avx2_int8(j); break;
  }
}

// ---- AVX-VNNI: the AVX2 path with int8 products by vpdpbusd on 8 lanes -------------------------
// The AVX-512 path's arithmetic on 256 bits: each sample's u = q + 32768 split in its low and high
// bytes (QuantizedInput::planes), 4 of them broadcast to every lane and multiplied by a group's 4
// columns of 8 rows (32 bytes, half a group), so no widening, no vpaddd and no sum across lanes:
// 32 products an instruction against vpmaddwd's 16 (plus its vpaddd and the weights' vpmovsxbw).

#define T2M_AVXVNNI __attribute__((target("avx2,fma,f16c,avxvnni")))

// One sample's planes (split_planes), 32 values at a time: vpackuswb interleaves its two sources
// by 128-bit lanes, which vpermq puts back in order.
T2M_AVX2 void split_planes_avx2(const std::int16_t* q, std::int64_t cols, std::uint8_t* planes) {
  const std::int64_t padded = input_plane_bytes(cols) / 2;
  const __m256i flip = _mm256_set1_epi16(static_cast<std::int16_t>(0x8000));
  const __m256i low = _mm256_set1_epi16(0xFF);
  std::int64_t k = 0;
  for (; k + 32 <= cols; k += 32) {
    const __m256i a = _mm256_xor_si256(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(q + k)), flip);
    const __m256i b = _mm256_xor_si256(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(q + k + 16)), flip);
    const __m256i lo = _mm256_packus_epi16(_mm256_and_si256(a, low), _mm256_and_si256(b, low));
    const __m256i hi = _mm256_packus_epi16(_mm256_srli_epi16(a, 8), _mm256_srli_epi16(b, 8));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(planes + k), _mm256_permute4x64_epi64(lo, 0xD8));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(planes + padded + k), _mm256_permute4x64_epi64(hi, 0xD8));
  }
  split_planes_from(q, cols, k, planes);
}

// Groups [g0, g1) of one 16-row block (Int8Layout) for S samples, H of its halves (8 rows each)
// from half h0, added to sums (int64, [sample][row in the block]). A lane takes 4 products of at
// most 255 * 127 a group, so a chunk of up to 4096 groups stays below 2^31. The accumulators leave
// through memory, as in int8_chunk512 (GCC 12 otherwise keeps them on the stack).
template <int H, int S>
__attribute__((noinline)) T2M_AVXVNNI void int8_chunk_vnni(const std::int8_t* data, int h0, bool prefetch,
                                                           const std::uint8_t* planes, std::int64_t plane_bytes,
                                                           std::int64_t padded, std::int64_t g0, std::int64_t g1,
                                                           std::int64_t (&sums)[S][16]) {
  __m256i lo[H][S], hi[H][S];
  unrolled<H>([&](auto h) T2M_AVXVNNI {
    unrolled<S>([&](auto s) T2M_AVXVNNI { lo[h][s] = hi[h][s] = _mm256_setzero_si256(); });
  });
  for (std::int64_t g = g0; g < g1; ++g) {
    const std::int8_t* p = data + g * 64 + 32 * h0;
    if (prefetch) _mm_prefetch(reinterpret_cast<const char*>(p) + kPrefetchAhead, _MM_HINT_T0);
    __m256i wv[H];
    unrolled<H>([&](auto h) T2M_AVXVNNI { wv[h] = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + 32 * h)); });
    unrolled<S>([&](auto s) T2M_AVXVNNI {
      const std::uint8_t* ps = planes + s * plane_bytes + g * 4;
      std::int32_t l, u;
      std::memcpy(&l, ps, sizeof l);
      std::memcpy(&u, ps + padded, sizeof u);
      const __m256i xl = _mm256_set1_epi32(l), xh = _mm256_set1_epi32(u);
      unrolled<H>([&](auto h) T2M_AVXVNNI {
        lo[h][s] = _mm256_dpbusd_avx_epi32(lo[h][s], xl, wv[h]);
        hi[h][s] = _mm256_dpbusd_avx_epi32(hi[h][s], xh, wv[h]);
      });
    });
  }
  alignas(32) std::int32_t lanes[H][S][2][8];
  unrolled<H>([&](auto h) T2M_AVXVNNI {
    unrolled<S>([&](auto s) T2M_AVXVNNI {
      _mm256_store_si256(reinterpret_cast<__m256i*>(lanes[h][s][0]), lo[h][s]);
      _mm256_store_si256(reinterpret_cast<__m256i*>(lanes[h][s][1]), hi[h][s]);
    });
  });
  for (int h = 0; h < H; ++h)
    for (int s = 0; s < S; ++s)
      for (int i = 0; i < 8; ++i)
        sums[s][8 * (h0 + h) + i] += std::int64_t{lanes[h][s][0][i]} + std::int64_t{lanes[h][s][1][i]} * 256;
}

// One 16-row block for S samples: both halves a pass (H = 2), or one half after the other over the
// same chunk of 256 groups (H = 1: 16 KB of the block, read from memory by the first half and from
// L1 by the second), then W.q = W.u - 32768 sum(W), exactly, and the rows asked for.
template <int H, int S>
T2M_AVXVNNI void int8_block_vnni(const Weights& w, std::int64_t block, const std::uint8_t* planes,
                                 std::int64_t plane_bytes, const float* x_scale, float* y, std::int64_t y_stride,
                                 std::int64_t row_begin, std::int64_t row_end) {
  const Int8Layout layout{w.rows, w.cols};
  const std::int64_t padded = layout.padded_cols(), groups = padded / Int8Layout::kGroupCols;
  const auto* data = static_cast<const std::int8_t*>(w.data) + block * Int8Layout::kBlockRows * padded;
  constexpr std::int64_t chunk = H == 2 ? 4096 : 256;
  std::int64_t sums[S][16] = {};
  for (std::int64_t g0 = 0; g0 < groups; g0 += chunk)
    for (int h0 = 0; h0 < 2; h0 += H)
      int8_chunk_vnni<H, S>(data, h0, h0 == 0, planes, plane_bytes, padded, g0, std::min(groups, g0 + chunk), sums);
  finish_block_avx2<S>(w, block, sums, true, x_scale, y, y_stride, row_begin, row_end);
}

// Block by block: four or three samples by half blocks, two or one by whole blocks (8 or fewer
// accumulators and the weights and broadcasts they need fit the 16 registers).
T2M_AVXVNNI void run_avxvnni_int8(const Job& j) {
  const QuantizedInput in = quantized_inputs(j, quantize_avx2, split_planes_avx2);
  const std::int64_t plane = input_plane_bytes(j.weights.cols);
  // S samples from s of block b, H halves a pass.
  auto block = [&](auto h, auto samples, std::int64_t b, std::int64_t s) T2M_AVXVNNI {
    int8_block_vnni<decltype(h)::value, decltype(samples)::value>(j.weights, b, in.planes + s * plane, plane,
                                                                  in.scale + s, j.y + s * j.y_stride, j.y_stride,
                                                                  j.row_begin, j.row_end);
  };
  using One = std::integral_constant<int, 1>;
  using Two = std::integral_constant<int, 2>;
  for (std::int64_t b = j.row_begin / Int8Layout::kBlockRows; b * Int8Layout::kBlockRows < j.row_end; ++b) {
    std::int64_t s = 0;
    for (; s + 4 <= j.batch; s += 4) block(One{}, std::integral_constant<int, 4>{}, b, s);
    switch (j.batch - s) {
      case 3: block(One{}, std::integral_constant<int, 3>{}, b, s); break;
      case 2: block(Two{}, Two{}, b, s); break;
      case 1: block(Two{}, One{}, b, s); break;
      default: break;
    }
  }
}

void run_avxvnni(const Job& j) {
  if (j.weights.type == WeightType::kI8) return run_avxvnni_int8(j);
  run_avx2(j);
}

// ---- AVX-512 ----------------------------------------------------------------------------------
// One 16-lane accumulator per (row, sample): lanes 0-7 hold the AVX2 code's first accumulator
// (columns k..k+7 of each 16), lanes 8-15 its second, so adding the halves gives the AVX2 code's
// acc0 + acc1 and the rest of the reduction is the same: the same bits.

#define T2M_AVX512 __attribute__((target("avx512f,avx512bw,avx512vl,avx512dq,avx512vnni,avx2,fma,f16c")))

template <WeightType T>
T2M_AVX512 inline __m512 load16(const void* data, std::int64_t index) {
  if constexpr (T == WeightType::kF32) {
    return _mm512_loadu_ps(static_cast<const float*>(data) + index);
  } else {
    const __m256i h = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(static_cast<const std::uint16_t*>(data) + index));
    if constexpr (T == WeightType::kBF16) {
      return _mm512_castsi512_ps(_mm512_slli_epi32(_mm512_cvtepu16_epi32(h), 16));
    } else {
      static_assert(T == WeightType::kF16, "int8 weights take the integer path");
      return _mm512_cvtph_ps(h);
    }
  }
}

T2M_AVX512 inline float reduce512(__m512 acc) {
  return reduce(_mm512_castps512_ps256(acc), _mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(acc), 1)));
}

// The 4-sample tile's rows. One row (one weight stream, 4 KB ahead) for fp32: two or four rows
// were no faster or up to 40 % slower on Zen 5. Four rows, the next tile's prefetched, in half
// precision, whose widening the four samples then share: 4 motions fp16 47-48 -> 42-43 ms, bf16
// 61-64 -> 44-45 on Zen 5.
template <WeightType T>
constexpr int kRowsFor4 = T == WeightType::kF32 ? 1 : 4;
constexpr std::int64_t kL2Bytes = 512 << 10;  // a job's weights that stay in L2 for a second pass

template <WeightType T, int R, int S>
T2M_AVX512 void tile512(const Weights& w, std::int64_t r0, const float* x, std::int64_t x_stride, float* y,
                        std::int64_t y_stride) {
  const std::int64_t cols = w.cols, body = cols - cols % kStep;
  __m512 acc[R][S];
  for (int r = 0; r < R; ++r)
    for (int s = 0; s < S; ++s) acc[r][s] = _mm512_setzero_ps();
  for (std::int64_t k = 0; k < body; k += kStep) {
    for (int r = 0; r < R; ++r) {
      if constexpr (R == 1) {
        const char* at = static_cast<const char*>(w.data) + ((r0 + r) * cols + k) * kWeightBytes<T>;
        _mm_prefetch(at + kPrefetchAhead, _MM_HINT_T0);
        _mm_prefetch(at + kPrefetchL2Ahead, _MM_HINT_T1);
      } else if constexpr (T != WeightType::kF32) {
        _mm_prefetch(static_cast<const char*>(w.data) + ((r0 + R + r) * cols + k) * kWeightBytes<T>, _MM_HINT_T0);
      }
      const __m512 wv = load16<T>(w.data, (r0 + r) * cols + k);
      for (int s = 0; s < S; ++s) acc[r][s] = _mm512_fmadd_ps(wv, _mm512_loadu_ps(x + s * x_stride + k), acc[r][s]);
    }
  }
  for (int r = 0; r < R; ++r)
    for (int s = 0; s < S; ++s)
      y[s * y_stride + r0 + r] = finish_row(w, r0 + r, reduce512(acc[r][s]), x + s * x_stride);
}

template <WeightType T, int R, int S>
T2M_AVX512 void rows_of512(const Job& j, const float* xs, std::int64_t x_stride, std::int64_t s0) {
  const float* x = xs + s0 * x_stride;
  float* y = j.y + s0 * j.y_stride;
  std::int64_t r = j.row_begin;
  for (; r + R <= j.row_end; r += R) tile512<T, R, S>(j.weights, r, x, x_stride, y, j.y_stride);
  for (; r < j.row_end; ++r) tile512<T, 1, S>(j.weights, r, x, x_stride, y, j.y_stride);
}

template <WeightType T>
T2M_AVX512 void run_avx512_typed(const Job& j) {
  std::int64_t x_stride = 0;
  const float* xs = float_inputs(j, x_stride);
  std::int64_t s = 0;
  // After a job's first four samples its weight rows are in the L2 cache if they fit (a 128-row
  // block of up to 1024 columns): the float32 tile then takes four rows an input load.
  const bool fits = (j.row_end - j.row_begin) * j.weights.cols * kWeightBytes<T> <= kL2Bytes;
  for (; s + 4 <= j.batch; s += 4) {
    if (T == WeightType::kF32 && (j.cached || (s > 0 && fits)))
      rows_of512<T, 4, 4>(j, xs, x_stride, s);
    else
      rows_of512<T, kRowsFor4<T>, 4>(j, xs, x_stride, s);
  }
  switch (j.batch - s) {
    case 3: rows_of512<T, 2, 3>(j, xs, x_stride, s); break;
    case 2: rows_of512<T, 4, 2>(j, xs, x_stride, s); break;
    case 1: rows_of512<T, 4, 1>(j, xs, x_stride, s); break;
    default: break;
  }
}

// One sample's planes (split_planes), 32 values at a time: u = q + 32768 is q with its sign bit
// flipped, and vpmovwb keeps each 16-bit lane's low byte.
T2M_AVX512 void split_planes_avx512(const std::int16_t* q, std::int64_t cols, std::uint8_t* planes) {
  const std::int64_t padded = input_plane_bytes(cols) / 2;
  const __m512i flip = _mm512_set1_epi16(static_cast<std::int16_t>(0x8000));
  std::int64_t k = 0;
  for (; k + 32 <= cols; k += 32) {
    const __m512i u = _mm512_xor_si512(_mm512_loadu_si512(q + k), flip);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(planes + k), _mm512_cvtepi16_epi8(u));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(planes + padded + k), _mm512_cvtepi16_epi8(_mm512_srli_epi16(u, 8)));
  }
  split_planes_from(q, cols, k, planes);
}

// A lane of vpdpbusd takes 4 products of at most 255 * 127 a group: 4096 groups are < 2^31, then
// go into int64.
constexpr std::int64_t kVnniGroupsPerChunk = 4096;

// Groups [g0, g1) of R 16-row blocks (Int8Layout) for S samples, added to sums (int64, lane =
// row): each group's 64 bytes (4 columns of 16 rows) times the 4 low bytes, then the 4 high bytes,
// of each sample's u = q + 32768 broadcast to every lane (vpdpbusd: unsigned input bytes, signed
// weights, 64 products), so nothing is summed across lanes. Every loop over blocks and samples is
// unrolled() and the accumulators leave through memory: with plain loops, or widened straight from
// the registers, GCC 12 kept the accumulators on the stack or copied each between two registers
// every group (4 motions' int8 products took 1.8 to 3 times as long from the L2 cache).
template <int R, int S>
__attribute__((noinline)) T2M_AVX512 void int8_chunk512(const std::int8_t* data, std::int64_t block_bytes,
                                                        const std::uint8_t* planes, std::int64_t plane_bytes,
                                                        std::int64_t padded, std::int64_t g0, std::int64_t g1,
                                                        std::int64_t (&sums)[R][S][16]) {
  __m512i lo[R][S], hi[R][S];
  unrolled<R>([&](auto r) T2M_AVX512 {
    unrolled<S>([&](auto s) T2M_AVX512 { lo[r][s] = hi[r][s] = _mm512_setzero_si512(); });
  });
  for (std::int64_t g = g0; g < g1; ++g) {
    __m512i wv[R];
    unrolled<R>([&](auto r) T2M_AVX512 {
      const std::int8_t* p = data + r * block_bytes + g * 64;
      _mm_prefetch(reinterpret_cast<const char*>(p) + kPrefetchAhead, _MM_HINT_T0);
      wv[r] = _mm512_loadu_si512(p);
    });
    unrolled<S>([&](auto s) T2M_AVX512 {
      const std::uint8_t* ps = planes + s * plane_bytes + g * 4;
      std::int32_t l, h;
      std::memcpy(&l, ps, sizeof l);
      std::memcpy(&h, ps + padded, sizeof h);
      const __m512i xl = _mm512_set1_epi32(l), xh = _mm512_set1_epi32(h);
      unrolled<R>([&](auto r) T2M_AVX512 {
        lo[r][s] = _mm512_dpbusd_epi32(lo[r][s], xl, wv[r]);
        hi[r][s] = _mm512_dpbusd_epi32(hi[r][s], xh, wv[r]);
      });
    });
  }
  alignas(64) std::int32_t lanes[R][S][2][16];
  unrolled<R>([&](auto r) T2M_AVX512 {
    unrolled<S>([&](auto s) T2M_AVX512 {
      _mm512_store_si512(lanes[r][s][0], lo[r][s]);
      _mm512_store_si512(lanes[r][s][1], hi[r][s]);
    });
  });
  // 256 x high + low, row by row, into int64.
  for (int r = 0; r < R; ++r)
    for (int s = 0; s < S; ++s) {
      auto* out = reinterpret_cast<__m512i*>(sums[r][s]);
      const __m512i l = _mm512_load_si512(lanes[r][s][0]), h = _mm512_load_si512(lanes[r][s][1]);
      const __m512i l0 = _mm512_cvtepi32_epi64(_mm512_castsi512_si256(l));
      const __m512i l1 = _mm512_cvtepi32_epi64(_mm512_extracti64x4_epi64(l, 1));
      const __m512i h0 = _mm512_slli_epi64(_mm512_cvtepi32_epi64(_mm512_castsi512_si256(h)), 8);
      const __m512i h1 = _mm512_slli_epi64(_mm512_cvtepi32_epi64(_mm512_extracti64x4_epi64(h, 1)), 8);
      out[0] = _mm512_add_epi64(out[0], _mm512_add_epi64(l0, h0));
      out[1] = _mm512_add_epi64(out[1], _mm512_add_epi64(l1, h1));
    }
}

// R 16-row blocks from block b0, S samples: the chunks' sums, then W.q = 256 W.hi + W.lo - 32768
// sum(W), exactly, and the rows asked for.
template <int R, int S>
T2M_AVX512 void int8_blocks512(const Weights& w, std::int64_t b0, const std::uint8_t* planes, std::int64_t plane_bytes,
                               const float* x_scale, float* y, std::int64_t y_stride, std::int64_t row_begin,
                               std::int64_t row_end) {
  const Int8Layout layout{w.rows, w.cols};
  const std::int64_t padded = layout.padded_cols(), groups = padded / Int8Layout::kGroupCols;
  const std::int64_t block_bytes = Int8Layout::kBlockRows * padded;
  const auto* data = static_cast<const std::int8_t*>(w.data) + b0 * block_bytes;
  alignas(64) std::int64_t sums[R][S][16] = {};
  for (std::int64_t g0 = 0; g0 < groups; g0 += kVnniGroupsPerChunk)
    int8_chunk512<R, S>(data, block_bytes, planes, plane_bytes, padded, g0, std::min(groups, g0 + kVnniGroupsPerChunk), sums);
  // The rows asked for, as finish_int computes them: float(sum) * row scale * input scale + bias.
  for (int r = 0; r < R; ++r) {
    const std::int64_t r0 = (b0 + r) * Int8Layout::kBlockRows;
    const std::int64_t first = std::max(row_begin, r0) - r0, end = std::min(row_end, r0 + Int8Layout::kBlockRows) - r0;
    if (end <= first) continue;
    const auto mask = static_cast<__mmask16>(((1u << end) - 1u) & ~((1u << first) - 1u));
    const __m512 rs = _mm512_maskz_loadu_ps(mask, w.row_scale + r0);
    const __m512 bias = w.bias != nullptr ? _mm512_maskz_loadu_ps(mask, w.bias + r0) : _mm512_setzero_ps();
    const __m512i rsum = _mm512_maskz_loadu_epi32(mask, w.row_sum + r0);
    const __m512i c0 = _mm512_slli_epi64(_mm512_cvtepi32_epi64(_mm512_castsi512_si256(rsum)), 15);
    const __m512i c1 = _mm512_slli_epi64(_mm512_cvtepi32_epi64(_mm512_extracti64x4_epi64(rsum, 1)), 15);
    for (int s = 0; s < S; ++s) {
      const auto* t = reinterpret_cast<const __m512i*>(sums[r][s]);
      const __m256 f0 = _mm512_cvtepi64_ps(_mm512_sub_epi64(t[0], c0));
      const __m256 f1 = _mm512_cvtepi64_ps(_mm512_sub_epi64(t[1], c1));
      const __m512 f = _mm512_insertf32x8(_mm512_castps256_ps512(f0), f1, 1);
      __m512 v = _mm512_mul_ps(_mm512_mul_ps(f, rs), _mm512_set1_ps(x_scale[s]));
      if (w.bias != nullptr) v = _mm512_add_ps(v, bias);
      _mm512_mask_storeu_ps(y + s * y_stride + r0, mask, v);
    }
  }
}

template <int R, int S>
T2M_AVX512 void int8_blocks_of512(const Job& j, const QuantizedInput& in, std::int64_t s0) {
  const std::int64_t plane = input_plane_bytes(j.weights.cols);
  const std::uint8_t* planes = in.planes + s0 * plane;
  const float* scale = in.scale + s0;
  float* y = j.y + s0 * j.y_stride;
  const std::int64_t end = (j.row_end + Int8Layout::kBlockRows - 1) / Int8Layout::kBlockRows;
  std::int64_t b = j.row_begin / Int8Layout::kBlockRows;
  for (; b + R <= end; b += R) int8_blocks512<R, S>(j.weights, b, planes, plane, scale, y, j.y_stride, j.row_begin, j.row_end);
  for (; b < end; ++b) int8_blocks512<1, S>(j.weights, b, planes, plane, scale, y, j.y_stride, j.row_begin, j.row_end);
}

// Two blocks a tile (for four samples 16 accumulators, 2 weight vectors and 8 broadcasts of the 32
// registers): the step loop's jobs are runs of 32 rows or blocks of 128. Four blocks for one
// sample left a 32-row job to the one-block tile: 1 motion 11.2 -> 12.2 ms on Zen 5.
T2M_AVX512 void run_avx512_int8(const Job& j) {
  const QuantizedInput in = quantized_inputs(j, quantize_avx2, split_planes_avx512);
  std::int64_t s = 0;
  for (; s + 4 <= j.batch; s += 4) int8_blocks_of512<2, 4>(j, in, s);
  switch (j.batch - s) {
    case 3: int8_blocks_of512<2, 3>(j, in, s); break;
    case 2: int8_blocks_of512<2, 2>(j, in, s); break;
    case 1: int8_blocks_of512<2, 1>(j, in, s); break;
    default: break;
  }
}

void run_avx512(const Job& j) {
  switch (j.weights.type) {
    case WeightType::kF32: run_avx512_typed<WeightType::kF32>(j); break;
    case WeightType::kF16: run_avx512_typed<WeightType::kF16>(j); break;
    case WeightType::kBF16: run_avx512_typed<WeightType::kBF16>(j); break;
    case WeightType::kI8: run_avx512_int8(j); break;
  }
}

bool cpu_has(Isa isa) {
  __builtin_cpu_init();
  const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && __builtin_cpu_supports("f16c");
  switch (isa) {
    case Isa::kPortable: return true;
    case Isa::kAvx2: return avx2;
    case Isa::kAvxVnni: return avx2 && __builtin_cpu_supports("avxvnni");
    case Isa::kAvx512:
      return avx2 && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
             __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq") &&
             __builtin_cpu_supports("avx512vnni");
  }
  return false;
}

#else

void run_avx2(const Job&) { fail("", "isa", "AVX2 code is not built for this processor"); }
void run_avx512(const Job&) { fail("", "isa", "AVX-512 code is not built for this processor"); }
void run_avxvnni(const Job&) { fail("", "isa", "AVX-VNNI code is not built for this processor"); }
void split_planes_avx2(const std::int16_t* q, std::int64_t cols, std::uint8_t* planes) { split_planes(q, cols, planes); }
float quantize_avx2(const float* x, std::int64_t cols, std::int16_t* q) { return quantize_portable(x, cols, q); }
void split_planes_avx512(const std::int16_t* q, std::int64_t cols, std::uint8_t* planes) { split_planes(q, cols, planes); }
bool cpu_has(Isa isa) { return isa == Isa::kPortable; }

#endif

const char* lacks(Isa isa) {
  switch (isa) {
    case Isa::kAvx512: return "this CPU lacks AVX-512 F/BW/VL/DQ/VNNI (or AVX2, FMA, F16C)";
    case Isa::kAvxVnni: return "this CPU lacks AVX-VNNI (or AVX2, FMA, F16C)";
    default: return "this CPU lacks AVX2, FMA or F16C";
  }
}

}  // namespace

bool supports(Isa isa) {
  static const bool has[4] = {true, cpu_has(Isa::kAvx2), cpu_has(Isa::kAvxVnni), cpu_has(Isa::kAvx512)};
  return has[static_cast<int>(isa)];
}

// The widest path the CPU has. On the project's AMD EPYC (Zen 4, which splits 512-bit operations in
// two) the AVX-512 path is as fast as AVX2 or faster in every precision for 1 and 4 motions, int8
// most (then by vpdpwssd, one instruction for vpmaddwd + vpaddd; now vpdpbusd on 16-row blocks);
// docs/runtime.md has the figures.
// Every path computes the same bits, so the choice changes only the time.
Isa best_isa() {
  for (Isa isa : {Isa::kAvx512, Isa::kAvxVnni, Isa::kAvx2})
    if (supports(isa)) return isa;
  return Isa::kPortable;
}

Isa isa_from_setting(const char* value) {
  if (value == nullptr || *value == '\0' || std::strcmp(value, "auto") == 0) return best_isa();
  for (Isa isa : {Isa::kPortable, Isa::kAvx2, Isa::kAvxVnni, Isa::kAvx512})
    if (std::strcmp(value, isa_name(isa)) == 0) {
      if (!supports(isa)) fail("T2M_ISA", value, lacks(isa));
      return isa;
    }
  fail("T2M_ISA", value, "not one of auto, portable, avx2, avxvnni, avx512");
}

Isa chosen_isa() {
  static const Isa isa = isa_from_setting(std::getenv("T2M_ISA"));
  return isa;
}

std::int64_t input_plane_bytes(std::int64_t cols) { return 2 * Int8Layout{1, cols}.padded_cols(); }

bool input_planes_read() { return chosen_isa() == Isa::kAvx512 || chosen_isa() == Isa::kAvxVnni; }

void quantize_input(const float* x, std::int64_t x_stride, std::int64_t batch, std::int64_t cols, std::int16_t* q,
                    float* scale, std::uint8_t* planes) {
  const Isa isa = chosen_isa();
  for (std::int64_t s = 0; s < batch; ++s)
    scale[s] = isa != Isa::kPortable ? quantize_avx2(x + s * x_stride, cols, q + s * cols)
                                     : quantize_portable(x + s * x_stride, cols, q + s * cols);
  if (planes == nullptr) return;
  // Only the vpdpbusd paths read them (input_planes_read()); for the others, the plain split.
  const SplitPlanes split_one = isa == Isa::kAvx512    ? split_planes_avx512
                                : isa == Isa::kAvxVnni ? split_planes_avx2
                                                       : split_planes;
  const std::int64_t plane = input_plane_bytes(cols);
  for (std::int64_t s = 0; s < batch; ++s) split_one(q + s * cols, cols, planes + s * plane);
}

void Job::run() const { run(chosen_isa()); }

void Job::run(Isa isa) const {
  if (!supports(isa)) fail("", "isa", lacks(isa));
  switch (isa) {
    case Isa::kAvx512: return run_avx512(*this);
    case Isa::kAvxVnni: return run_avxvnni(*this);
    case Isa::kAvx2: return run_avx2(*this);
    case Isa::kPortable: return run_portable(*this);
  }
}

}  // namespace t2m::gemv
