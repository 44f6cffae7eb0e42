// FID and the matching metrics at the size of the HumanML3D test set (4,384 texts, 512-d evaluator
// embeddings), float64, on an explicit 2 threads (the machine's cores), set through the one thread
// setter (nets::set_num_threads: the runtime pool, libtorch and OpenBLAS). CPU time is that of the
// whole process (both threads), which stays meaningful when other work shares the cores.
#include <random>

#include <benchmark/benchmark.h>

#include "model/metrics.h"
#include "model/t2m_nets.h"  // nets::set_num_threads: the one setter of every thread count

namespace {

constexpr std::int64_t kSamples = 4384;
constexpr std::int64_t kDim = 512;
constexpr int kThreads = 2;

t2m::metrics::Embeddings gaussian_set(std::uint64_t seed, double shift) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(shift, 1.0);
  t2m::metrics::Embeddings e(kSamples, kDim);
  for (double& v : e.data) v = normal(rng);
  return e;
}

// Statistics of both sets and the Fréchet distance, as one evaluation computes it.
void BM_FidFromEmbeddings(benchmark::State& state) {
  t2m::nets::set_num_threads(kThreads);
  const auto a = gaussian_set(1, 0.0), b = gaussian_set(2, 0.1);
  for (auto _ : state) benchmark::DoNotOptimize(t2m::metrics::fid(a, b).fid);
  state.SetItemsProcessed(state.iterations() * 2 * kSamples);
}
BENCHMARK(BM_FidFromEmbeddings)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

// Only the matrix square root part (two 512×512 symmetric eigendecompositions and products).
void BM_FrechetDistance(benchmark::State& state) {
  t2m::nets::set_num_threads(kThreads);
  const auto ga = t2m::metrics::activation_statistics(gaussian_set(1, 0.0));
  const auto gb = t2m::metrics::activation_statistics(gaussian_set(2, 0.1));
  for (auto _ : state) benchmark::DoNotOptimize(t2m::metrics::frechet_distance(ga, gb).fid);
}
BENCHMARK(BM_FrechetDistance)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

// R-precision and MM-Dist over the 137 batches of 32.
void BM_MatchingMetrics(benchmark::State& state) {
  t2m::nets::set_num_threads(kThreads);
  const auto text = gaussian_set(3, 0.0), motion = gaussian_set(4, 0.0);
  for (auto _ : state) benchmark::DoNotOptimize(t2m::metrics::matching_metrics(text, motion).matching_score);
  state.SetItemsProcessed(state.iterations() * kSamples);
}
BENCHMARK(BM_MatchingMetrics)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

}  // namespace
