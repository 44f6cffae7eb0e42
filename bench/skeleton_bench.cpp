// Frames per second of the HumanML3D representation on one core: joints -> features (the whole
// process_file) and features -> joints (recover_from_ric, recover_from_rot), on the real 012314
// clip, or on a clip synthesized from the target skeleton when the shared data is absent.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <benchmark/benchmark.h>

#include "skeleton/features.h"
#include "skeleton/kinematics.h"
#include "skeleton/npy.h"
#include "skeleton/quaternion.h"

namespace t2m {
namespace {

constexpr int kSyntheticFrames = 170;

std::filesystem::path shared_dir() {
  if (const char* env = std::getenv("T2M_SHARED"); env && *env) return env;
  return T2M_SHARED_DIR;
}

// Every joint swinging about a different axis, the root walking along a curve.
JointMotion synthesize() {
  const SkeletonDef& s = t2m_skeleton();
  std::vector<glm::quat> q(static_cast<std::size_t>(kSyntheticFrames) * s.num_joints);
  std::vector<glm::vec3> roots(kSyntheticFrames);
  for (int f = 0; f < kSyntheticFrames; ++f) {
    const float t = f / 20.0f;
    roots[f] = glm::vec3(std::sin(0.3f * t), 0.9f + 0.02f * std::sin(6.0f * t), 1.2f * t);
    for (int j = 0; j < s.num_joints; ++j) {
      const float a = 0.3f * std::sin(4.0f * t + j);
      const glm::vec3 axis = glm::normalize(glm::vec3(std::cos(1.0f * j), 0.5f, std::sin(2.0f * j)));
      q[f * s.num_joints + j] = quat_wxyz(std::cos(a), axis.x * std::sin(a), axis.y * std::sin(a), axis.z * std::sin(a));
    }
  }
  return forward_kinematics(q, roots, s.target_offsets, s, 20.0f);
}

const JointMotion& clip_joints() {
  static const JointMotion m = [] {
    const auto path = shared_dir() / "data/humanml3d/new_joints/012314.npy";
    if (std::filesystem::exists(path)) return read_joints_npy(path);
    std::fprintf(stderr, "skeleton_bench: %s absent, using a synthesized %d-frame clip\n", path.c_str(),
                 kSyntheticFrames);
    return synthesize();
  }();
  return m;
}

const FeatureMotion& clip_features() {
  static const FeatureMotion f = [] {
    const auto path = shared_dir() / "data/humanml3d/new_joint_vecs/012314.npy";
    if (std::filesystem::exists(path)) return read_features_npy(path);
    ProcessFileJob job;
    job.joints = &clip_joints();
    return job.run();
  }();
  return f;
}

void BM_JointsToFeatures(benchmark::State& state) {
  ProcessFileJob job;
  job.joints = &clip_joints();
  for (auto _ : state) {
    FeatureMotion f = job.run();
    benchmark::DoNotOptimize(f.values.data());
  }
  state.SetItemsProcessed(state.iterations() * clip_joints().num_frames);
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(clip_joints().num_frames), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_JointsToFeatures)->Unit(benchmark::kMicrosecond);

// The batch case: one workspace and one output reused across clips (no reallocation).
void BM_JointsToFeaturesReused(benchmark::State& state) {
  ProcessFileWorkspace ws;
  ProcessFileJob job;
  job.joints = &clip_joints();
  job.workspace = &ws;
  FeatureMotion f;
  for (auto _ : state) {
    job.run(f);
    benchmark::DoNotOptimize(f.values.data());
  }
  state.SetItemsProcessed(state.iterations() * clip_joints().num_frames);
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(clip_joints().num_frames), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_JointsToFeaturesReused)->Unit(benchmark::kMicrosecond);

void BM_FeaturesToJointsRic(benchmark::State& state) {
  RecoverFromRicJob job;
  job.features = &clip_features();
  JointMotion out;
  for (auto _ : state) {
    job.run(out);
    benchmark::DoNotOptimize(out.positions.data());
  }
  state.SetItemsProcessed(state.iterations() * clip_features().num_frames);
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(clip_features().num_frames),
                                                  benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_FeaturesToJointsRic)->Unit(benchmark::kMicrosecond);

void BM_FeaturesToJointsRot(benchmark::State& state) {
  RecoverFromRotJob job;
  job.features = &clip_features();
  JointMotion out;
  for (auto _ : state) {
    job.run(out);
    benchmark::DoNotOptimize(out.positions.data());
  }
  state.SetItemsProcessed(state.iterations() * clip_features().num_frames);
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(clip_features().num_frames),
                                                  benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_FeaturesToJointsRot)->Unit(benchmark::kMicrosecond);

void BM_MirrorFeatures(benchmark::State& state) {
  MirrorFeaturesJob job;
  job.features = &clip_features();
  for (auto _ : state) {
    FeatureMotion out = job.run();
    benchmark::DoNotOptimize(out.values.data());
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(clip_features().num_frames),
                                                  benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_MirrorFeatures)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace t2m
