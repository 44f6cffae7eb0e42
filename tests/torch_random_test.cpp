// model/runtime/torch_random.h against libtorch itself: every randn and multinomial_one of
// TorchCpuGenerator must give the bits (floats compared with memcmp) and indices that the same calls
// give on an at::CPUGeneratorImpl of the same seed, and leave the generator where torch leaves it
// (checked by the draws that follow, on one generator per seed: randn of every size class,
// multinomial of the official length-class count, zeros included, interleaved).
//
// torch dispatches its normal kernel on the CPU capability (ATEN_CPU_CAPABILITY=default|avx2|avx512
// forces one). AVX2 runs normal_fill_AVX2 (avx_mathfun's log256_ps/sincos256_ps), which is what
// randn reproduces, and so does AVX512, for which 1.13 registers no normal kernel
// (REGISTER_NO_AVX512_DISPATCH(normal_stub)) and falls back to AVX2. DEFAULT runs the scalar
// normal_fill (other bits for n >= 16): there the randn tests of 16 floats or more are skipped, and
// the private scalar kernel TorchCpuGenerator keeps for it is tested instead. The draws below 16
// floats and the multinomial draws are the same on every capability and always tested.
#include "model/runtime/torch_random.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <ATen/CPUGeneratorImpl.h>

namespace t2m::runtime {
// The friend TorchCpuGenerator names: its scalar DEFAULT-capability kernel, which randn does not use.
struct TorchCpuGeneratorTestAccess {
  static void randn_default_kernel(TorchCpuGenerator& g, float* out, std::int64_t n) {
    g.fill_normal(out, n, TorchCpuGenerator::NormalKernel::kDefault);
  }
};
}  // namespace t2m::runtime

namespace {

using t2m::runtime::TorchCpuGenerator;
using t2m::runtime::TorchCpuGeneratorTestAccess;

const std::vector<std::int64_t> kSizes = {1, 2, 7, 15, 16, 17, 31, 32, 33, 127, 128, 129, 512, 6272};

std::vector<std::uint64_t> seeds() {
  std::vector<std::uint64_t> s;
  for (std::uint64_t i = 0; i <= 300; ++i) s.push_back(i);
  for (std::uint64_t big : {std::uint64_t{0xFFFFFFFFFFFF}, (std::uint64_t{1} << 40) | 7, std::uint64_t{1} << 32,
                            std::uint64_t{0x123456789ABCDEF0}, ~std::uint64_t{0}})
    s.push_back(big);
  return s;
}

// Whether torch's normal kernel for float runs normal_fill_AVX2 in this process: unless
// ATEN_CPU_CAPABILITY forces one, 1.13 picks AVX512 (which falls back to AVX2 for normal_stub) or AVX2
// on a CPU with AVX2 and FMA, and DEFAULT only on an older one.
bool torch_uses_avx2_normal() {
  if (const char* env = std::getenv("ATEN_CPU_CAPABILITY")) {
    const std::string cap = env;
    if (cap == "default") return false;
    if (cap == "avx2" || cap == "avx512") return true;
  }
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}

#define SKIP_UNLESS_AVX2_NORMAL()                                                                            \
  if (!torch_uses_avx2_normal())                                                                           \
  GTEST_SKIP() << "torch runs its DEFAULT capability's scalar normal_fill here (glibc's logf/cosf/sinf): "  \
                  "other bits than normal_fill_AVX2, which randn reproduces (see "                          \
                  "DefaultCapabilityKernelMatchesTorch); unset ATEN_CPU_CAPABILITY, or set avx2 or avx512"

#define SKIP_UNLESS_DEFAULT_NORMAL()                                                                        \
  if (torch_uses_avx2_normal())                                                                            \
  GTEST_SKIP() << "torch runs normal_fill_AVX2 here (what randn is tested against); the DEFAULT "          \
                  "capability's scalar kernel is tested with ATEN_CPU_CAPABILITY=default"

std::string hex(float f) {
  std::uint32_t u = 0;
  std::memcpy(&u, &f, sizeof u);
  std::ostringstream s;
  s << f << " (0x" << std::hex << u << ")";
  return s.str();
}

// One generator of each kind, drawing in lockstep; `ctx` names the seed and the step in failures.
// With `default_kernel`, randn of n >= 16 on our side is the private DEFAULT-capability kernel.
struct Pair {
  explicit Pair(std::uint64_t seed, bool default_kernel = false)
      : ours(seed), torch_gen(at::make_generator<at::CPUGeneratorImpl>(seed)), default_kernel(default_kernel) {}

  ::testing::AssertionResult randn(std::int64_t n) {
    std::vector<float> mine(static_cast<std::size_t>(n));
    if (default_kernel)
      TorchCpuGeneratorTestAccess::randn_default_kernel(ours, mine.data(), n);
    else
      ours.randn(mine.data(), n);
    const torch::Tensor t = torch::randn({n}, torch_gen, torch::kFloat32);
    if (std::memcmp(mine.data(), t.data_ptr<float>(), mine.size() * sizeof(float)) == 0)
      return ::testing::AssertionSuccess();
    std::int64_t i = 0;
    while (std::memcmp(&mine[static_cast<std::size_t>(i)], t.data_ptr<float>() + i, sizeof(float)) == 0) ++i;
    return ::testing::AssertionFailure() << "randn(" << n << "): element " << i << " is "
                                         << hex(mine[static_cast<std::size_t>(i)]) << ", torch "
                                         << hex(t.data_ptr<float>()[i]);
  }

  ::testing::AssertionResult multinomial(const std::vector<double>& p) {
    const auto n = static_cast<std::int64_t>(p.size());
    const std::int64_t mine = ours.multinomial_one(p.data(), n);
    const torch::Tensor probs = torch::tensor(p, torch::kFloat64);
    const std::int64_t theirs = torch::multinomial(probs, 1, /*replacement=*/false, torch_gen).item<std::int64_t>();
    if (mine == theirs) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "multinomial of " << n << " probabilities: " << mine << ", torch "
                                         << theirs;
  }

  TorchCpuGenerator ours;
  at::Generator torch_gen;
  bool default_kernel;
};

// Probability vectors: the sizes generation uses (1, 2 and the 50 length classes), with zeros.
std::vector<double> random_probabilities(std::mt19937& script, int n, double zero_share) {
  std::uniform_real_distribution<double> value(0.0, 1.0);
  std::vector<double> p(static_cast<std::size_t>(n));
  for (double& x : p) x = value(script) < zero_share ? 0.0 : value(script);
  if (std::none_of(p.begin(), p.end(), [](double x) { return x > 0.0; }))
    p[std::uniform_int_distribution<std::size_t>(0, p.size() - 1)(script)] = 0.5;
  return p;
}

std::vector<std::vector<double>> fixed_probabilities() {
  std::vector<std::vector<double>> ps = {{1.0}, {0.25}, {0.3, 0.7}, {0.0, 1.0}, {1.0, 0.0}, {0.5, 0.5}};
  std::vector<double> one_hot(50, 0.0);
  one_hot[37] = 1.0;
  ps.push_back(one_hot);
  std::vector<double> classes(50);  // a length-class softmax: peaked, never zero
  for (int i = 0; i < 50; ++i) classes[static_cast<std::size_t>(i)] = std::exp(-0.05 * (i - 12) * (i - 12));
  ps.push_back(classes);
  std::vector<double> extremes(50, 1e-300);  // not normalized, wide range (torch does not normalize)
  extremes[3] = 1e300;
  extremes[4] = 0.0;
  extremes[40] = 1e-10;
  ps.push_back(extremes);
  return ps;
}

void expect_refused(const std::function<void()>& fn, const std::string& part) {
  try {
    fn();
    ADD_FAILURE() << "no std::invalid_argument (expected one naming '" << part << "')";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << "message lacks '" << part << "': " << e.what();
  }
}

TEST(TorchCpuGenerator, RefusesInvalidInputsWithoutDrawing) {
  Pair g(42);
  float out[4] = {};
  expect_refused([&] { g.ours.randn(out, 0); }, "argument n");
  expect_refused([&] { g.ours.randn(out, -3); }, "argument n");
  expect_refused([&] { g.ours.randn(nullptr, 4); }, "argument out");

  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const std::vector<std::vector<double>> bad = {{0.2, -0.1, 0.9}, {0.0, 0.0}, {0.0}, {0.5, nan}, {nan},
                                                {0.5, inf},        {-0.0, -0.0}, {-inf, 1.0}};
  for (const auto& p : bad) {
    expect_refused([&] { g.ours.multinomial_one(p.data(), static_cast<std::int64_t>(p.size())); }, "argument p");
    // torch refuses the same vectors, before drawing anything (the draws below still agree).
    EXPECT_THROW(torch::multinomial(torch::tensor(p, torch::kFloat64), 1, false, g.torch_gen), c10::Error);
  }
  const double one = 1.0;
  expect_refused([&] { g.ours.multinomial_one(&one, 0); }, "argument n");
  expect_refused([&] { g.ours.multinomial_one(&one, -1); }, "argument n");
  expect_refused([&] { g.ours.multinomial_one(nullptr, 3); }, "argument p");

  // Nothing was drawn on either side: the next draws agree with each other (small sizes, so that
  // this also holds where torch runs its AVX2 normal kernel).
  EXPECT_TRUE(g.randn(1));
  EXPECT_TRUE(g.multinomial({0.1, 0.2, 0.7}));
  EXPECT_TRUE(g.randn(3));
}

// n < 16: one normal_distribution<double> per element; an odd count leaves the sine half cached
// for the next call, whatever other draws come between.
TEST(TorchCpuGenerator, RandnBelowSixteenMatchesTorch) {
  for (std::uint64_t seed : seeds()) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    for (std::int64_t n : kSizes) {
      if (n >= 16) continue;
      Pair fresh(seed);
      ASSERT_TRUE(fresh.randn(n));
    }
    Pair g(seed);
    for (std::int64_t n : {1, 1, 1, 2, 7, 15, 3, 1, 14, 15}) ASSERT_TRUE(g.randn(n));
    ASSERT_TRUE(g.multinomial({0.5, 0.5}));  // between a cached value and its use
    ASSERT_TRUE(g.randn(1));
    ASSERT_TRUE(g.randn(1));
  }
}

// Every size class on fresh generators, then on one generator forwards and backwards.
void expect_sizes_match(bool default_kernel) {
  for (std::uint64_t seed : seeds()) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    for (std::int64_t n : kSizes) {
      Pair fresh(seed, default_kernel);
      ASSERT_TRUE(fresh.randn(n));
    }
    Pair g(seed, default_kernel);
    for (std::int64_t n : kSizes) ASSERT_TRUE(g.randn(n));
    for (auto it = kSizes.rbegin(); it != kSizes.rend(); ++it) ASSERT_TRUE(g.randn(*it));
  }
}

TEST(TorchCpuGenerator, RandnOfSixteenAndMoreMatchesTorch) {
  SKIP_UNLESS_AVX2_NORMAL();
  expect_sizes_match(/*default_kernel=*/false);
}

// On every capability (normal_fill_AVX2 too) randn of n >= 16 consumes what normal_fill does (n
// uniforms, 16 more for a partial block) and leaves the cached normal alone: the draws after it agree
// even where its values are not compared.
TEST(TorchCpuGenerator, RandnOfSixteenAndMoreLeavesTheGeneratorAsTorchDoes) {
  for (std::uint64_t seed : seeds()) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    Pair g(seed);
    ASSERT_TRUE(g.randn(1));  // a cached normal, to be used after the big draws
    for (std::int64_t n : kSizes) {
      if (n < 16) continue;
      std::vector<float> mine(static_cast<std::size_t>(n));
      g.ours.randn(mine.data(), n);
      (void)torch::randn({n}, g.torch_gen, torch::kFloat32);
    }
    ASSERT_TRUE(g.randn(1));
    ASSERT_TRUE(g.randn(3));
    ASSERT_TRUE(g.multinomial({0.2, 0.0, 0.8}));
  }
}

// A contiguous (rows, cols) draw is the n = rows*cols draw (what generation.cpp's noise uses).
TEST(TorchCpuGenerator, RandnOfRowsIsTheFlatDraw) {
  SKIP_UNLESS_AVX2_NORMAL();
  for (std::uint64_t seed : {std::uint64_t{0}, std::uint64_t{7}, std::uint64_t{0xFFFFFFFFFFFF}}) {
    for (std::int64_t rows : {1, 3, 49}) {
      for (std::int64_t cols : {5, 128, 129}) {
        TorchCpuGenerator ours(seed);
        at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(seed);
        std::vector<float> mine(static_cast<std::size_t>(rows * cols));
        ours.randn(mine.data(), rows * cols);
        const torch::Tensor t = torch::randn({rows, cols}, gen, torch::kFloat32);
        ASSERT_EQ(std::memcmp(mine.data(), t.data_ptr<float>(), mine.size() * sizeof(float)), 0)
            << "seed " << seed << ", " << rows << " x " << cols;
      }
    }
  }
}

TEST(TorchCpuGenerator, MultinomialOneMatchesTorch) {
  const std::vector<std::vector<double>> fixed = fixed_probabilities();
  for (std::uint64_t seed : seeds()) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 script(static_cast<std::uint32_t>(seed * 2654435761u + 1));
    Pair g(seed);
    for (const auto& p : fixed) ASSERT_TRUE(g.multinomial(p));
    for (int k = 0; k < 20; ++k) {
      const int n = k % 3 == 0 ? 50 : (k % 3 == 1 ? 2 : 1 + static_cast<int>(script() % 60));
      ASSERT_TRUE(g.multinomial(random_probabilities(script, n, k % 2 == 0 ? 0.5 : 0.0))) << "draw " << k;
      if (k % 5 == 0) {
        ASSERT_TRUE(g.randn(1 + k % 3));  // small randn (cache) between them
      }
    }
  }
}

// Long sequences on one generator: randn of every size class (and other sizes) mixed with
// multinomial draws, each result compared; they run through many mt19937 state refills.
void expect_long_sequences_match(bool default_kernel) {
  const std::vector<std::vector<double>> fixed = fixed_probabilities();
  for (std::uint64_t seed : seeds()) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 script(static_cast<std::uint32_t>(seed) ^ 0x5bd1e995u);
    Pair g(seed, default_kernel);
    const int steps = seed < 8 || seed > 300 ? 2000 : 120;
    for (int step = 0; step < steps; ++step) {
      switch (script() % 6) {
        case 0:
        case 1:
          ASSERT_TRUE(g.randn(kSizes[script() % kSizes.size()])) << "step " << step;
          break;
        case 2:
          ASSERT_TRUE(g.randn(1 + static_cast<std::int64_t>(script() % 700))) << "step " << step;
          break;
        case 3:
          ASSERT_TRUE(g.multinomial(fixed[script() % fixed.size()])) << "step " << step;
          break;
        default: {
          const int n = std::vector<int>{1, 2, 50}[script() % 3];
          ASSERT_TRUE(g.multinomial(random_probabilities(script, n, (script() % 3) * 0.3))) << "step " << step;
        }
      }
    }
  }
}

TEST(TorchCpuGenerator, LongInterleavedSequencesMatchTorch) {
  SKIP_UNLESS_AVX2_NORMAL();
  expect_long_sequences_match(/*default_kernel=*/false);
}

// The private scalar kernel against torch's DEFAULT capability, as randn is against AVX2 above.
TEST(TorchCpuGenerator, DefaultCapabilityKernelMatchesTorch) {
  SKIP_UNLESS_DEFAULT_NORMAL();
  expect_sizes_match(/*default_kernel=*/true);
  if (HasFatalFailure()) return;
  expect_long_sequences_match(/*default_kernel=*/true);
}

}  // namespace
