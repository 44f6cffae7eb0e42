// Training steps per second of each stage (model/trainer.h) on this machine, 2 threads: at the
// official sizes, at "reduced" (the official design with 512 instead of 1024 GRU units) and at
// "budget" (the bundled model's configuration). Run with OMP_WAIT_POLICY=PASSIVE, as training is.
// Each benchmark iteration times a few steps on random inputs of the stage's batch shape; the
// reported time is per optimizer step.
#include <benchmark/benchmark.h>

#include "model/trainer.h"

namespace {

using t2m::train::Stage;
using t2m::train::TrainConfig;

TrainConfig official() {
  TrainConfig c = TrainConfig::t2m();
  c.threads = 2;
  return c;
}

// The official design with 512 instead of 1024 hidden units in the prior, posterior, generator and
// evaluator motion GRU.
TrainConfig reduced() {
  TrainConfig c = official();
  c.network.dim_pri_hidden = c.network.dim_pos_hidden = c.network.dim_dec_hidden = 512;
  c.network.dim_motion_hidden_eval = 512;
  return c;
}

// The configuration the bundled model was trained with (assets_spec/train_budget_2h.json, read from
// the source tree): 256 units in the text GRUs, the attention, the length estimator and the snippet
// autoencoder, 512 in the prior, posterior, generator and evaluator motion GRU.
TrainConfig budget() {
  TrainConfig c = t2m::train::read_config(std::string(T2M_SOURCE_DIR) + "/assets_spec/train_budget_2h.json");
  c.threads = 2;
  return c;
}

// Counters: steps/s (optimizer steps, each on one batch of the stage's batch size) and the batch size.
void run(benchmark::State& state, Stage stage, const TrainConfig& config, int schedule_len) {
  const int steps = 3;
  double seconds = 0;
  for (auto _ : state) {
    const double per_step = t2m::train::time_training_step(stage, config, steps, schedule_len);
    seconds = per_step;
    state.SetIterationTime(per_step);
  }
  state.counters["steps/s"] = seconds > 0 ? 1.0 / seconds : 0.0;
  const auto& sc = stage == Stage::Autoencoder ? config.autoencoder
                   : stage == Stage::Length    ? config.length
                   : stage == Stage::Generator ? config.generator
                                               : config.evaluator;
  state.counters["batch"] = sc.batch_size;
}

void BM_Autoencoder(benchmark::State& s, TrainConfig c) { run(s, Stage::Autoencoder, c, 0); }
void BM_Length(benchmark::State& s, TrainConfig c) { run(s, Stage::Length, c, 0); }
void BM_Generator(benchmark::State& s, TrainConfig c) { run(s, Stage::Generator, c, static_cast<int>(s.range(0))); }
void BM_Evaluator(benchmark::State& s, TrainConfig c) { run(s, Stage::Evaluator, c, 0); }

}  // namespace

#define T2M_TRAIN_BENCH(fn, name, cfg) \
  BENCHMARK_CAPTURE(fn, name, cfg())->UseManualTime()->Iterations(1)->Unit(benchmark::kMillisecond)

T2M_TRAIN_BENCH(BM_Autoencoder, official, official);
T2M_TRAIN_BENCH(BM_Autoencoder, reduced, reduced);
T2M_TRAIN_BENCH(BM_Length, official, official);
T2M_TRAIN_BENCH(BM_Generator, official, official)->Arg(10)->Arg(30)->Arg(49);
T2M_TRAIN_BENCH(BM_Generator, reduced, reduced)->Arg(10)->Arg(30)->Arg(49);
T2M_TRAIN_BENCH(BM_Evaluator, official, official);
T2M_TRAIN_BENCH(BM_Evaluator, reduced, reduced);
T2M_TRAIN_BENCH(BM_Autoencoder, budget, budget);
T2M_TRAIN_BENCH(BM_Length, budget, budget);
T2M_TRAIN_BENCH(BM_Generator, budget, budget)->Arg(10)->Arg(30)->Arg(44);  // the data's longest: 44 codes
T2M_TRAIN_BENCH(BM_Evaluator, budget, budget);
