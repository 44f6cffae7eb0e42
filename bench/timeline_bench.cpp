// A timeline of prompts against the single prompts it is made of (model/timeline.h), on the bundled
// model (assets/default, or $T2M_BUNDLE; skipped with a message when absent), 2 threads:
//   BM_Timeline3x120       one 3-segment timeline of 3 x 120 frames, 4 samples (one motion of 360
//                          frames each: the states and the last code carry over the boundaries)
//   BM_ThreeSinglePrompts  the same three texts as 3 Sampler::sample calls of 120 frames, 4 samples each
// in the bundle's auto precision (fp16 for its float16 weights) and in int8. Counters: frames/s.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <memory>

#include "model/bundle.h"
#include "model/sampler.h"
#include "model/timeline.h"

namespace {

namespace fs = std::filesystem;
using namespace t2m;

const char* kTexts[] = {"a person walks forward", "a man walks forward and turns left",
                        "a person waves with the right hand"};
constexpr int kFrames = 120;
constexpr int kSamples = 4;

fs::path bundle_dir() {
  if (const char* b = std::getenv("T2M_BUNDLE")) return b;
  return fs::path(T2M_SOURCE_DIR) / "assets" / "default";
}

std::unique_ptr<sampler::Sampler> make(generation::Precision precision) {
  sampler::SamplerOptions o;
  o.threads = 2;
  o.precision = precision;
  return std::make_unique<sampler::Sampler>(bundle::load_bundle(bundle_dir()), o);
}

generation::Precision precision_of(std::int64_t arg) {
  return arg == 0 ? generation::Precision::kAuto : generation::Precision::kInt8;
}

void BM_Timeline3x120(benchmark::State& state) {
  if (!fs::exists(bundle_dir())) return state.SkipWithError("no bundle (assets/default or $T2M_BUNDLE)");
  auto s = make(precision_of(state.range(0)));
  timeline::TimelineRequest r;
  for (const char* t : kTexts) r.segments.push_back({t, generation::LengthSpec{kFrames, false}, t});
  r.num_samples = kSamples;
  r.seed = 1;
  for (auto _ : state) benchmark::DoNotOptimize(timeline::generate(s->pipeline(), r));
  state.SetLabel(generation::precision_name(s->precision()));
  state.counters["frames/s"] = benchmark::Counter(3.0 * kFrames * kSamples, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Timeline3x120)->ArgName("int8")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Repetitions(5)
    ->ReportAggregatesOnly(true)->UseRealTime();

void BM_ThreeSinglePrompts(benchmark::State& state) {
  if (!fs::exists(bundle_dir())) return state.SkipWithError("no bundle (assets/default or $T2M_BUNDLE)");
  auto s = make(precision_of(state.range(0)));
  for (auto _ : state)
    for (const char* t : kTexts) {
      sampler::SampleRequest r;
      r.text = t;
      r.num_samples = kSamples;
      r.seed = 1;
      r.length = generation::LengthSpec{kFrames, false};
      benchmark::DoNotOptimize(s->sample(r));
    }
  state.SetLabel(generation::precision_name(s->precision()));
  state.counters["frames/s"] = benchmark::Counter(3.0 * kFrames * kSamples, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ThreeSinglePrompts)->ArgName("int8")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Repetitions(5)
    ->ReportAggregatesOnly(true)->UseRealTime();

}  // namespace
