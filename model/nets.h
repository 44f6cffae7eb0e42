// The official T2M networks (text-to-motion networks/modules.py @ 72df96e) as torch::nn modules with
// the official module and parameter names, so that named_parameters()/named_buffers() are exactly the
// checkpoint state_dict keys.
//
// This header includes <torch/torch.h>: only model/*.cpp files and model tests include it.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "model/length_estimator.h"
#include "model/matching_encoders.h"
#include "model/net_config.h"
#include "model/text_gru_encoder.h"

namespace t2m::nets {

inline constexpr double kEncoderDropout = 0.2;  // the only dropout (MovementConvEncoder)

// ---- snippet autoencoder -------------------------------------------------------------------

// E: (B, T, input) -> (B, floor(floor(T/2)/2), output). Keys main.0, main.3, out_net.
class MovementConvEncoderImpl : public torch::nn::Module {
 public:
  MovementConvEncoderImpl(std::int64_t input_size, std::int64_t hidden_size, std::int64_t output_size);
  torch::Tensor forward(const torch::Tensor& inputs);

  torch::nn::Sequential main{nullptr};
  torch::nn::Linear out_net{nullptr};
};
TORCH_MODULE(MovementConvEncoder);

// D: (B, T, input) -> (B, 4T, output). Keys main.0, main.2, out_net.
class MovementConvDecoderImpl : public torch::nn::Module {
 public:
  MovementConvDecoderImpl(std::int64_t input_size, std::int64_t hidden_size, std::int64_t output_size);
  torch::Tensor forward(const torch::Tensor& inputs);

  torch::nn::Sequential main{nullptr};
  torch::nn::Linear out_net{nullptr};
};
TORCH_MODULE(MovementConvDecoder);

// ---- bidirectional GRU text / motion encoders -------------------------------------------------

// Packed bidirectional GRU from the learned initial state `hidden` [2,1,H]. Lengths need not be
// sorted (sorted descending is what the official code requires; the result is the same).
struct BiGruOutput {
  torch::Tensor sequence;  // (B, max(lens), 2H), zero beyond each length (pad_packed)
  torch::Tensor last;      // (B, 2H) = cat(h_n[fwd], h_n[bwd])
};
BiGruOutput run_bigru(torch::nn::GRU& gru, const torch::Tensor& hidden, const torch::Tensor& inputs,
                      const torch::Tensor& lengths, bool want_sequence);

// Generator text encoder. forward -> (word_hids (B, max len, 2H), sentence (B, 2H)); the backward
// half of word_hids is reversed within each length (official quirk, kept for the checkpoints).
class TextEncoderBiGRUImpl : public torch::nn::Module {
 public:
  TextEncoderBiGRUImpl(std::int64_t word_size, std::int64_t pos_size, std::int64_t hidden_size);
  std::tuple<torch::Tensor, torch::Tensor> forward(const torch::Tensor& word_embs,
                                                   const torch::Tensor& pos_onehot,
                                                   const torch::Tensor& cap_lens);

  std::int64_t hidden_size;
  torch::nn::Linear pos_emb{nullptr}, input_emb{nullptr};
  torch::nn::GRU gru{nullptr};
  torch::Tensor hidden;
};
TORCH_MODULE(TextEncoderBiGRU);

// text2length: logits (B, output_size) over length classes.
class MotionLenEstimatorBiGRUImpl : public torch::nn::Module {
 public:
  MotionLenEstimatorBiGRUImpl(std::int64_t word_size, std::int64_t pos_size, std::int64_t hidden_size,
                              std::int64_t output_size);
  torch::Tensor forward(const torch::Tensor& word_embs, const torch::Tensor& pos_onehot,
                        const torch::Tensor& cap_lens);

  torch::nn::Linear pos_emb{nullptr}, input_emb{nullptr};
  torch::nn::GRU gru{nullptr};
  torch::nn::Sequential output{nullptr};
  torch::Tensor hidden;
};
TORCH_MODULE(MotionLenEstimatorBiGRU);

// Evaluator text encoder: (B, output_size) co-embedding.
class TextEncoderBiGRUCoImpl : public torch::nn::Module {
 public:
  TextEncoderBiGRUCoImpl(std::int64_t word_size, std::int64_t pos_size, std::int64_t hidden_size,
                         std::int64_t output_size);
  torch::Tensor forward(const torch::Tensor& word_embs, const torch::Tensor& pos_onehot,
                        const torch::Tensor& cap_lens);

  torch::nn::Linear pos_emb{nullptr}, input_emb{nullptr};
  torch::nn::GRU gru{nullptr};
  torch::nn::Sequential output_net{nullptr};
  torch::Tensor hidden;
};
TORCH_MODULE(TextEncoderBiGRUCo);

// Evaluator motion encoder over snippet codes (B, Tc, input_size) with lengths in codes.
class MotionEncoderBiGRUCoImpl : public torch::nn::Module {
 public:
  MotionEncoderBiGRUCoImpl(std::int64_t input_size, std::int64_t hidden_size, std::int64_t output_size);
  torch::Tensor forward(const torch::Tensor& inputs, const torch::Tensor& m_lens);

  torch::nn::Linear input_emb{nullptr};
  torch::nn::GRU gru{nullptr};
  torch::nn::Sequential output_net{nullptr};
  torch::Tensor hidden;
};
TORCH_MODULE(MotionEncoderBiGRUCo);

// ---- temporal VAE -----------------------------------------------------------------------------

// Sinusoid table `pe` [max_len, d_model]; forward(p (B,) int64) -> pe[p] (B, d_model).
class PositionalEncodingImpl : public torch::nn::Module {
 public:
  PositionalEncodingImpl(std::int64_t d_model, std::int64_t max_len);
  torch::Tensor forward(const torch::Tensor& positions);

  torch::Tensor pe;
};
TORCH_MODULE(PositionalEncoding);

struct PriorStep {
  torch::Tensor z, mu, logvar;
  std::vector<torch::Tensor> hidden;
};

// Prior F_psi / posterior F_phi. `eps` (same shape as mu) is the reparameterisation noise; when
// undefined it is drawn from N(0, I) with `generator` (or the global one).
class TextDecoderImpl : public torch::nn::Module {
 public:
  TextDecoderImpl(std::int64_t text_size, std::int64_t input_size, std::int64_t output_size,
                  std::int64_t hidden_size, std::int64_t n_layers, std::int64_t max_pe_len);
  std::vector<torch::Tensor> get_init_hidden(const torch::Tensor& sentence);
  PriorStep forward(const torch::Tensor& inputs, std::vector<torch::Tensor> hidden,
                    const torch::Tensor& positions, const torch::Tensor& eps = {},
                    c10::optional<at::Generator> generator = c10::nullopt);

  std::int64_t hidden_size, n_layers;
  torch::nn::Sequential emb{nullptr};
  torch::nn::ModuleList gru{nullptr};
  torch::nn::Linear z2init{nullptr};
  PositionalEncoding positional_encoder{nullptr};
  torch::nn::Linear mu_net{nullptr}, logvar_net{nullptr};
};
TORCH_MODULE(TextDecoder);

// Generator F_theta: forward -> (code (B, output_size), hidden).
class TextVAEDecoderImpl : public torch::nn::Module {
 public:
  TextVAEDecoderImpl(std::int64_t text_size, std::int64_t input_size, std::int64_t output_size,
                     std::int64_t hidden_size, std::int64_t n_layers, std::int64_t max_pe_len);
  std::vector<torch::Tensor> get_init_hidden(const torch::Tensor& sentence);
  std::tuple<torch::Tensor, std::vector<torch::Tensor>> forward(const torch::Tensor& inputs,
                                                                std::vector<torch::Tensor> hidden,
                                                                const torch::Tensor& positions);

  std::int64_t hidden_size, n_layers;
  torch::nn::Sequential emb{nullptr};
  torch::nn::Linear z2init{nullptr};
  torch::nn::ModuleList gru{nullptr};
  PositionalEncoding positional_encoder{nullptr};
  torch::nn::Sequential output{nullptr};
};
TORCH_MODULE(TextVAEDecoder);

// Word attention: forward(query (B,Q), keys (B,T,K)) -> (pred (B,V), weights (B,T,1)).
// No padding mask, as in the official code.
class AttLayerImpl : public torch::nn::Module {
 public:
  AttLayerImpl(std::int64_t query_dim, std::int64_t key_dim, std::int64_t value_dim);
  std::tuple<torch::Tensor, torch::Tensor> forward(const torch::Tensor& query, const torch::Tensor& keys);
  // The same in two parts: W_k(keys), W_v(keys) depend only on the text, so a step loop projects
  // them once (identical numbers, fewer weight reads per step).
  std::tuple<torch::Tensor, torch::Tensor> project_keys(const torch::Tensor& keys);
  std::tuple<torch::Tensor, torch::Tensor> attend(const torch::Tensor& query, const torch::Tensor& key_set,
                                                  const torch::Tensor& values);

  std::int64_t value_dim;
  torch::nn::Linear W_q{nullptr}, W_k{nullptr}, W_v{nullptr};
};
TORCH_MODULE(AttLayer);

// ---- initialisation and weights ---------------------------------------------------------------

// The official init for training from scratch, drawn from `generator`: xavier_normal_ weights and
// zero biases on every Linear / Conv1d / ConvTranspose1d, PyTorch's U(-1/sqrt(H), 1/sqrt(H)) on GRU
// and GRUCell, N(0,1) on the learned GRU states `hidden`, LayerNorm 1/0. Buffers are left alone.
void init_official(torch::nn::Module& module, at::Generator& generator);

// name -> tensor, with checkpoint-key names ("text_enc.gru.weight_ih_l0", ...).
using TensorMap = std::map<std::string, torch::Tensor>;

// The parameters and buffers of `module` under `prefix` (a state_dict).
TensorMap state_of(const torch::nn::Module& module, const std::string& prefix = "");

// One named destination per expected entry.
struct StateEntry {
  std::string name;
  torch::Tensor target;  // parameter or buffer, written in place
};
std::vector<StateEntry> state_entries(torch::nn::Module& module, const std::string& prefix = "");

// Copies `tensors` into `entries` after checking that every name is present, no name is extra, and
// shapes and dtypes agree; otherwise throws one t2m::Error, naming `source`, that lists ALL missing,
// unexpected and mismatched names.
void load_state(const std::vector<StateEntry>& entries, const TensorMap& tensors, const std::string& source);

// The runtime's (torch-free) parameters of a text front (pos_emb, input_emb, a BiGRU and its
// initial state) and of the length estimator, pointing into float32 contiguous copies of the
// module's tensors that `keep` holds: keep it alive until the runtime's object is built (it packs
// its own copies).
textenc::Params text_front_params(torch::nn::Linear& pos_emb, torch::nn::Linear& input_emb, torch::nn::GRU& gru,
                                  const torch::Tensor& hidden, std::vector<torch::Tensor>& keep);
lengthest::Params estimator_params(MotionLenEstimatorBiGRUImpl& estimator, std::vector<torch::Tensor>& keep);
// A snippet encoder (the generator's mov_enc, the evaluator's movement encoder), likewise
// (model/snippet_encoder.h); `name` goes into its errors.
snippet::EncoderParams movement_encoder_params(MovementConvEncoderImpl& movement, const std::string& name,
                                               std::vector<torch::Tensor>& keep);
// The evaluator's encoders, likewise (model/matching_encoders.h).
matching::TextParams matching_text_params(TextEncoderBiGRUCoImpl& text, std::vector<torch::Tensor>& keep);
matching::MotionParams matching_motion_params(MovementConvEncoderImpl& movement, MotionEncoderBiGRUCoImpl& motion,
                                              std::vector<torch::Tensor>& keep);

}  // namespace t2m::nets
