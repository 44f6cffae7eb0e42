// Text-to-motion generation as users get it (model/sampler.h: tokens -> text encoder -> 49
// prior/attention/generator steps -> snippet decoder -> de-normalised features -> joints), 196 frames:
//   BM_Sample/.../batch:1   the time per sentence as the MLD paper defines AITS (batch 1, model
//                            loaded, text encoding included; a 196-frame target instead of a sampled
//                            length, so the estimator is skipped)
//   BM_Sample/.../batch:4   4 samples of 196 frames in one call
// for the official t2m sizes with random (official-init) weights, in fp32, fp16, int8 and bf16, and
// for the bundled model (assets/default, or $T2M_BUNDLE; skipped with a message when absent) in
// auto (= fp16 for its float16 weights: exact), fp32 and int8.
//   BM_GenerateLoop          T2MGenerator::generate alone (the fast step loop)
//   BM_GenerateModules       the module-by-module loop it replaced (the official calls): before/after
//   BM_LoadSampler           load_bundle + Sampler construction (weights mapped, copied once)
//   BM_LoadBundle            load_bundle alone (checksums, finite scan, expected names and shapes)
//   BM_LoadSamplerBefore     the loading it replaced (all parts built twice, tensors copied twice)
//   BM_MemoryRead            the machine's memory read bandwidth, 1 and 2 threads (GB/s)
//   BM_PrecisionDeviation    one fixed-noise generation in fp32 and in fp16 / int8 / bf16: max
//                            |feature| and joint (metres) differences as counters
// Counters: threads (the Sampler's intra-op threads), motions/s, and the memory-bandwidth bound of
// the step loop: bound_ms = bytes of step weights read per step (in the precision run) x 49 steps /
// the read bandwidth measured in this run on as many threads (BM_MemoryRead's loop, measured once),
// and x_bound = the mean wall time / bound_ms. Wall time ("Time") and the CPU time of the whole
// process ("CPU", all threads) are both reported. Repetitions: --benchmark_repetitions (default 1).
#include <ATen/CPUGeneratorImpl.h>
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <thread>
#include <vector>

#include <glm/geometric.hpp>

#include "model/bundle.h"
#include "model/runtime/thread_pool.h"
#include "model/safetensors_torch.h"
#include "model/sampler.h"
#include "model/t2m_nets.h"

namespace {

namespace fs = std::filesystem;
using namespace t2m;

constexpr int kFrames = 196;
constexpr std::uint64_t kSeed = 2022;
constexpr const char* kCaption = "a person walks forward and turns left";
const std::vector<std::string> kTokens = {"a/DET", "person/NOUN", "walk/VERB", "forward/ADV",
                                          "and/CCONJ", "turn/VERB", "left/ADV"};

// The official t2m sizes, generator and length estimator, official init from a seed, written as a
// bundle in a temporary folder (removed at exit).
struct RandomBundle {
  fs::path dir;
  RandomBundle() {
    dir = fs::temp_directory_path() / ("t2m_model_bench_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const nets::NetConfig config = nets::NetConfig::t2m();
    const unsigned parts = nets::kGenerator | nets::kEstimator;
    nets::T2MNets nets(config, parts);
    nets.init(kSeed);
    safetensors::Writer writer;
    for (const auto& [name, t] : nets.state(parts)) safetensors::add_tensor(writer, name, t);
    bundle::BundleContents c;
    c.info = bundle::BundleInfo::t2m();
    c.info.network = config;
    c.info.components = {bundle::Component::Generator, bundle::Component::LengthEstimator};
    c.info.provenance.source = "random official-init weights (bench/model_bench)";
    c.info.provenance.data = "none (benchmark)";
    c.info.provenance.commands = {"bench/model_bench"};
    c.info.provenance.code_version = "bench";
    c.mean.assign(263, 0.0f);
    c.std.assign(263, 1.0f);
    c.vocabulary.words = {"sos", "eos", "unk", "a", "person", "walk", "forward", "and", "turn", "left"};
    c.vocabulary.dim = static_cast<int>(config.dim_word);
    for (std::size_t w = 0; w < c.vocabulary.words.size(); ++w)
      for (int d = 0; d < c.vocabulary.dim; ++d) c.vocabulary.vectors.push_back(0.3f * std::sin(0.7f * (w + 1) + 0.13f * d));
    c.info.vocabulary_size = static_cast<int>(c.vocabulary.words.size());
    c.weights = &writer;
    bundle::write_bundle(dir, c);
  }
  ~RandomBundle() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

const RandomBundle& random_bundle() {
  static RandomBundle b;
  return b;
}

fs::path bundled_model() {
  if (const char* env = std::getenv("T2M_BUNDLE")) return env;
  return fs::path(T2M_SOURCE_DIR) / "assets" / "default";
}

int all_threads() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

// One loaded Sampler per (bundle, threads, precision), kept for the whole run (the model is loaded).
sampler::Sampler& sampler_for(const fs::path& dir, int threads, sampler::Precision precision) {
  // Never destroyed: a Sampler restores libtorch's thread count when it goes, and at exit
  // libtorch's own statics may be gone first (the process then hung in at::set_num_threads).
  static auto* cache = new std::map<std::string, std::unique_ptr<sampler::Sampler>>;
  const std::string key = dir.string() + "/" + std::to_string(threads) + "/" + sampler::precision_name(precision);
  auto& s = (*cache)[key];
  if (!s) {
    sampler::SamplerOptions o;
    o.threads = threads;
    o.precision = precision;
    s = std::make_unique<sampler::Sampler>(bundle::load_bundle(dir), o);
  }
  return *s;
}

// The bench's precision argument: 0 auto, 1 fp32, 2 fp16, 3 int8, 4 bf16 (the label names it).
constexpr sampler::Precision kPrecisions[] = {sampler::Precision::kAuto, sampler::Precision::kFp32,
                                              sampler::Precision::kFp16, sampler::Precision::kInt8,
                                              sampler::Precision::kBf16};

sampler::SampleRequest request(int n) {
  sampler::SampleRequest r;
  r.text = kCaption;
  if (!fs::exists("/usr/share/wordnet")) r.tokens = kTokens;  // no WordNet: pre-tokenised (no lemmatiser)
  r.num_samples = n;
  r.seed = kSeed;
  r.length = sampler::LengthSpec{kFrames, false};
  return r;
}

// Sums `threads` shares of a 512 MB float array (far beyond the caches): the read bandwidth the step
// loop's weight reads meet. Returns the time of one pass in seconds. BM_MemoryRead and the bound
// counters both time this loop.
constexpr std::size_t kReadFloats = 128u << 20;  // 512 MB
constexpr double kReadBytes = static_cast<double>(sizeof(float)) * kReadFloats;
double read_pass(int threads) {
  static std::vector<float> data(kReadFloats, 1.0f);
  std::vector<double> sums(static_cast<std::size_t>(threads));
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      const std::size_t begin = kReadFloats / threads * t, end = kReadFloats / threads * (t + 1);
      float acc[8] = {};
      for (std::size_t i = begin; i < end; i += 8)
        for (int l = 0; l < 8; ++l) acc[l] += data[i + l];
      sums[static_cast<std::size_t>(t)] = acc[0] + acc[7];
    });
  for (auto& th : pool) th.join();
  benchmark::DoNotOptimize(sums.data());
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Bytes per second read on `threads` threads, measured once per count: the median of 9 passes after
// a second of passes. The first passes over fresh pages read slower (50-55 GB/s against 75-85 later
// on the 2-core Zen 5 VM, 2026-12-24), and the step loop reads the same weights again and again,
// as BM_MemoryRead's many passes do: a bound taken from the first passes was a third too lenient.
double read_bandwidth(int threads) {
  static std::map<int, double> cache;
  auto& bw = cache[threads];
  if (bw == 0) {
    const auto warm_until = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    while (std::chrono::steady_clock::now() < warm_until) read_pass(threads);
    std::vector<double> t;
    for (int i = 0; i < 9; ++i) t.push_back(read_pass(threads));
    std::sort(t.begin(), t.end());
    bw = kReadBytes / t[4];
  }
  return bw;
}

// Bytes of weights (and biases, int8's row scales) the step loop reads per step in `precision`.
double step_bytes(const nets::NetConfig& config, sampler::Precision precision) {
  static std::map<std::string, std::pair<double, double>> cache;  // weights, rows
  const std::string key = std::to_string(config.dim_dec_hidden) + "/" + std::to_string(config.dim_pri_hidden) + "/" +
                          std::to_string(config.dim_movement_latent) + "/" + std::to_string(config.n_layers);
  auto& [weights, rows] = cache[key];
  if (weights == 0) {
    torch::NoGradGuard no_grad;
    nets::T2MGenerator g(config);
    auto add = [&](const torch::Tensor& w) {
      weights += static_cast<double>(w.numel());
      rows += static_cast<double>(w.size(0));
    };
    add(g->att_layer->W_q->weight);
    for (auto* seq : {&g->seq_pri->emb, &g->seq_dec->emb}) add((*seq)[0]->as<torch::nn::Linear>()->weight);
    add(g->seq_pri->mu_net->weight);
    add(g->seq_pri->logvar_net->weight);
    add(g->seq_dec->output[0]->as<torch::nn::Linear>()->weight);
    add(g->seq_dec->output[3]->as<torch::nn::Linear>()->weight);
    for (auto* list : {&g->seq_pri->gru, &g->seq_dec->gru})
      for (std::size_t i = 0; i < (*list)->size(); ++i) {
        const auto* cell = (*list)[i]->as<torch::nn::GRUCell>();
        add(cell->weight_ih);
        add(cell->weight_hh);
      }
  }
  switch (precision) {
    case sampler::Precision::kFp16:
    case sampler::Precision::kBf16: return 2 * weights + 4 * rows;
    case sampler::Precision::kInt8: return weights + 8 * rows;
    default: return 4 * weights + 4 * rows;
  }
}

// The counters bound_ms and x_bound for `seconds` of wall time per iteration.
void bandwidth_counters(benchmark::State& state, const nets::NetConfig& config, sampler::Precision precision,
                        int threads, double seconds) {
  const double bound = step_bytes(config, precision) * 49 / read_bandwidth(threads);
  state.counters["step_MB"] = step_bytes(config, precision) * 1e-6;
  state.counters["bound_ms"] = bound * 1e3;
  state.counters["x_bound"] = seconds / bound;
}

void run_sampler(benchmark::State& state, const fs::path& dir) {
  const int batch = static_cast<int>(state.range(0));
  const int threads = state.range(1) > 0 ? static_cast<int>(state.range(1)) : all_threads();
  const auto precision = kPrecisions[state.range(2)];
  sampler::Sampler& s = sampler_for(dir, threads, precision);
  const sampler::SampleRequest r = request(batch);
  s.sample(r);  // the pool sized for this sampler's threads before the clock starts
  const auto before = t2m::runtime::pool().stats();
  const auto start = std::chrono::steady_clock::now();
  for (auto _ : state) {
    const sampler::SampleResult result = s.sample(r);
    benchmark::DoNotOptimize(result.samples.back().joints.positions.data());
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() /
                         static_cast<double>(std::max<benchmark::IterationCount>(1, state.iterations()));
  const auto after = t2m::runtime::pool().stats();
  bandwidth_counters(state, s.bundle().info.network, s.precision(), s.threads(), seconds);
  // The share of the pool's stages the caller ran alone (overload after a stall, or one chunk).
  state.counters["solo"] = after.stages > before.stages ? static_cast<double>(after.solo - before.solo) /
                                                              static_cast<double>(after.stages - before.stages)
                                                        : 0.0;
  state.counters["threads"] = s.threads();
  state.counters["motions/s"] = benchmark::Counter(static_cast<double>(batch), benchmark::Counter::kIsRate);
  state.SetLabel(sampler::precision_name(s.precision()));  // auto: as resolved
}

// Arguments: {batch, threads (0 = all), precision (kPrecisions)}.
void BM_Sample_RandomT2M(benchmark::State& state) { run_sampler(state, random_bundle().dir); }
BENCHMARK(BM_Sample_RandomT2M)
    ->ArgNames({"batch", "threads", "precision"})
    ->ArgsProduct({{1, 4}, {0, 1}, {1, 2, 3, 4}})
    ->Unit(benchmark::kMillisecond)
    ->ReportAggregatesOnly(true)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

void BM_Sample_Bundled(benchmark::State& state) {
  const fs::path dir = bundled_model();
  if (!fs::exists(dir / bundle::kJsonFile)) {
    state.SkipWithError(("no bundled model at " + dir.string() + " (a checkout without assets/; or set T2M_BUNDLE)").c_str());
    for (auto _ : state) {
    }
    return;
  }
  run_sampler(state, dir);
}
BENCHMARK(BM_Sample_Bundled)
    ->ArgNames({"batch", "threads", "precision"})
    ->ArgsProduct({{1, 4}, {0}, {0, 1, 3}})
    ->Unit(benchmark::kMillisecond)
    ->ReportAggregatesOnly(true)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

// The generator alone at the official sizes (random official init), 12 tokens, fast loop vs modules.
nets::T2MGenerator& shared_generator() {
  static nets::T2MGenerator generator = [] {
    nets::T2MGenerator g(nets::NetConfig::t2m());
    at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(kSeed);
    nets::init_official(*g, gen);
    g->eval();
    return g;
  }();
  return generator;
}

// Arguments: {batch, threads}.
template <bool kModules>
void generate_loop(benchmark::State& state) {
  const std::int64_t batch = state.range(0), tokens = 12;
  const int threads = state.range(1) > 0 ? static_cast<int>(state.range(1)) : all_threads();
  nets::set_num_threads(threads);
  torch::NoGradGuard no_grad;
  auto& generator = shared_generator();
  const auto& c = generator->config;
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(kSeed);
  const auto words = torch::randn({batch, tokens, c.dim_word}, gen);
  const auto pos = torch::zeros({batch, tokens, c.dim_pos_ohot}).index_fill_(2, torch::tensor({3}), 1.0);
  const auto cap_lens = torch::full({batch}, tokens, torch::kInt64);
  const auto m_lens = torch::full({batch}, static_cast<std::int64_t>(kFrames), torch::kInt64);
  for (auto _ : state) {
    const auto g = kModules ? generator->generate_modules(words, pos, cap_lens, m_lens, nets::seeded_noise(gen))
                            : generator->generate(words, pos, cap_lens, m_lens, nets::seeded_noise(gen));
    benchmark::DoNotOptimize(g.motions.data_ptr());
  }
  state.counters["threads"] = threads;
  state.counters["motions/s"] = benchmark::Counter(static_cast<double>(batch), benchmark::Counter::kIsRate);
}
void BM_GenerateLoop(benchmark::State& state) { generate_loop<false>(state); }
void BM_GenerateModules(benchmark::State& state) { generate_loop<true>(state); }
BENCHMARK(BM_GenerateModules)
    ->ArgNames({"batch", "threads"})
    ->Args({1, 0})
    ->Args({4, 0})
    ->Unit(benchmark::kMillisecond)
    ->ReportAggregatesOnly(true)
    ->MeasureProcessCPUTime()
    ->UseRealTime();
BENCHMARK(BM_GenerateLoop)
    ->ArgNames({"batch", "threads"})
    ->Args({1, 0})
    ->Args({4, 0})
    ->Unit(benchmark::kMillisecond)
    ->ReportAggregatesOnly(true)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

// load_bundle (checksums and finite scan on, as `t2m sample` loads) + Sampler construction.
// One 196-frame sample's decoding (49 codes) on one thread at the official sizes: the torch module
// (mov_dec, one thread, as decode_each ran it before) against the runtime's snippet decoder that
// decode_each now uses.
void BM_Decode(benchmark::State& state) {
  const bool runtime_decoder = state.range(0) != 0;
  const int threads = state.range(1) > 0 ? static_cast<int>(state.range(1)) : all_threads();
  nets::set_num_threads(threads, 1);  // as a pipeline: the runtime's pool n, OpenBLAS 1
  torch::NoGradGuard no_grad;
  auto& generator = shared_generator();
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(kSeed);
  const std::int64_t codes = kFrames / generator->config.unit_length;
  const auto z = torch::randn({1, codes, generator->config.dim_movement_latent}, gen);
  for (auto _ : state) {
    const torch::Tensor m = runtime_decoder ? generator->decode_each(z, {codes})[0] : generator->mov_dec(z);
    benchmark::DoNotOptimize(m.data_ptr());
  }
  state.SetLabel(runtime_decoder ? "runtime snippet decoder" : "torch mov_dec");
}
// Arguments: {runtime decoder, threads (0 = all)}: one 196-frame sample.
BENCHMARK(BM_Decode)
    ->ArgNames({"runtime", "threads"})
    ->Args({0, 1})
    ->Args({1, 1})
    ->Args({1, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_LoadSampler(benchmark::State& state) {
  const fs::path dir = random_bundle().dir;
  for (auto _ : state) {
    sampler::SamplerOptions o;
    o.threads = all_threads();
    sampler::Sampler s(bundle::load_bundle(dir), o);
    benchmark::DoNotOptimize(&s);
  }
}
BENCHMARK(BM_LoadSampler)->Unit(benchmark::kMillisecond)->Iterations(3)->MeasureProcessCPUTime()->UseRealTime();

// load_bundle alone (SHA-256 of every file, finite scan of every weight, the expected names/shapes).
void BM_LoadBundle(benchmark::State& state) {
  const fs::path dir = random_bundle().dir;
  for (auto _ : state) benchmark::DoNotOptimize(bundle::load_bundle(dir).weights.get());
}
BENCHMARK(BM_LoadBundle)->Unit(benchmark::kMillisecond)->Iterations(3)->MeasureProcessCPUTime()->UseRealTime();

// The loading this code replaced, for the before/after: the name/shape check and the Sampler each
// built all three parts (the evaluator too), and every tensor was copied twice (file -> tensor ->
// parameter).
void BM_LoadSamplerBefore(benchmark::State& state) {
  const fs::path dir = random_bundle().dir;
  for (auto _ : state) {
    torch::NoGradGuard no_grad;
    const bundle::Bundle b = bundle::load_bundle(dir);
    const nets::T2MNets check_evaluator(b.info.network, nets::kEvaluator);  // expected_weights' evaluator
    nets::T2MNets old(b.info.network);
    const unsigned parts = nets::kGenerator | nets::kEstimator;
    nets::TensorMap tensors;
    for (const auto& view : b.weights->tensors()) tensors.emplace(view.name, safetensors::to_tensor(view));
    old.load(tensors, dir.string(), parts);
    old.eval();
    benchmark::DoNotOptimize(&old);
  }
}
BENCHMARK(BM_LoadSamplerBefore)->Unit(benchmark::kMillisecond)->Iterations(3)->MeasureProcessCPUTime()->UseRealTime();

// A reduced precision against fp32 on the same request and noise (official sizes, random weights):
// the deviation the option costs. Argument: the precision (kPrecisions).
void BM_PrecisionDeviation(benchmark::State& state) {
  const fs::path dir = random_bundle().dir;
  const int threads = all_threads();
  sampler::Sampler& fp32 = sampler_for(dir, threads, sampler::Precision::kFp32);
  sampler::Sampler& reduced = sampler_for(dir, threads, kPrecisions[state.range(0)]);
  const sampler::SampleRequest r = request(4);
  double feature = 0, joint = 0, scale = 0;
  for (auto _ : state) {
    const auto a = fp32.sample(r), b = reduced.sample(r);
    for (std::size_t k = 0; k < a.samples.size(); ++k) {
      const auto& fa = a.samples[k].features.values;
      const auto& fb = b.samples[k].features.values;
      for (std::size_t i = 0; i < fa.size(); ++i) {
        feature = std::max(feature, static_cast<double>(std::abs(fa[i] - fb[i])));
        scale = std::max(scale, static_cast<double>(std::abs(fa[i])));
      }
      const auto& ja = a.samples[k].joints.positions;
      const auto& jb = b.samples[k].joints.positions;
      for (std::size_t i = 0; i < ja.size(); ++i)
        joint = std::max(joint, static_cast<double>(glm::length(ja[i] - jb[i])));
    }
  }
  state.counters["max_feature_diff"] = feature;
  state.counters["max_feature_abs"] = scale;
  state.counters["max_joint_diff_m"] = joint;
  state.SetLabel(sampler::precision_name(reduced.precision()));
}
BENCHMARK(BM_PrecisionDeviation)->ArgName("precision")->DenseRange(2, 4)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

// Memory read bandwidth: `threads` threads each summing its share of a 512 MB float array (far
// beyond the caches), the bound the step loop's weight reads meet. Counter: GB/s.
void BM_MemoryRead(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  for (auto _ : state) read_pass(threads);
  state.counters["GB/s"] = benchmark::Counter(kReadBytes * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_MemoryRead)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->ReportAggregatesOnly(true)->UseRealTime();

}  // namespace
