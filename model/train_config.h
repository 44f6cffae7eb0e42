// The training recipe as a plain struct with the official defaults (docs/official_t2m.md §4), overridable from a
// JSON file. Torch-free.
//
// JSON: every key optional, unknown keys and wrong types are errors naming the key:
//   {"dataset": "t2m" | "kit", "seed": 0, "threads": 2, "checkpoint_every": 500, "bundle_f16": false,
//    "network": {<NetConfig fields to override>},
//    "autoencoder": {"epochs", "batch_size", "lr", "grad_clip", "max_batches", "val_batches", "window",
//                    "lambda_sparsity", "lambda_smooth"},
//    "length": {"epochs", "batch_size", "lr", "grad_clip", "max_batches", "val_batches"},
//    "generator": {"batch_size", "lr", "grad_clip", "max_batches", "val_batches", "mov_dec_lr_scale",
//                  "lambda_kld", "tf_ratio", "schedule_start", "schedule_end", "max_sub_epochs",
//                  "patience", "max_rise", "bucket_epochs", "bucket_balance", "bucket_max_repeat"},
//    "evaluator": {"epochs", "batch_size", "lr", "grad_clip", "max_batches", "val_batches", "margin"}}
// "dataset" is applied first (it sets the kit/t2m presets), then everything else.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "model/net_config.h"

namespace t2m::train {

struct StageConfig {
  int epochs = 1;          // passes over the data (the generator: max sub-epochs per schedule length)
  int batch_size = 32;
  double lr = 1e-4;
  double grad_clip = 0.5;  // max gradient norm per network; 0: none
  int max_batches = 0;     // per epoch; 0: all (for short budgets and tests)
  int val_batches = 0;     // per validation; 0: all
};

struct TrainConfig {
  std::string dataset = "t2m";  // "t2m" (HumanML3D-like, 263-d) or "kit" (251-d)
  nets::NetConfig network = nets::NetConfig::t2m();
  std::uint64_t seed = 0;
  int threads = 2;               // intra-op threads; 0: all hardware threads
  int checkpoint_every = 500;    // steps between 'latest' checkpoints (and every epoch end)
  bool bundle_f16 = false;       // weights.safetensors in float16
  int min_length = 40;           // min_motion_len (kit 24)
  double feat_bias = 5.0;        // std of root and foot contacts divided by feat_bias ...
  int feat_bias_applications = 2;  // ... this many times (official: twice, /25)

  StageConfig autoencoder{270, 128, 1e-4, 0.0, 0, 0};  // no clipping officially
  int window = 24;
  double lambda_sparsity = 0.001;
  double lambda_smooth = 0.001;

  StageConfig length{300, 64, 1e-4, 0.5, 0, 0};

  StageConfig generator{50, 32, 2e-4, 0.5, 0, 0};  // epochs = max_sub_epoch per schedule length
  double mov_dec_lr_scale = 0.1;
  double lambda_kld = 0.01;  // kit 0.005
  double tf_ratio = 0.4;
  int schedule_start = 10;   // codes (kit 6)
  int schedule_end = 49;
  int patience = 3;          // validations without improvement before the next schedule length
  double max_rise = 0.1;     // or a validation loss this far above the best
  // Not in the official recipe (0 = none): epochs after the curriculum in which every training clip
  // takes part, batched with clips of about its length (train_data.h length_batches), each epoch
  // max_batches long. The curriculum's last lengths train only the longest clips; on a dataset whose
  // short clips are a kind of motion of their own (runs), the generator forgets that kind.
  int bucket_epochs = 0;
  // Not in the official recipe (0 = uniform): in the bucketed epochs, the clips of an action with n
  // clips take part round(min(bucket_max_repeat, (n_max / n)^bucket_balance)) times (train_data.h
  // content_balance_repeats, from the dataset's index.csv), so rare actions (Bandai-Namco's walk-back,
  // 0.8 % of the clips) are drawn more often. 0.5: the square root. Needs index.csv when > 0.
  double bucket_balance = 0.0;
  int bucket_max_repeat = 4;  // the cap: an action's few clips repeated too often are learnt by heart

  StageConfig evaluator{300, 8, 1e-4, 0.5, 0, 0};  // README: --batch_size 8
  double margin = 10.0;

  static TrainConfig t2m();
  static TrainConfig kit();
  // Throws t2m::Error naming `source` and the field for values that cannot train.
  void validate(const std::string& source) const;
};

// Overrides `base` with the keys of a JSON text; throws t2m::Error naming `source` and the key.
TrainConfig config_from_json(const std::string& text, const std::string& source, TrainConfig base = TrainConfig::t2m());
TrainConfig read_config(const std::filesystem::path& path);
// The whole config as JSON text (recorded with checkpoints and bundles).
std::string config_to_json(const TrainConfig& config);

}  // namespace t2m::train
