// libtorch 1.13's CPU generator (at::CPUGeneratorImpl) and the two draws the generation pipeline
// makes from it, reproduced without torch so that generation can stop linking libtorch
// (tests/torch_random_test.cpp compares with libtorch itself). Bit for bit, in portable code: the
// same seed gives the same values on every machine, with or without AVX2 or FMA.
//
// What is reproduced (read from libtorch 1.13: ATen/CPUGeneratorImpl.cpp, ATen/core/MT19937RNGEngine.h,
// ATen/core/DistributionsHelper.h, ATen/core/TransformationHelper.h,
// ATen/native/cpu/DistributionTemplates.h, ATen/native/cpu/avx_mathfun.h, ATen/native/Distributions.cpp):
//   - the engine is the reference mt19937 seeded with the low 32 bits of the seed; random() is one
//     output, random64() two (the first one the high half);
//   - randn of n >= 16 floats is torch's AVX2 kernel, `normal_fill_AVX2`: Box-Muller 16 values at a
//     time with avx_mathfun's log256_ps and sincos256_ps (Cephes polynomials), emulated lane by
//     lane, including the FMAs GCC fused them with. torch's own bits here depend on the CPU
//     capability it dispatches to: AVX2, and AVX512 too (1.13 registers no AVX512 normal kernel,
//     REGISTER_NO_AVX512_DISPATCH(normal_stub), so it falls back to AVX2), run normal_fill_AVX2;
//     only the DEFAULT capability (ATEN_CPU_CAPABILITY=default, or a CPU without AVX2 and FMA) runs
//     the scalar `normal_fill` (glibc's logf/cosf/sinf), whose floats differ in about 38% of the
//     values, by up to ~2e-6. The AVX2 one is what torch runs by default on the overwhelming majority
//     of x86 machines (any with AVX2 and FMA), and what past outputs were made with, so it is the
//     one randn gives, on every machine. The
//     uniforms transformed, their order, the tail redraw and the draws consumed are the same on both;
//   - randn of n < 16 floats is one normal_distribution<double> draw per element (the same on every
//     capability), which keeps the second Box-Muller value in the generator for the next such draw
//     (the `cached_normal_` here);
//   - multinomial(p, 1, replacement=false) is the exponential trick: q_i ~ Exp(1) from one random64
//     each, then the first index of the largest p_i / q_i.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

namespace t2m::runtime {

// libtorch 1.13's CPU generator (at::CPUGeneratorImpl, an mt19937) and the two draws generation
// makes from it, reproduced bit for bit without linking torch.
class TorchCpuGenerator {
 public:
  // As at::make_generator<at::CPUGeneratorImpl>(seed): only the low 32 bits of the seed matter.
  explicit TorchCpuGenerator(std::uint64_t seed);

  // What torch::randn({n}, gen, torch::kFloat32) writes (n >= 1), and leaves the generator as it does.
  // torch::randn({rows, cols}) of a contiguous tensor is the same as n = rows*cols.
  // For n >= 16 the values are those of torch's AVX2 (and AVX512) capability, see above; the
  // generator is left as on every capability. About 10 ns a float (6272 in ~65 us on one 2.1 GHz
  // core, with SSE2 only).
  // n < 1 or a null `out`: std::invalid_argument, and nothing is drawn.
  void randn(float* out, std::int64_t n);

  // What torch::multinomial(p, 1, /*replacement=*/false, gen).item<int64_t>() returns for a 1-d
  // float64 tensor p of n >= 1 non-negative entries with a positive sum, and leaves the generator as
  // it does. n < 1, a null `p`, an entry that is negative, infinite or NaN, or no positive entry:
  // std::invalid_argument (torch refuses these too), and nothing is drawn.
  std::int64_t multinomial_one(const double* p, std::int64_t n);

 private:
  // The Box-Muller kernel for n >= 16: torch's AVX2/AVX512 one (what randn uses) or its DEFAULT
  // one, the scalar normal_fill (tests/torch_random_test.cpp checks it under
  // ATEN_CPU_CAPABILITY=default, through TorchCpuGeneratorTestAccess).
  enum class NormalKernel { kAvx2, kDefault };
  void fill_normal(float* out, std::int64_t n, NormalKernel kernel);
  friend struct TorchCpuGeneratorTestAccess;

  // The reference MT19937 (at::mt19937: the same engine as std::mt19937, seeded from a 32-bit seed
  // and tempered the same way, so its outputs are torch's random() numbers one for one), on 32-bit
  // words and with a bulk draw.
  class Mt19937 {
   public:
    explicit Mt19937(std::uint32_t seed);
    std::uint32_t next();
    // n at::uniform_real_distribution<float>(0, 1) draws: n outputs, the low 24 bits of each
    // times 2^-24.
    void uniform_floats(float* out, std::int64_t n);

   private:
    static constexpr int kStateSize = 624;
    void twist();
    std::array<std::uint32_t, kStateSize> state_;
    int index_;  // of the next word to temper; kStateSize: twist first
  };

  std::uint32_t random() { return engine_.next(); }
  std::uint64_t random64();
  double uniform_double();  // at::uniform_real_distribution<double>(0, 1)
  double normal_double();   // at::normal_distribution<double>(0, 1)

  Mt19937 engine_;
  // CPUGeneratorImpl's next_double_normal_sample_: the sine half of the last Box-Muller pair that
  // normal_distribution<double> drew. randn of >= 16 floats neither reads nor writes it; the
  // float cache (next_float_normal_sample_) is used by no path reproduced here.
  std::optional<double> cached_normal_;
};

}  // namespace t2m::runtime
