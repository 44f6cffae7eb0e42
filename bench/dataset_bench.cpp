// The dataset builder's per-clip costs on this 2-core machine: captions, their tagging, the
// direction probe, and the whole motion path of one Bandai-Namco take (read .bvh.gz, rig map to
// SMPL-22 at 20 fps, process_file + recover_from_ric, and the same for the mirror).
#include <filesystem>
#include <string>

#include <benchmark/benchmark.h>

#include "model/dataset/captions.h"
#include "model/dataset/directions.h"
#include "model/dataset/tokens.h"
#include "skeleton/bvh.h"
#include "skeleton/features.h"
#include "skeleton/rig_map.h"

namespace fs = std::filesystem;
using namespace t2m::dataset;

namespace {

const fs::path kTake = fs::path(T2M_SHARED_DIR) / "data/bandai-namco/dataset-2/data/dataset-2_walk-turn-left_normal_001.bvh.gz";

void BM_GenerateCaptions(benchmark::State& state) {
  std::uint64_t seed = 0;
  for (auto _ : state) benchmark::DoNotOptimize(generate_captions("walk-turn-left", "old", ++seed));
}
BENCHMARK(BM_GenerateCaptions);

void BM_TokenizeCaption(benchmark::State& state) {
  const Tokenize tokenize = default_tokenizer();
  const std::string caption = "an old man walks forward slowly and turns to the left with a shuffling gait.";
  for (auto _ : state) benchmark::DoNotOptimize(tokenize(caption));
}
BENCHMARK(BM_TokenizeCaption);

void BM_TakeMotionPath(benchmark::State& state) {
  if (!fs::exists(kTake)) {
    state.SkipWithError("Bandai-Namco data absent");
    return;
  }
  for (auto _ : state) {
    const t2m::JointMotion joints = t2m::bvh_to_t2m_joints(t2m::read_bvh(kTake));
    t2m::ProcessFileJob process;
    process.joints = &joints;
    const t2m::FeatureMotion features = process.run();
    t2m::RecoverFromRicJob recover;
    recover.features = &features;
    const t2m::JointMotion new_joints = recover.run();
    t2m::MirrorJointsJob mirror;
    mirror.joints = &joints;
    const t2m::JointMotion mirrored = mirror.run();
    process.joints = &mirrored;
    const t2m::FeatureMotion mfeatures = process.run();
    recover.features = &mfeatures;
    benchmark::DoNotOptimize(recover.run());
    benchmark::DoNotOptimize(probe_directions(new_joints));
  }
}
BENCHMARK(BM_TakeMotionPath)->Unit(benchmark::kMillisecond);

}  // namespace
