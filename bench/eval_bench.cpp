// One replication of `t2m eval` (model/evaluation.h) at the released t2m network sizes (random weights;
// 300-d word vectors) on a synthetic test split of `items` clips, 80..199 frames (mean ~140, as
// HumanML3D's test clips), generated with the real lengths. Two programs' worth of numbers:
//   BM_EvaluatorPasses  the evaluator alone (real set, FID reference, the set and the MultiModality
//                       motions; the real crops stand in for generated motions)
//   BM_Replication      the same plus the generator
// Per replication the official protocol embeds 3 x 4,384 + 100 x 30 motions and generates 4,384 +
// 100 x 29; the counters give per-row and per-motion times to scale by.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <string>

#include "model/bundle.h"
#include "model/evaluation.h"
#include "model/safetensors.h"
#include "skeleton/npy.h"

namespace {

namespace fs = std::filesystem;
using namespace t2m;

constexpr int kDim = 263;
constexpr int kWordDim = 300;
constexpr int kMmSamples = 8;
constexpr int kMmRepeats = 30;

struct Setup {
  fs::path root;
  std::unique_ptr<bundle::Bundle> b;
  ~Setup() {
    std::error_code ec;
    fs::remove_all(root, ec);
  }
};

// Synthetic clips with captions over a small vocabulary, Mean/Std, test.txt.
void write_dataset(const fs::path& dir, int items, std::mt19937& rng) {
  fs::create_directories(dir / "new_joint_vecs");
  fs::create_directories(dir / "texts");
  const char* verbs[] = {"walk", "run", "jump", "wave", "kick", "turn"};
  const char* where[] = {"forward", "left", "right", "back"};
  std::ofstream list(dir / "test.txt");
  std::uniform_int_distribution<int> length(80, 199);
  for (int i = 0; i < items; ++i) {
    char id[16];
    std::snprintf(id, sizeof id, "%06d", i);
    const int frames = length(rng);
    std::vector<float> m(static_cast<std::size_t>(frames) * kDim);
    for (int f = 0; f < frames; ++f)
      for (int d = 0; d < kDim; ++d) m[static_cast<std::size_t>(f) * kDim + d] = std::sin(0.05f * (i % 7 + 1) * f + 0.1f * d);
    write_npy(dir / "new_joint_vecs" / (std::string(id) + ".npy"), m.data(),
              {static_cast<std::size_t>(frames), static_cast<std::size_t>(kDim)});
    const std::string v = verbs[i % 6], w = where[(i / 6) % 4];
    std::ofstream(dir / "texts" / (std::string(id) + ".txt"))
        << "a person " << v << "s " << w << "#a/DET person/NOUN " << v << "/VERB " << w << "/ADV#0.0#0.0\n";
    list << id << "\n";
  }
  std::vector<float> mean(kDim, 0.0f), std_dev(kDim, 0.7f);
  write_npy(dir / "Mean.npy", mean.data(), {static_cast<std::size_t>(kDim)});
  write_npy(dir / "Std.npy", std_dev.data(), {static_cast<std::size_t>(kDim)});
}

// The released sizes with random weights (N(0, 1/fan_in) matrices, small vectors).
void write_bundle(const fs::path& dir, std::mt19937& rng) {
  bundle::BundleContents c;
  c.info = bundle::BundleInfo::t2m();
  c.info.provenance.source = "random weights at the released sizes (eval_bench)";
  c.info.provenance.data = "synthetic";
  c.info.provenance.commands = {"bench/eval_bench.cpp"};
  c.info.provenance.code_version = "bench";
  safetensors::Writer writer;
  for (const bundle::ExpectedTensor& t : bundle::expected_weights(c.info.network, c.info.components)) {
    std::size_t n = 1;
    for (std::int64_t d : t.shape) n *= static_cast<std::size_t>(d);
    std::vector<float> v(n);
    std::normal_distribution<float> normal(
        0.0f, t.shape.size() >= 2 ? 1.0f / std::sqrt(static_cast<float>(t.shape.back())) : 0.1f);
    for (float& x : v) x = normal(rng);
    writer.add_copy(t.name, safetensors::Dtype::F32, t.shape, v.data(), v.size() * sizeof(float));
  }
  c.vocabulary.words = {"sos", "eos", "unk", "a", "person", "walk", "run", "jump", "wave", "kick", "turn",
                        "forward", "left", "right", "back"};
  c.vocabulary.dim = kWordDim;
  std::normal_distribution<float> normal(0.0f, 0.3f);
  for (std::size_t i = 0; i < c.vocabulary.words.size() * kWordDim; ++i) c.vocabulary.vectors.push_back(normal(rng));
  c.info.vocabulary_size = static_cast<int>(c.vocabulary.words.size());
  c.mean.assign(kDim, 0.0f);
  c.std.assign(kDim, 0.7f);
  c.weights = &writer;
  bundle::write_bundle(dir, c);
}

Setup& setup(int items) {
  static std::map<int, std::unique_ptr<Setup>> setups;
  auto& s = setups[items];
  if (!s) {
    s = std::make_unique<Setup>();
    s->root = fs::temp_directory_path() / ("t2m_eval_bench_" + std::to_string(::getpid()) + "_" + std::to_string(items));
    fs::remove_all(s->root);
    std::mt19937 rng(2022);
    write_dataset(s->root / "data", items, rng);
    write_bundle(s->root / "bundle", rng);
    s->b = std::make_unique<bundle::Bundle>(bundle::load_bundle(s->root / "bundle"));
  }
  return *s;
}

eval::EvalSettings settings(int threads) {
  eval::EvalSettings e;
  e.replications = 1;
  e.diversity_times = 100;
  e.mm_samples = kMmSamples;
  e.mm_repeats = kMmRepeats;
  e.threads = threads;
  e.progress = false;
  return e;
}

// Arguments: {items, threads}.
void BM_EvaluatorPasses(benchmark::State& state) {
  const int items = static_cast<int>(state.range(0)), threads = static_cast<int>(state.range(1));
  Setup& s = setup(items);
  eval::Evaluator ev(*s.b, s.root / "data", settings(threads));
  eval::RealMotionSource real;
  for (auto _ : state) benchmark::DoNotOptimize(ev.run({{"real", &real}}, "bench"));
  const double rows = 3.0 * ev.evaluated_items() + kMmSamples * kMmRepeats;
  state.counters["embedded_rows"] = rows;
  state.counters["s_per_row"] = benchmark::Counter(rows, benchmark::Counter::kIsIterationInvariantRate |
                                                             benchmark::Counter::kInvert);
}

void BM_Replication(benchmark::State& state) {
  const int items = static_cast<int>(state.range(0)), threads = static_cast<int>(state.range(1));
  Setup& s = setup(items);
  eval::Evaluator ev(*s.b, s.root / "data", settings(threads));
  eval::GeneratorOptions g;
  g.real_length = true;
  g.threads = threads;
  eval::GeneratorSource source(*s.b, g);
  for (auto _ : state) benchmark::DoNotOptimize(ev.run({{"generated", &source}}, "bench"));
  state.counters["generated_motions"] = ev.evaluated_items() + kMmSamples * (kMmRepeats - 1);
}

BENCHMARK(BM_EvaluatorPasses)->Args({256, 2})->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_Replication)->Args({256, 2})->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
