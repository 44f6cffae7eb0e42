// Matrix-vector products of one weight matrix with a small batch of inputs, each weight row read
// once for all the samples: y[s] = W x[s] + b. The generator's step loop (model/t2m_nets.cpp) is
// made of these: 49 steps, ~18 M weights, batch 1 to 8, where a BLAS gemv per sample reads the
// weights once per sample and GEMM packs them at every call.
//
// Every (row, sample) result is summed in one fixed order, whatever the batch, the rows asked for
// or the instruction set: 16 columns at a time into two 8-lane accumulators (fused multiply-add),
// the lanes added pairwise (the 8 lanes of both, then halves, then pairs), the columns past the
// last multiple of 16 one by one (fused), then the bias. So sample k of a batch equals the same
// input alone, bit for bit, and the AVX2 and the portable code agree bit for bit too.
//
// Weights: float32 (borrowed, e.g. a module's own tensor), or packed copies in IEEE half (F16C
// converts 8 at a time, half the bytes to read), bfloat16 (the same bytes; each sample's input is
// rounded to bfloat16 first, so every product is exact in float32 and the sums are the fixed-order
// float32 FMA sums above) or int8 with one float scale per row (symmetric, a quarter of the bytes).
// int8 is integer arithmetic: each sample's input is rounded to int16 against its own peak (max |x|
// -> 32767), the products summed exactly in integers, then scaled by row scale x input scale, then
// the bias. Exact sums have no order, so the same promises hold. Torch-free.
//
// int8 weights are stored in blocks of 16 rows (Int8Layout below) so that one 64-byte vector holds
// 4 columns of 16 rows: the AVX-512 path multiplies it by 4 bytes of an input broadcast to every
// lane (vpdpbusd, 64 products, each lane one row's sum: no widening of the weights, no sum across
// lanes), the input split into its low and high bytes; the AVX2 path widens a quarter of it (4
// rows x 4 columns) to int16 for vpmaddwd against 4 input values.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <string>
#include <vector>

namespace t2m::gemv {

enum class WeightType { kF32, kF16, kI8, kBF16 };
const char* weight_type_name(WeightType type);  // "f32", "f16", "i8", "bf16"

// One linear layer's weights, row-major (rows, cols), not owned.
struct Weights {
  WeightType type = WeightType::kF32;
  std::int64_t rows = 0, cols = 0;
  const void* data = nullptr;        // rows * cols elements: float, uint16_t (half, bfloat16); int8_t in Int8Layout
  const float* row_scale = nullptr;  // kI8 only: W[r][k] = data[Int8Layout::index(r, k)] * row_scale[r]
  const std::int32_t* row_sum = nullptr;  // kI8 only: sum over k of data[index(r, k)], rows values
  const float* bias = nullptr;       // rows values, or none
};

// Where int8 weight (r, k) of a (rows, cols) layer is: blocks of 16 rows in order, each block's
// columns in groups of 4 in order, each group 64 bytes, row by row (4 bytes a row). Rows are
// padded with zeros to a multiple of 16, columns to a multiple of 4.
struct Int8Layout {
  static constexpr std::int64_t kBlockRows = 16;
  static constexpr std::int64_t kGroupCols = 4;
  std::int64_t rows = 0, cols = 0;
  std::int64_t padded_rows() const { return (rows + kBlockRows - 1) / kBlockRows * kBlockRows; }
  std::int64_t padded_cols() const { return (cols + kGroupCols - 1) / kGroupCols * kGroupCols; }
  std::int64_t bytes() const { return padded_rows() * padded_cols(); }
  std::int64_t index(std::int64_t r, std::int64_t k) const {
    return (r / kBlockRows) * kBlockRows * padded_cols() + (k / kGroupCols) * kBlockRows * kGroupCols +
           (r % kBlockRows) * kGroupCols + k % kGroupCols;
  }
};

// 64-byte aligned storage. A 64-byte load from an address that is not a multiple of 64 touches
// two cache lines: large std::vector buffers start 16 bytes into a page (glibc's mmap'd chunks),
// so every AVX-512 load of weights kept in one would.
template <typename T>
struct LineAligned {
  using value_type = T;
  static constexpr std::align_val_t kAlign{64};
  LineAligned() = default;
  template <typename U>
  LineAligned(const LineAligned<U>&) {}
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlign)); }
  void deallocate(T* p, std::size_t) { ::operator delete(p, kAlign); }
  template <typename U>
  bool operator==(const LineAligned<U>&) const { return true; }
  template <typename U>
  bool operator!=(const LineAligned<U>&) const { return false; }
};
template <typename T>
using AlignedVector = std::vector<T, LineAligned<T>>;

// An owned reduced-precision copy of float32 weights, each array 64-byte aligned.
struct PackedWeights {
  WeightType type = WeightType::kF32;
  std::int64_t rows = 0, cols = 0;
  AlignedVector<float> f32;           // kF32
  AlignedVector<std::uint16_t> f16;   // kF16, kBF16: round to nearest even
  AlignedVector<std::int8_t> i8;      // kI8: round(W / scale), scale = max |W[r]| / 127 (1 for a zero row), Int8Layout
  std::vector<float> row_scale;       // kI8
  std::vector<std::int32_t> row_sum;  // kI8: the sum of each row's int8 values
  std::vector<float> bias;            // copied, so the pack is a snapshot of one moment
  Weights view() const;
};
// `weights` (rows, cols) row-major, `bias` rows values or null. Throws t2m::Error naming `source`
// for empty sizes, null data or non-finite weights.
PackedWeights pack(const float* weights, const float* bias, std::int64_t rows, std::int64_t cols, WeightType type,
                   const std::string& source);

// The kernel paths. Every path computes the same bits for every weight type (the sums' order is
// fixed above; int8's sums are exact integers), so a path changes the speed only.
//   kAvx2:    AVX2 + FMA + F16C, 8-lane vectors
//   kAvxVnni: the AVX2 path, int8 products by vpdpbusd on 8 lanes (AVX-VNNI: the CPUs with AVX2
//             and no AVX-512 that have it, e.g. Intel's since Alder Lake)
//   kAvx512:  AVX-512 F/BW/VL/DQ + VNNI (and the AVX2 set): one 16-lane accumulator holds what the
//             AVX2 code's two 8-lane ones hold (so the same sums), int8 products by vpdpbusd
enum class Isa { kPortable, kAvx2, kAvxVnni, kAvx512 };
const char* isa_name(Isa isa);        // "portable", "avx2", "avxvnni", "avx512"
bool supports(Isa isa);               // the CPU has what the path needs (checked once)
Isa best_isa();                       // the path auto takes: the widest the CPU has (kAvx512, kAvxVnni, kAvx2, kPortable)
// The path Job::run() takes: T2M_ISA=portable|avx2|avxvnni|avx512 if set (a path the CPU lacks, or another
// value: t2m::Error naming T2M_ISA), else best_isa(). Read once, at the first call.
Isa chosen_isa();
// The environment setting's meaning, for a value read elsewhere (nullptr or "" or "auto": best_isa()).
Isa isa_from_setting(const char* value);

// int8 weights' inputs, rounded once for all the jobs of a layer: `batch` rows of `cols` int16
// values (row s at q + s * cols) and one scale per sample (peak / 32767; 0 for a zero input, NaN
// for a non-finite one). Optionally the same values as the vpdpbusd paths (avxvnni, avx512) read them: for each
// sample, input_plane_bytes(cols) bytes at planes + s * input_plane_bytes(cols), the low bytes of
// u = q + 32768 (as unsigned 16-bit) for the columns padded to a multiple of 4, then their high
// bytes (padding: u = 32768). Without them that path splits q itself, job by job.
struct QuantizedInput {
  const std::int16_t* q = nullptr;
  const float* scale = nullptr;
  const std::uint8_t* planes = nullptr;
};
std::int64_t input_plane_bytes(std::int64_t cols);
// Whether the path Job::run() takes reads the planes (avxvnni, avx512); the others ignore them, so a
// caller need not split them.
bool input_planes_read();
// Rounds x_s = x + s * x_stride for s < batch into q and scale (batch * cols and batch values),
// and into planes (batch * input_plane_bytes(cols) bytes) unless it is null. What Job::run does
// itself when it is given no QuantizedInput; the ISA changes nothing.
void quantize_input(const float* x, std::int64_t x_stride, std::int64_t batch, std::int64_t cols, std::int16_t* q,
                    float* scale, std::uint8_t* planes = nullptr);
// bfloat16 weights' inputs: x_s rounded to the nearest bfloat16 (even on ties), kept as floats, into
// out + s * cols (batch * cols values). What Job::run does itself when it is given no xr.
void round_bf16_input(const float* x, std::int64_t x_stride, std::int64_t batch, std::int64_t cols, float* out);
std::uint16_t float_to_bf16(float x);  // nearest even; NaN stays NaN
float bf16_to_float(std::uint16_t h);

// The checks every pack makes of the float32 weights it is given (pack() above and
// model/panel_gemm.h's): sizes of at least one row and one column, data, finite values. Throws
// t2m::Error naming `source` and the field at fault ("shape" or "weights"; a non-finite value by
// its row and column).
void check_weights(const std::string& source, const float* weights, std::int64_t rows, std::int64_t cols);

// The checks every product job makes (this one's and model/panel_gemm.h's): rows [row_begin,
// row_end) of a (rows, cols) matrix, `inputs` >= 1 input rows (the field named `inputs_field`) of
// x, x_stride floats apart, into y, y_stride floats apart. Throws t2m::Error naming `source` and
// the field at fault.
void check_product(const std::string& source, std::int64_t rows, std::int64_t cols, std::int64_t row_begin,
                   std::int64_t row_end, std::int64_t inputs, const char* inputs_field, const float* x,
                   std::int64_t x_stride, const float* y, std::int64_t y_stride);

// y[s * y_stride + r] = (W x_s)[r] + b[r] for r in [row_begin, row_end), s < batch, with
// x_s = x + s * x_stride (cols floats). Rows of one layer may be split over threads as jobs.
struct Job {
  Weights weights;
  std::int64_t row_begin = 0, row_end = 0;
  std::int64_t batch = 0;
  const float* x = nullptr;
  std::int64_t x_stride = 0;
  float* y = nullptr;
  std::int64_t y_stride = 0;
  QuantizedInput xq;  // kI8 only, optional: x already rounded by quantize_input (x is then not read)
  const float* xr = nullptr;  // kBF16 only, optional: x rounded by round_bf16_input (row s at xr + s * cols)
  // The weights are read from the cache many times over (linear_rows over many rows): AVX-512's
  // float32 tile then takes four weight rows an input load rather than one weight stream (as it
  // does anyway for a job's samples after the first four when its rows fit L2). The same sums.
  bool cached = false;

  // Throws t2m::Error naming `source` and the field at fault. run() does not check (the hot path).
  void validate(const std::string& source) const;
  void run() const;          // chosen_isa()
  void run(Isa isa) const;   // a path the CPU lacks: t2m::Error
};

}  // namespace t2m::gemv
