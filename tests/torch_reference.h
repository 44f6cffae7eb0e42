// What the runtime's torch-free networks are held to: the largest difference from the torch
// module's output, relative to that output's largest magnitude (float32: 1e-5 is the bar).
#pragma once

#include <torch/torch.h>

#include <algorithm>
#include <cmath>

namespace t2m::test {

// `got` holds want.numel() floats in want's (row-major) order.
inline double max_rel_diff(const float* got, const torch::Tensor& want) {
  const torch::Tensor w = want.to(torch::kFloat32).contiguous();
  const float* p = w.data_ptr<float>();
  double scale = 0.0, diff = 0.0;
  for (std::int64_t i = 0; i < w.numel(); ++i) {
    scale = std::max(scale, std::abs(static_cast<double>(p[i])));
    diff = std::max(diff, std::abs(static_cast<double>(got[i]) - p[i]));
  }
  return diff / std::max(scale, 1e-12);
}

}  // namespace t2m::test
