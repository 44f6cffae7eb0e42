// LeakyReLU in place over a run of floats, for every torch-free layer of the runtime (the step
// loop's norms, the snippet decoder and encoder, the MLP heads). Torch-free, header-only.
#pragma once

#include <algorithm>
#include <cstdint>

namespace t2m {

// y[i] = y[i] >= 0 ? y[i] : y[i] * slope. For 0 < slope < 1 (the official 0.2) that is
// max(v, slope v), bit for bit (signed zeros and NaN included), which the compiler vectorises as a
// select; the branch form, mispredicted on every other value and not turned into a select under
// the default trapping-math, cost more than the rest of the step's layer norms together. slope is
// taken by value, so no store to y can change it inside the loop.
inline void leaky_relu(float* y, std::int64_t n, float slope) {
  if (slope > 0.0f && slope < 1.0f) {
    for (std::int64_t i = 0; i < n; ++i) y[i] = std::max(y[i], y[i] * slope);
  } else {
    for (std::int64_t i = 0; i < n; ++i) y[i] = y[i] >= 0.0f ? y[i] : y[i] * slope;
  }
}

}  // namespace t2m
