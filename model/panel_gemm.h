// Matrix products y = x W^T of float32 weights with a run of input rows (49-196 a sample): the
// snippet decoder's and encoder's convolutions, where each weight is used for many rows and the
// products are bound by arithmetic, not by reading the weights (model/batched_gemv.h is for that).
//
// Every output is one sum in the order of k, by fused multiply-adds from zero:
//   y[m][r] = fma(x[m][K-1], W[r][K-1], ... fma(x[m][1], W[r][1], x[m][0] * W[r][0]))
// whatever the blocking, the rows asked for, the thread or the instruction set, so the portable,
// AVX2 and AVX-512 code agree bit for bit and a sample's numbers do not depend on the machine (a
// BLAS picks its kernels, and so its sums' order, by the CPU it finds). The vector code keeps one
// lane per output, so the order of k within a lane is the portable order.
//
// The weights are packed once into panels of kPanel rows interleaved along k (panel p, column k:
// rows 16p..16p+15 side by side, one 64-byte line; the last panel padded with zero rows), so a
// tile reads each k's 16 weights with one load and each input once per 16 or 32 outputs. Torch-free.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "model/batched_gemv.h"  // Isa, chosen_isa

namespace t2m::gemm {

struct PanelWeights {
  static constexpr std::int64_t kPanel = 16;  // rows a panel
  std::int64_t rows = 0, cols = 0;
  gemv::AlignedVector<float> data;  // panels() * cols * kPanel, 64-byte aligned: a panel's column is one line
  std::vector<float> bias;          // rows values or none (not added by Job::run)
  std::int64_t panels() const { return (rows + kPanel - 1) / kPanel; }
  // W[r][k] as packed.
  float at(std::int64_t r, std::int64_t k) const {
    return data[static_cast<std::size_t>(((r / kPanel) * cols + k) * kPanel + r % kPanel)];
  }
};
// `weights` (rows, cols) row-major, `bias` rows values or null. Throws t2m::Error naming `source`
// for empty sizes, null data or non-finite weights.
PanelWeights pack(const float* weights, const float* bias, std::int64_t rows, std::int64_t cols,
                  const std::string& source);

// y[m * y_stride + r] = sum over k of x[m * x_stride + k] * W[r][k] (no bias) for m < count and r
// in [row_begin, row_end). row_begin is a multiple of kPanel, and so is row_end unless it is the
// last row, so that rows of one matrix can be split over threads as jobs.
struct Job {
  const PanelWeights* weights = nullptr;
  std::int64_t row_begin = 0, row_end = 0;
  const float* x = nullptr;
  std::int64_t x_stride = 0;
  std::int64_t count = 0;  // rows of x
  float* y = nullptr;
  std::int64_t y_stride = 0;

  // Throws t2m::Error naming `source` and the field at fault. run() does not check (the hot path).
  void validate(const std::string& source) const;
  void run() const;             // gemv::chosen_isa()
  void run(gemv::Isa isa) const;  // a path the CPU lacks: t2m::Error
};

// The whole product of `count` rows of x (w.cols floats each, contiguous) into y (w.rows floats a
// row), on the calling thread.
void multiply(const PanelWeights& w, const float* x, std::int64_t count, float* y);

}  // namespace t2m::gemm
