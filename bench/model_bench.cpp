// One whole text-to-motion generation (CompTrainerV6.generate: text encoder, 49 prior/attention/
// generator steps, snippet decoder) at the released t2m sizes with randomly initialised weights,
// 196 frames, a 12-token caption, batch 1 and 4, on 1 and 2 torch threads. Medians via repetitions.
#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Parallel.h>
#include <benchmark/benchmark.h>

#include "model/t2m_nets.h"

namespace {

constexpr std::int64_t kFrames = 196;
constexpr std::int64_t kTokens = 12;
constexpr std::uint64_t kSeed = 2022;

t2m::nets::T2MGenerator& shared_generator() {
  static t2m::nets::T2MGenerator generator = [] {
    t2m::nets::T2MGenerator g(t2m::nets::NetConfig::t2m());
    at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(kSeed);
    t2m::nets::init_official(*g, gen);
    g->eval();
    return g;
  }();
  return generator;
}

// Arguments: {batch, threads}.
void BM_Generate196Frames(benchmark::State& state) {
  const std::int64_t batch = state.range(0);
  at::set_num_threads(static_cast<int>(state.range(1)));
  torch::NoGradGuard no_grad;
  auto& generator = shared_generator();
  const auto& c = generator->config;
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(kSeed);
  const auto words = torch::randn({batch, kTokens, c.dim_word}, gen);
  const auto pos = torch::zeros({batch, kTokens, c.dim_pos_ohot}).index_fill_(2, torch::tensor({3}), 1.0);
  const auto cap_lens = torch::full({batch}, kTokens, torch::kInt64);
  const auto m_lens = torch::full({batch}, kFrames, torch::kInt64);
  for (auto _ : state) {
    const auto g = generator->generate(words, pos, cap_lens, m_lens, t2m::nets::seeded_noise(gen));
    benchmark::DoNotOptimize(g.motions.data_ptr());
  }
  state.SetItemsProcessed(state.iterations() * batch);  // motions per second
}
BENCHMARK(BM_Generate196Frames)
    ->ArgNames({"batch", "threads"})
    ->Args({1, 1})
    ->Args({1, 2})
    ->Args({4, 1})
    ->Args({4, 2})
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true)
    ->UseRealTime();

}  // namespace
