// `t2m train <stage>`: the official training recipe (docs/official_t2m.md §4) on the CPU. Torch-free header.
//
// Stages, in the order `all` runs them (each needs the ones before it where noted):
//   autoencoder  snippet encoder/decoder: L1 + 0.001 sparsity + 0.001 smoothness on 24-frame windows
//   length       text2length: cross entropy over the 50 length classes
//   generator    temporal VAE: SmoothL1 on motion and codes + lambda_KL KL(post||prior) / (B S), teacher
//                forcing decided per batch, the length curriculum with early stopping, mov_enc frozen and
//                mov_dec fine-tuned at 0.1 lr (needs autoencoder)
//   evaluator    text-motion matching: contrastive loss, margin 10, shifted negatives, frozen movement
//                encoder from the autoencoder (needs autoencoder)
//
// <out>/meta/{mean,std}.npy: the feature-scaled statistics every stage trains with.
// <out>/<stage>/latest.json + latest.<step>.safetensors, best.json + best.<step>.safetensors: weights,
// Adam states and RNG states in the safetensors file, counters, losses and the file's SHA-256 in the JSON
// sidecar (both written atomically; the JSON is the commit point). --resume continues from latest.json
// exactly: the same batches, noise and losses as an uninterrupted run. A checkpoint whose weights file is
// missing, truncated or does not match its sidecar is refused with a message naming the file.
// <out>/bundle/: a model bundle (model/bundle.h), written after each stage once a generator exists.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "model/train_config.h"

namespace t2m::train {

enum class Stage { Autoencoder, Length, Generator, Evaluator };
const char* stage_name(Stage stage);  // "autoencoder", "length", "generator", "evaluator"
std::optional<Stage> parse_stage(const std::string& name);
const std::vector<Stage>& all_stages();

struct TrainOptions {
  std::filesystem::path data;     // HumanML3D-layout dataset folder
  std::filesystem::path out;      // training folder
  std::filesystem::path vectors;  // word vectors: GloVe text, or a (N, 300) .npy with `words`
  std::filesystem::path words;    // words.txt for a .npy matrix
  TrainConfig config;
  bool resume = false;
  bool progress = true;           // progress bar on stderr
  std::FILE* log = stderr;        // one line per epoch; null: silent
  std::vector<std::string> command;  // recorded in the bundle's provenance
  // Stop (after writing the latest checkpoint) once this run has made this many steps: simulates an
  // interruption in tests. < 0: never.
  std::int64_t stop_after_steps = -1;
};

struct EpochRecord {
  int epoch = 0;           // global (sub-)epoch counter
  int schedule_len = 0;    // generator only (0: a bucketed epoch, every length)
  double train_loss = 0;   // mean over the epoch's batches
  double val_loss = 0;
};

struct StageResult {
  Stage stage = Stage::Autoencoder;
  std::vector<double> step_losses;   // every step of this run, in order
  std::vector<EpochRecord> epochs;   // every epoch finished so far (resumed runs include earlier ones)
  std::int64_t steps = 0;            // total optimizer steps, resumed ones included
  double best_val = 0;
  bool finished = false;             // false when stopped by stop_after_steps
  double seconds = 0;                // wall clock of this stage, resumed runs included
};

// Runs one stage. Every bad input (dataset, vectors, config, missing earlier stage, a checkpoint that
// does not match the config, a corrupt checkpoint) is a t2m::Error raised before training starts.
StageResult train_stage(Stage stage, const TrainOptions& options);
// The four stages in order (a finished stage is skipped when resuming).
std::vector<StageResult> train_all(const TrainOptions& options);

// Writes <out>/bundle from the stages trained so far (needs the generator). Returns the bundle folder.
std::filesystem::path write_trained_bundle(const TrainOptions& options);

// Seconds per training step of `stage` at `config`'s sizes on random inputs of the right shapes
// (generator at `schedule_len` codes), after one warm-up step; for the benchmarks and the report.
double time_training_step(Stage stage, const TrainConfig& config, int steps, int schedule_len = 49);

}  // namespace t2m::train
