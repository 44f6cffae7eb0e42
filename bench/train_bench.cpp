// Training steps per second of each stage (model/trainer.h) on this machine, at the official sizes
// and at the reduced size proposed for the bundled model (hidden 512 instead of 1024), 2 threads.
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

// The configuration proposed for the bundled model (2 hours on 2 cores, <= 40 MB in float16): also 256
// instead of 512 units in the text GRUs and the attention (the attention's key projection over the 22
// words is recomputed at every step and dominates the reduced generator), the length estimator, and the
// snippet codes and autoencoder.
TrainConfig budget() {
  TrainConfig c = reduced();
  c.network.dim_text_hidden = 256;
  c.network.dim_att_vec = 256;
  c.network.dim_len_hidden = 256;
  c.network.dim_text_hidden_eval = 256;
  c.network.dim_movement_enc_hidden = c.network.dim_movement_dec_hidden = c.network.dim_movement_latent = 256;
  return c;
}

void run(benchmark::State& state, Stage stage, const TrainConfig& config, int schedule_len) {
  const int steps = 3;
  for (auto _ : state) state.SetIterationTime(t2m::train::time_training_step(stage, config, steps, schedule_len));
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
T2M_TRAIN_BENCH(BM_Generator, budget, budget)->Arg(10)->Arg(30)->Arg(49);
T2M_TRAIN_BENCH(BM_Evaluator, budget, budget);
