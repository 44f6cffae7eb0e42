// File formats of skeleton/: BVH parsing (plain and gzip) and FK on a Bandai-Namco clip and a CMU
// clip, the rig map to SMPL-22, the BVH writer, and .npy reads of HumanML3D files. Bytes/s are of
// the uncompressed BVH text (for .gz: text produced per second, decompression included).
#include <filesystem>
#include <string>

#include <benchmark/benchmark.h>
#include <unistd.h>
#include <zlib.h>

#include "skeleton/atomic_file.h"
#include "skeleton/bvh.h"
#include "skeleton/bvh_writer.h"
#include "skeleton/npy.h"
#include "skeleton/rig_map.h"

namespace fs = std::filesystem;

namespace {

const fs::path kShared = T2M_SHARED_DIR;
const fs::path kBandaiGz = kShared / "data/bandai-namco/dataset-1/data/dataset-1_walk_normal_001.bvh.gz";
const fs::path kCmu = "/usr/share/assimp/models/BVH/01_01.bvh";
const fs::path kJoints = kShared / "data/humanml3d/new_joints/012314.npy";
const fs::path kFeatures = kShared / "data/humanml3d/new_joint_vecs/012314.npy";
const fs::path kFeatures64 = kShared / "data/humanml3d/new_joint_vecs/000000.npy";

std::string gunzip(const fs::path& p) {
  std::string out;
  gzFile g = gzopen(p.c_str(), "rb");
  if (!g) return out;
  char buf[65536];
  int n;
  while ((n = gzread(g, buf, sizeof buf)) > 0) out.append(buf, static_cast<std::size_t>(n));
  gzclose(g);
  return out;
}

// The Bandai clip decompressed once into the temp folder, removed at exit.
struct PlainCopy {
  fs::path path;
  PlainCopy() : path(fs::temp_directory_path() / ("t2m_io_bench_walk_" + std::to_string(::getpid()) + ".bvh")) {
    t2m::write_file_atomic(path, gunzip(kBandaiGz));
  }
  ~PlainCopy() {
    std::error_code ec;
    fs::remove(path, ec);
  }
};

const fs::path& plain_bandai() {
  static const PlainCopy copy;
  return copy.path;
}

bool need(benchmark::State& state, const fs::path& p) {
  if (fs::exists(p)) return true;
  state.SkipWithError(("absent: " + p.string()).c_str());
  return false;
}

void BM_BvhParseText(benchmark::State& state) {
  if (!need(state, kBandaiGz)) return;
  const std::string text = gunzip(kBandaiGz);
  for (auto _ : state) benchmark::DoNotOptimize(t2m::parse_bvh(text, "walk").values.data());
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(text.size()));
}

void BM_BvhReadPlainFile(benchmark::State& state) {
  if (!need(state, kBandaiGz)) return;
  const fs::path& p = plain_bandai();
  for (auto _ : state) benchmark::DoNotOptimize(t2m::read_bvh(p).values.data());
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(fs::file_size(p)));
}

void BM_BvhReadGzipFile(benchmark::State& state) {
  if (!need(state, kBandaiGz)) return;
  const std::int64_t text_bytes = static_cast<std::int64_t>(gunzip(kBandaiGz).size());
  for (auto _ : state) benchmark::DoNotOptimize(t2m::read_bvh(kBandaiGz).values.data());
  state.SetBytesProcessed(state.iterations() * text_bytes);
}

void BM_BvhReadCmuFile(benchmark::State& state) {
  if (!need(state, kCmu)) return;
  for (auto _ : state) benchmark::DoNotOptimize(t2m::read_bvh(kCmu).values.data());
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(fs::file_size(kCmu)));
}

// FK of every frame at the file's rate; items = frames.
void BM_BvhPositions(benchmark::State& state) {
  if (!need(state, kBandaiGz)) return;
  const t2m::BvhMotion m = t2m::read_bvh(kBandaiGz);
  for (auto _ : state) benchmark::DoNotOptimize(t2m::bvh_positions(m).positions.data());
  state.SetItemsProcessed(state.iterations() * m.num_frames);
}

// The whole import of one clip: gzip read, parse, resample to 20 fps, map to SMPL-22. Items = clips.
void BM_BandaiClipToSmpl22(benchmark::State& state) {
  if (!need(state, kBandaiGz)) return;
  for (auto _ : state) benchmark::DoNotOptimize(t2m::bvh_to_t2m_joints(t2m::read_bvh(kBandaiGz)).positions.data());
  state.SetItemsProcessed(state.iterations());
}

void BM_CmuClipToSmpl22(benchmark::State& state) {
  if (!need(state, kCmu)) return;
  for (auto _ : state) benchmark::DoNotOptimize(t2m::bvh_to_t2m_joints(t2m::read_bvh(kCmu)).positions.data());
  state.SetItemsProcessed(state.iterations());
}

// IK + Euler + text + atomic write of a 170-frame HumanML3D motion. Items = frames.
void BM_WriteT2mBvh(benchmark::State& state) {
  if (!need(state, kJoints)) return;
  const t2m::JointMotion j = t2m::read_joints_npy(kJoints);
  const fs::path out = fs::temp_directory_path() / ("t2m_io_bench_" + std::to_string(::getpid()) + ".bvh");
  for (auto _ : state) t2m::write_t2m_bvh(out, j);
  fs::remove(out);
  state.SetItemsProcessed(state.iterations() * j.num_frames);
}

void BM_NpyReadJoints(benchmark::State& state) {
  if (!need(state, kJoints)) return;
  for (auto _ : state) benchmark::DoNotOptimize(t2m::read_joints_npy(kJoints).positions.data());
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(fs::file_size(kJoints)));
  state.SetItemsProcessed(state.iterations());
}

void BM_NpyReadFeaturesF4(benchmark::State& state) {
  if (!need(state, kFeatures)) return;
  for (auto _ : state) benchmark::DoNotOptimize(t2m::read_features_npy(kFeatures).values.data());
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(fs::file_size(kFeatures)));
  state.SetItemsProcessed(state.iterations());
}

void BM_NpyReadFeaturesF8(benchmark::State& state) {
  if (!need(state, kFeatures64)) return;
  for (auto _ : state) benchmark::DoNotOptimize(t2m::read_features_npy(kFeatures64).values.data());
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(fs::file_size(kFeatures64)));
  state.SetItemsProcessed(state.iterations());
}

}  // namespace

BENCHMARK(BM_BvhParseText)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BvhReadPlainFile)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BvhReadGzipFile)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BvhReadCmuFile)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BvhPositions)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BandaiClipToSmpl22)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CmuClipToSmpl22)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WriteT2mBvh)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NpyReadJoints)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_NpyReadFeaturesF4)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_NpyReadFeaturesF8)->Unit(benchmark::kMicrosecond);
