// The tensors a bundle must hold, computed from the NetConfig alone: the names and shapes the
// modules of model/nets.h and model/t2m_nets.h register, in the order nets::T2MNets::entries()
// lists them. Torch-free, so loading a bundle does not build (and randomly initialise) the networks
// to learn what they expect. tests/bundle_test.cpp checks it against expected_weights_from_modules.
#include <algorithm>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "model/bundle.h"
#include "model/net_config.h"

namespace t2m::bundle {
namespace {

using Shape = std::vector<std::int64_t>;

// The kernel size of the snippet encoder's and decoder's convolutions (stride 2, padding 1).
constexpr std::int64_t kConvKernel = 4;

// The entries of one part as nets::state_entries lists them: every parameter, then every buffer.
// Within each list libtorch visits a module's own tensors before its children's (children in
// registration order), so a BiGRU encoder's `hidden` comes first although it is registered last.
class Part {
 public:
  void param(const std::string& name, Shape shape) { params_.push_back({name, std::move(shape)}); }
  void buffer(const std::string& name, Shape shape) { buffers_.push_back({name, std::move(shape)}); }
  void append_to(std::vector<ExpectedTensor>& out) const {
    out.insert(out.end(), params_.begin(), params_.end());
    out.insert(out.end(), buffers_.begin(), buffers_.end());
  }

 private:
  std::vector<ExpectedTensor> params_, buffers_;
};

// ---- torch::nn layers ------------------------------------------------------------------------

void linear(Part& p, const std::string& at, std::int64_t in, std::int64_t out, bool bias = true) {
  p.param(at + ".weight", {out, in});
  if (bias) p.param(at + ".bias", {out});
}

void layer_norm(Part& p, const std::string& at, std::int64_t size) {
  p.param(at + ".weight", {size});
  p.param(at + ".bias", {size});
}

// The three gates (r, z, n) stacked in the rows.
void gru_cell(Part& p, const std::string& at, std::int64_t in, std::int64_t hidden) {
  p.param(at + ".weight_ih", {3 * hidden, in});
  p.param(at + ".weight_hh", {3 * hidden, hidden});
  p.param(at + ".bias_ih", {3 * hidden});
  p.param(at + ".bias_hh", {3 * hidden});
}

// One layer, both directions: the forward direction's four tensors, then the backward's (_reverse).
void bigru(Part& p, const std::string& at, std::int64_t in, std::int64_t hidden) {
  for (const char* suffix : {"", "_reverse"}) {
    const std::string s = suffix;
    p.param(at + ".weight_ih_l0" + s, {3 * hidden, in});
    p.param(at + ".weight_hh_l0" + s, {3 * hidden, hidden});
    p.param(at + ".bias_ih_l0" + s, {3 * hidden});
    p.param(at + ".bias_hh_l0" + s, {3 * hidden});
  }
}

void conv1d(Part& p, const std::string& at, std::int64_t in, std::int64_t out) {
  p.param(at + ".weight", {out, in, kConvKernel});
  p.param(at + ".bias", {out});
}

// A transposed convolution stores its weight (in, out, kernel): the other way round from Conv1d.
void conv_transpose1d(Part& p, const std::string& at, std::int64_t in, std::int64_t out) {
  p.param(at + ".weight", {in, out, kConvKernel});
  p.param(at + ".bias", {out});
}

// ---- the official modules (model/nets.h) -----------------------------------------------------
// Sequential children are named by their index, LeakyReLU and Dropout included (they hold nothing),
// hence the gaps (main.0, main.3; output.0, output.1, output.3).

// MovementConvEncoder: Conv1d, Dropout, LeakyReLU, Conv1d, Dropout, LeakyReLU; out_net.
void movement_encoder(Part& p, const std::string& at, std::int64_t in, std::int64_t hidden, std::int64_t out) {
  conv1d(p, at + ".main.0", in, hidden);
  conv1d(p, at + ".main.3", hidden, out);
  linear(p, at + ".out_net", out, out);
}

// MovementConvDecoder: ConvTranspose1d, LeakyReLU, ConvTranspose1d, LeakyReLU; out_net.
void movement_decoder(Part& p, const std::string& at, std::int64_t in, std::int64_t hidden, std::int64_t out) {
  conv_transpose1d(p, at + ".main.0", in, hidden);
  conv_transpose1d(p, at + ".main.2", hidden, out);
  linear(p, at + ".out_net", out, out);
}

// The learned initial state [2, 1, H] of a bidirectional encoder (its own parameter: listed first).
void initial_state(Part& p, const std::string& at, std::int64_t hidden) { p.param(at + ".hidden", {2, 1, hidden}); }

// The text front of the three text encoders: pos_emb maps the one-hot onto the word vector it is
// added to, input_emb that sum onto the GRU's width.
void text_front(Part& p, const std::string& at, std::int64_t word, std::int64_t pos, std::int64_t hidden) {
  linear(p, at + ".pos_emb", pos, word);
  linear(p, at + ".input_emb", word, hidden);
  bigru(p, at + ".gru", hidden, hidden);
}

// (Linear, LayerNorm, LeakyReLU) then a Linear: the evaluator encoders' output_net, from the
// concatenated last states of both directions.
void co_head(Part& p, const std::string& at, std::int64_t hidden, std::int64_t out) {
  linear(p, at + ".0", 2 * hidden, hidden);
  layer_norm(p, at + ".1", hidden);
  linear(p, at + ".3", hidden, out);
}

// TextEncoderBiGRU (the generator's text_enc).
void text_encoder(Part& p, const std::string& at, std::int64_t word, std::int64_t pos, std::int64_t hidden) {
  initial_state(p, at, hidden);
  text_front(p, at, word, pos, hidden);
}

// MotionLenEstimatorBiGRU: three (Linear, LayerNorm, LeakyReLU) blocks narrowing 512, 256, 128, then
// the class logits.
void length_estimator(Part& p, const std::string& at, std::int64_t word, std::int64_t pos, std::int64_t hidden,
                      std::int64_t classes) {
  const std::int64_t nd = nets::kLengthMlpWidth;  // hard-coded in the official module, not in the config
  initial_state(p, at, hidden);
  text_front(p, at, word, pos, hidden);
  linear(p, at + ".output.0", 2 * hidden, nd);
  layer_norm(p, at + ".output.1", nd);
  linear(p, at + ".output.3", nd, nd / 2);
  layer_norm(p, at + ".output.4", nd / 2);
  linear(p, at + ".output.6", nd / 2, nd / 4);
  layer_norm(p, at + ".output.7", nd / 4);
  linear(p, at + ".output.9", nd / 4, classes);
}

// TextEncoderBiGRUCo (the evaluator's text_encoder).
void text_encoder_co(Part& p, const std::string& at, std::int64_t word, std::int64_t pos, std::int64_t hidden,
                     std::int64_t out) {
  initial_state(p, at, hidden);
  text_front(p, at, word, pos, hidden);
  co_head(p, at + ".output_net", hidden, out);
}

// MotionEncoderBiGRUCo (the evaluator's motion_encoder), over snippet codes.
void motion_encoder_co(Part& p, const std::string& at, std::int64_t in, std::int64_t hidden, std::int64_t out) {
  initial_state(p, at, hidden);
  linear(p, at + ".input_emb", in, hidden);
  bigru(p, at + ".gru", hidden, hidden);
  co_head(p, at + ".output_net", hidden, out);
}

// emb: (Linear, LayerNorm, LeakyReLU) onto the GRU cells' width.
void step_embedding(Part& p, const std::string& at, std::int64_t in, std::int64_t hidden) {
  linear(p, at + ".emb.0", in, hidden);
  layer_norm(p, at + ".emb.1", hidden);
}

// One GRUCell per layer (a ModuleList: gru.0, gru.1, ...), every one hidden -> hidden.
void gru_cells(Part& p, const std::string& at, std::int64_t hidden, std::int64_t n_layers) {
  for (std::int64_t i = 0; i < n_layers; ++i) gru_cell(p, at + ".gru." + std::to_string(i), hidden, hidden);
}

// z2init: the sentence state onto every layer's initial state at once (split per layer).
void initial_states(Part& p, const std::string& at, std::int64_t text, std::int64_t hidden, std::int64_t n_layers) {
  linear(p, at + ".z2init", text, hidden * n_layers);
}

// The sinusoid table, a buffer: saved in the checkpoints, so the bundle carries it.
void positional_encoding(Part& p, const std::string& at, std::int64_t d_model, std::int64_t max_len) {
  p.buffer(at + ".positional_encoder.pe", {max_len, d_model});
}

// TextDecoder (the prior seq_pri and the posterior seq_post), registered emb, gru, z2init,
// positional_encoder, mu_net, logvar_net.
void text_decoder(Part& p, const std::string& at, const nets::NetConfig& c, std::int64_t in, std::int64_t hidden) {
  step_embedding(p, at, in, hidden);
  gru_cells(p, at, hidden, c.n_layers);
  initial_states(p, at, c.text_size(), hidden, c.n_layers);
  positional_encoding(p, at, hidden, c.max_pe_len);
  linear(p, at + ".mu_net", hidden, c.dim_z);
  linear(p, at + ".logvar_net", hidden, c.dim_z);
}

// TextVAEDecoder (the generator seq_dec): z2init before gru here, and an MLP output onto the code.
void text_vae_decoder(Part& p, const std::string& at, const nets::NetConfig& c) {
  const std::int64_t hidden = c.dim_dec_hidden;
  step_embedding(p, at, c.dec_input(), hidden);
  initial_states(p, at, c.text_size(), hidden, c.n_layers);
  gru_cells(p, at, hidden, c.n_layers);
  positional_encoding(p, at, hidden, c.max_pe_len);
  linear(p, at + ".output.0", hidden, hidden);
  layer_norm(p, at + ".output.1", hidden);
  linear(p, at + ".output.3", hidden, c.dim_movement_latent);
}

// AttLayer: W_k has no bias (official).
void attention(Part& p, const std::string& at, std::int64_t query, std::int64_t key, std::int64_t value) {
  linear(p, at + ".W_q", query, value);
  linear(p, at + ".W_k", key, value, /*bias=*/false);
  linear(p, at + ".W_v", key, value);
}

// ---- the three parts (model/t2m_nets.cpp) ----------------------------------------------------

void generator(Part& p, const nets::NetConfig& c) {
  text_encoder(p, "text_enc", c.dim_word, c.dim_pos_ohot, c.dim_text_hidden);
  text_decoder(p, "seq_pri", c, c.pri_input(), c.dim_pri_hidden);
  text_decoder(p, "seq_post", c, c.pos_input(), c.dim_pos_hidden);
  text_vae_decoder(p, "seq_dec", c);
  // The query is the decoder's state: dim_dec_hidden (the official code says dim_pos_hidden, equal
  // in every released model; T2MGeneratorImpl explains).
  attention(p, "att_layer", c.dim_dec_hidden, c.text_size(), c.dim_att_vec);
  movement_encoder(p, "mov_enc", c.pose_enc_input(), c.dim_movement_enc_hidden, c.dim_movement_latent);
  movement_decoder(p, "mov_dec", c.dim_movement_latent, c.dim_movement_dec_hidden, c.dim_pose);
}

// One module, not a holder of named children like the other two parts: T2MNets prefixes its keys.
void estimator(Part& p, const nets::NetConfig& c) {
  length_estimator(p, "estimator", c.dim_word, c.dim_pos_ohot, c.dim_len_hidden, c.num_classes);
}

void evaluator(Part& p, const nets::NetConfig& c) {
  text_encoder_co(p, "text_encoder", c.dim_word, c.dim_pos_ohot, c.dim_text_hidden_eval, c.dim_coemb_hidden);
  motion_encoder_co(p, "motion_encoder", c.dim_movement_latent, c.dim_motion_hidden_eval, c.dim_coemb_hidden);
  movement_encoder(p, "movement_encoder", c.pose_enc_input(), c.dim_movement_enc_hidden, c.dim_movement_latent);
}

}  // namespace

std::vector<ExpectedTensor> expected_weights(const nets::NetConfig& network, const std::vector<Component>& components) {
  network.validate("network");
  // Always in this order, whatever the order (or repeats) of `components`: as T2MNets::entries().
  using Build = void (*)(Part&, const nets::NetConfig&);
  const std::pair<Component, Build> parts[] = {
      {Component::Generator, generator}, {Component::LengthEstimator, estimator}, {Component::Evaluator, evaluator}};
  std::vector<ExpectedTensor> out;
  for (const auto& [component, build] : parts) {
    if (std::find(components.begin(), components.end(), component) == components.end()) continue;
    Part p;
    build(p, network);
    p.append_to(out);
  }
  return out;
}

}  // namespace t2m::bundle
