#include "model/panel_gemm.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define T2M_GEMM_X86 1
#endif

#include "model/unrolled.h"
#include "skeleton/error.h"

namespace t2m::gemm {

constexpr std::int64_t kPanel = PanelWeights::kPanel;

PanelWeights pack(const float* weights, const float* bias, std::int64_t rows, std::int64_t cols,
                  const std::string& source) {
  gemv::check_weights(source, weights, rows, cols);
  PanelWeights p;
  p.rows = rows;
  p.cols = cols;
  p.data.assign(static_cast<std::size_t>(p.panels() * cols * kPanel), 0.0f);
  for (std::int64_t r = 0; r < rows; ++r)
    for (std::int64_t k = 0; k < cols; ++k)
      p.data[static_cast<std::size_t>(((r / kPanel) * cols + k) * kPanel + r % kPanel)] = weights[r * cols + k];
  if (bias != nullptr) p.bias.assign(bias, bias + rows);
  return p;
}

void Job::validate(const std::string& source) const {
  if (weights == nullptr || weights->rows < 1 || weights->cols < 1) fail(source, "weights", "no weights");
  const PanelWeights& w = *weights;
  if (w.data.size() != static_cast<std::size_t>(w.panels() * w.cols * kPanel))
    fail(source, "weights", "not packed (" + std::to_string(w.data.size()) + " values for " + std::to_string(w.rows) +
                                " x " + std::to_string(w.cols) + ")");
  gemv::check_product(source, w.rows, w.cols, row_begin, row_end, count, "count", x, x_stride, y, y_stride);
  if (row_begin % kPanel != 0 || (row_end % kPanel != 0 && row_end != w.rows))
    fail(source, "rows", "[" + std::to_string(row_begin) + ", " + std::to_string(row_end) +
                             ") does not start and end on panels of " + std::to_string(kPanel) + " rows");
}

namespace {

// The reference order, one output at a time (CPUs without AVX2, and the tests).
void run_portable(const Job& j) {
  const PanelWeights& w = *j.weights;
  for (std::int64_t m = 0; m < j.count; ++m) {
    const float* x = j.x + m * j.x_stride;
    for (std::int64_t r = j.row_begin; r < j.row_end; ++r) {
      const float* column = w.data.data() + (r / kPanel) * w.cols * kPanel + r % kPanel;
      float acc = 0.0f;
      for (std::int64_t k = 0; k < w.cols; ++k) acc = std::fma(x[k], column[k * kPanel], acc);
      j.y[m * j.y_stride + r] = acc;
    }
  }
}

// The tiles of one run of panels: `Tile<MR>(panel, x, y, valid)` computes MR input rows against the
// panels starting at `panel`, `valid` outputs of the last one kept. Rows of x go MR at a time, the
// last few through the smaller tiles.
template <int MaxRows, typename Table>
void over_rows(const Job& j, const Table& tiles, std::int64_t panels_at_once) {
  const PanelWeights& w = *j.weights;
  const std::int64_t first = j.row_begin / kPanel, last = (j.row_end + kPanel - 1) / kPanel;
  for (std::int64_t p = first; p < last; p += panels_at_once) {
    const std::int64_t np = std::min(panels_at_once, last - p);
    const int valid = static_cast<int>(std::min(kPanel, j.row_end - (p + np - 1) * kPanel));
    const float* panel = w.data.data() + p * w.cols * kPanel;
    const auto& row = tiles[static_cast<std::size_t>(np - 1)];
    std::int64_t m = 0;
    for (; m + MaxRows <= j.count; m += MaxRows)
      row[MaxRows - 1](panel, w.cols, j.x + m * j.x_stride, j.x_stride, j.y + m * j.y_stride + p * kPanel, j.y_stride, valid);
    if (m < j.count)
      row[static_cast<std::size_t>(j.count - m - 1)](panel, w.cols, j.x + m * j.x_stride, j.x_stride,
                                                      j.y + m * j.y_stride + p * kPanel, j.y_stride, valid);
  }
}

using TileFn = void (*)(const float* panel, std::int64_t cols, const float* x, std::int64_t x_stride, float* y,
                        std::int64_t y_stride, int valid);

#ifdef T2M_GEMM_X86

#define T2M_AVX2 __attribute__((target("avx2,fma")))
#define T2M_AVX512 __attribute__((target("avx512f,avx2,fma")))

// ---- AVX2: a panel is two 8-lane vectors; 6 rows x 1 panel = 12 accumulators of the 16 registers.
constexpr int kRows2 = 6;

template <int MR>
T2M_AVX2 void tile2(const float* panel, std::int64_t cols, const float* x, std::int64_t x_stride, float* y,
                    std::int64_t y_stride, int valid) {
  // unrolled(), and the accumulators leave through memory after the loop: with plain loops GCC 12
  // stored all 12 to the stack at every column, and the decoder ran at half the FMA rate (one
  // 196-frame sample on one thread 4.2 ms against 1.2 on the AVX-512 tile, Zen 5).
  __m256 acc[MR][2];
  unrolled<MR>([&](auto m) T2M_AVX2 { acc[m][0] = acc[m][1] = _mm256_setzero_ps(); });
  for (std::int64_t k = 0; k < cols; ++k) {
    const __m256 w0 = _mm256_load_ps(panel + k * kPanel), w1 = _mm256_load_ps(panel + k * kPanel + 8);
    unrolled<MR>([&](auto m) T2M_AVX2 {
      const __m256 xv = _mm256_broadcast_ss(x + m * x_stride + k);
      acc[m][0] = _mm256_fmadd_ps(xv, w0, acc[m][0]);
      acc[m][1] = _mm256_fmadd_ps(xv, w1, acc[m][1]);
    });
  }
  alignas(32) float out[MR][kPanel];
  unrolled<MR>([&](auto m) T2M_AVX2 {
    _mm256_store_ps(out[m], acc[m][0]);
    _mm256_store_ps(out[m] + 8, acc[m][1]);
  });
  for (int m = 0; m < MR; ++m) std::copy(out[m], out[m] + valid, y + m * y_stride);
}

template <std::size_t... I>
constexpr std::array<std::array<TileFn, kRows2>, 1> tiles2(std::index_sequence<I...>) {
  return {{{&tile2<static_cast<int>(I) + 1>...}}};
}

T2M_AVX2 void run_avx2(const Job& j) {
  static constexpr auto kTiles = tiles2(std::make_index_sequence<kRows2>{});
  over_rows<kRows2>(j, kTiles, 1);
}

// ---- AVX-512: a panel is one 16-lane vector; 12 rows x 2 panels = 24 accumulators of the 32.
constexpr int kRows512 = 12;

template <int MR, int NP>
T2M_AVX512 void tile512(const float* panel, std::int64_t cols, const float* x, std::int64_t x_stride, float* y,
                        std::int64_t y_stride, int valid) {
  const std::int64_t panel_floats = cols * kPanel;
  __m512 acc[MR][NP];
  for (int m = 0; m < MR; ++m)
    for (int p = 0; p < NP; ++p) acc[m][p] = _mm512_setzero_ps();
  for (std::int64_t k = 0; k < cols; ++k) {
    __m512 wv[NP];
    for (int p = 0; p < NP; ++p) wv[p] = _mm512_load_ps(panel + p * panel_floats + k * kPanel);
    for (int m = 0; m < MR; ++m) {
      const __m512 xv = _mm512_set1_ps(x[m * x_stride + k]);
      for (int p = 0; p < NP; ++p) acc[m][p] = _mm512_fmadd_ps(xv, wv[p], acc[m][p]);
    }
  }
  const __mmask16 tail = static_cast<__mmask16>((1u << valid) - 1u);
  for (int m = 0; m < MR; ++m)
    for (int p = 0; p < NP; ++p) {
      float* out = y + m * y_stride + p * kPanel;
      if (p + 1 < NP || valid == kPanel)
        _mm512_storeu_ps(out, acc[m][p]);
      else
        _mm512_mask_storeu_ps(out, tail, acc[m][p]);
    }
}

template <int NP, std::size_t... I>
constexpr std::array<TileFn, kRows512> tiles512_row(std::index_sequence<I...>) {
  return {{&tile512<static_cast<int>(I) + 1, NP>...}};
}

T2M_AVX512 void run_avx512(const Job& j) {
  static constexpr std::array<std::array<TileFn, kRows512>, 2> kTiles = {
      tiles512_row<1>(std::make_index_sequence<kRows512>{}), tiles512_row<2>(std::make_index_sequence<kRows512>{})};
  over_rows<kRows512>(j, kTiles, 2);
}

#else

void run_avx2(const Job&) { fail("", "isa", "AVX2 code is not built for this processor"); }
void run_avx512(const Job&) { fail("", "isa", "AVX-512 code is not built for this processor"); }

#endif

}  // namespace

void Job::run() const { run(gemv::chosen_isa()); }

void Job::run(gemv::Isa isa) const {
  if (!gemv::supports(isa)) fail("", "isa", std::string("this CPU lacks the ") + gemv::isa_name(isa) + " path's instructions");
  switch (isa) {
    case gemv::Isa::kAvx512: return run_avx512(*this);
    case gemv::Isa::kAvxVnni:  // the AVX2 code (only int8 products differ)
    case gemv::Isa::kAvx2: return run_avx2(*this);
    case gemv::Isa::kPortable: return run_portable(*this);
  }
}

void multiply(const PanelWeights& w, const float* x, std::int64_t count, float* y) {
  if (count < 1) return;
  Job j;
  j.weights = &w;
  j.row_begin = 0;
  j.row_end = w.rows;
  j.x = x;
  j.x_stride = w.cols;
  j.count = count;
  j.y = y;
  j.y_stride = w.rows;
  j.run();
}

}  // namespace t2m::gemm
