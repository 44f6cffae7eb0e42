// Sizes of the official T2M networks (BaseOptions defaults + the evaluator wrapper's overrides).
// Torch-free so that bundles and the CLI can read and write it without compiling torch.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json_fwd.hpp>

namespace t2m::nets {

inline constexpr double kLeakySlope = 0.2;  // every LeakyReLU of the official networks
inline constexpr std::int64_t kLengthMlpWidth = 512;  // MotionLenEstimatorBiGRU's hard-coded nd

struct NetConfig {
  std::int64_t dim_pose = 263;  // full feature size; the snippet encoder sees dim_pose - 4
  std::int64_t unit_length = 4;  // frames per snippet code
  std::int64_t dim_word = 300;
  std::int64_t dim_pos_ohot = 15;
  std::int64_t dim_text_hidden = 512;  // text_enc GRU; word/sentence features are twice this
  std::int64_t dim_att_vec = 512;
  std::int64_t dim_z = 128;
  std::int64_t dim_movement_enc_hidden = 512;
  std::int64_t dim_movement_dec_hidden = 512;
  std::int64_t dim_movement_latent = 512;  // snippet code size
  std::int64_t dim_pri_hidden = 1024;
  std::int64_t dim_dec_hidden = 1024;  // also the attention query size (h_dec is the query)
  std::int64_t dim_pos_hidden = 1024;
  std::int64_t n_layers = 1;  // n_layers_pri = n_layers_pos = n_layers_dec
  std::int64_t dim_len_hidden = 512;  // length estimator GRU
  std::int64_t num_classes = 50;      // length classes (200 // unit_length)
  std::int64_t dim_coemb_hidden = 512;       // evaluator embedding size
  std::int64_t dim_text_hidden_eval = 512;   // evaluator text GRU
  std::int64_t dim_motion_hidden_eval = 1024;  // evaluator motion GRU
  std::int64_t max_pe_len = 300;  // rows of the positional_encoder.pe tables

  // Derived sizes, named as in the official constructors.
  std::int64_t text_size() const { return 2 * dim_text_hidden; }
  std::int64_t pose_enc_input() const { return dim_pose - 4; }
  std::int64_t pri_input() const { return dim_movement_latent + dim_att_vec; }
  std::int64_t pos_input() const { return 2 * dim_movement_latent + dim_att_vec; }
  std::int64_t dec_input() const { return dim_movement_latent + dim_z + dim_att_vec; }

  // Throws t2m::Error naming `source` and the field for a size that cannot build the networks.
  void validate(const std::string& source) const;

  static NetConfig t2m();  // HumanML3D: 263-d poses
  static NetConfig kit();  // KIT-ML: 251-d poses

  // {"dim_pose": 263, ...}: every field of the struct except max_pe_len must be present as a
  // positive integer; unknown keys are ignored (the fixtures carry extra information).
  static NetConfig from_json(const nlohmann::json& json, const std::string& source);
  nlohmann::json to_json() const;

  bool operator==(const NetConfig& other) const;
  bool operator!=(const NetConfig& other) const { return !(*this == other); }
};

}  // namespace t2m::nets
