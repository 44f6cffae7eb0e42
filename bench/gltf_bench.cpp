// glTF export of a 196-frame motion (the model's longest): the rig solve shared with BVH, the
// glTF bytes (.glb and .gltf), resampling to 60 fps, and the whole file write (atomic, fsynced),
// beside the BVH writer for scale.
#include <cmath>
#include <filesystem>
#include <string>
#include <unistd.h>

#include <benchmark/benchmark.h>
#include <glm/gtc/quaternion.hpp>

#include "skeleton/bvh_writer.h"
#include "skeleton/gltf_writer.h"
#include "skeleton/kinematics.h"
#include "skeleton/resample.h"
#include "skeleton/skeleton_def.h"

namespace {

t2m::JointMotion motion196() {
  const t2m::SkeletonDef& s = t2m::t2m_skeleton();
  std::vector<glm::quat> rot;
  std::vector<glm::vec3> roots;
  for (int f = 0; f < 196; ++f) {
    for (int j = 0; j < 22; ++j)
      rot.push_back(glm::angleAxis(0.8f * std::sin(0.2f * f + j), glm::normalize(glm::vec3(1.0f, j % 3, 0.5f))));
    roots.emplace_back(0.0f, 0.9f, 0.06f * f);
  }
  return t2m::forward_kinematics(rot, roots, s.target_offsets, s, 20.0f);
}

const t2m::JointMotion& joints() {
  static const t2m::JointMotion m = motion196();
  return m;
}
const t2m::RigAnimation& rig() {
  static const t2m::RigAnimation r = t2m::t2m_rig_animation(joints());
  return r;
}

void BM_RigSolve(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(t2m::t2m_rig_animation(joints()));
}
BENCHMARK(BM_RigSolve)->Unit(benchmark::kMillisecond);

void BM_GltfBytes(benchmark::State& state) {
  t2m::GltfExportJob job;
  job.rig = &rig();
  job.binary = state.range(0) == 1;
  std::size_t bytes = 0;
  for (auto _ : state) bytes = job.run().size();
  state.counters["bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_GltfBytes)->Arg(1)->Arg(0)->ArgName("glb")->Unit(benchmark::kMillisecond);

void BM_Resample60(benchmark::State& state) {
  t2m::ResampleJob job;
  job.rig = &rig();
  job.fps = 60.0;
  for (auto _ : state) benchmark::DoNotOptimize(job.run());
}
BENCHMARK(BM_Resample60)->Unit(benchmark::kMillisecond);

// What `t2m motion convert joints.npy out.glb` does after reading: solve, bytes, atomic write.
void BM_WriteGlbFile(benchmark::State& state) {
  const std::filesystem::path p = std::filesystem::temp_directory_path() / ("t2m_gltf_bench_" + std::to_string(::getpid()) + ".glb");
  for (auto _ : state) t2m::write_gltf(p, t2m::t2m_rig_animation(joints()));
  std::filesystem::remove(p);
}
BENCHMARK(BM_WriteGlbFile)->Unit(benchmark::kMillisecond);

void BM_WriteBvhFile(benchmark::State& state) {
  const std::filesystem::path p = std::filesystem::temp_directory_path() / ("t2m_gltf_bench_" + std::to_string(::getpid()) + ".bvh");
  for (auto _ : state) t2m::write_t2m_bvh(p, joints());
  std::filesystem::remove(p);
}
BENCHMARK(BM_WriteBvhFile)->Unit(benchmark::kMillisecond);

}  // namespace
