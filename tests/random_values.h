// Seeded normally distributed test inputs (weights, inputs of the kernel tests).
#pragma once

#include <cstdint>
#include <random>
#include <vector>

namespace t2m::test {

inline std::vector<float> random_values(std::size_t n, std::uint32_t seed, float scale = 1.0f) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal(0.0f, scale);
  std::vector<float> v(n);
  for (float& x : v) x = normal(rng);
  return v;
}

}  // namespace t2m::test
