#include "model/t2m_nets.h"

#include <ATen/CPUGeneratorImpl.h>

#include "skeleton/error.h"

namespace t2m::nets {

NoiseFn seeded_noise(at::Generator generator) {
  return [generator](std::int64_t, torch::IntArrayRef shape) {
    return torch::randn(shape, generator, torch::kFloat32);
  };
}

NoiseFn given_noise(torch::Tensor eps) {
  return [eps](std::int64_t step, torch::IntArrayRef shape) {
    if (eps.dim() != 3 || step >= eps.size(0) || eps[step].sizes() != shape)
      fail("", "noise", "given eps of shape " + c10::str(eps.sizes()) + " has no step " +
                            std::to_string(step) + " of shape " + c10::str(shape));
    return eps[step];
  };
}

T2MGeneratorImpl::T2MGeneratorImpl(const NetConfig& c) : config(c) {
  config.validate("NetConfig");
  const auto text = c.text_size();
  text_enc = register_module("text_enc", TextEncoderBiGRU(c.dim_word, c.dim_pos_ohot, c.dim_text_hidden));
  seq_pri = register_module(
      "seq_pri", TextDecoder(text, c.pri_input(), c.dim_z, c.dim_pri_hidden, c.n_layers, c.max_pe_len));
  seq_post = register_module(
      "seq_post", TextDecoder(text, c.pos_input(), c.dim_z, c.dim_pos_hidden, c.n_layers, c.max_pe_len));
  seq_dec = register_module("seq_dec", TextVAEDecoder(text, c.dec_input(), c.dim_movement_latent,
                                                      c.dim_dec_hidden, c.n_layers, c.max_pe_len));
  // The official code passes dim_pos_hidden as query size, but the query is h_dec; the two are
  // equal in every released model, and the fixtures (where they differ) use the decoder's size.
  att_layer = register_module("att_layer", AttLayer(c.dim_dec_hidden, text, c.dim_att_vec));
  mov_enc = register_module(
      "mov_enc", MovementConvEncoder(c.pose_enc_input(), c.dim_movement_enc_hidden, c.dim_movement_latent));
  mov_dec = register_module(
      "mov_dec", MovementConvDecoder(c.dim_movement_latent, c.dim_movement_dec_hidden, c.dim_pose));
}

torch::Tensor T2MGeneratorImpl::initial_code(std::int64_t batch) {
  const torch::Tensor zeros = torch::zeros({batch, config.unit_length, config.pose_enc_input()},
                                           mov_enc->out_net->weight.options());
  return mov_enc(zeros).squeeze(1).detach();
}

Generation T2MGeneratorImpl::generate(const torch::Tensor& word_embs, const torch::Tensor& pos_ohot,
                                      const torch::Tensor& cap_lens, const torch::Tensor& m_lens,
                                      const NoiseFn& noise, std::int64_t steps) {
  const auto batch = word_embs.size(0);
  if (!m_lens.defined() || m_lens.dim() != 1 || m_lens.size(0) != batch)
    fail("", "generate", "m_lens must hold one length per sample");
  const torch::Tensor codes_left = torch::div(m_lens.to(torch::kCPU, torch::kInt64), config.unit_length,
                                              "floor");  // m_len // unit_length
  if (steps < 0) steps = codes_left.max().item<std::int64_t>();
  if (steps < 1) fail("", "generate", "no step to run (m_lens below one unit)");

  Generation out;
  out.mov_in0 = initial_code(batch);
  auto [word_hids, sentence] = text_enc(word_embs.to(torch::kFloat32), pos_ohot.to(torch::kFloat32), cap_lens);
  std::vector<torch::Tensor> hidden_pri = seq_pri->get_init_hidden(sentence);
  std::vector<torch::Tensor> hidden_dec = seq_dec->get_init_hidden(sentence);

  std::vector<torch::Tensor> codes, mus, logvars, weights;
  torch::Tensor mov_in = out.mov_in0;
  const auto [key_set, values] = att_layer->project_keys(word_hids);
  for (std::int64_t i = 0; i < steps; ++i) {
    // Attention reads the decoder state from before this step.
    auto [att_vec, co_weights] = att_layer->attend(hidden_dec.back(), key_set, values);
    const torch::Tensor tta = torch::clamp_min(codes_left - i, 0);
    PriorStep pri = seq_pri(torch::cat({mov_in, att_vec}, -1), hidden_pri, tta, noise(i, {batch, config.dim_z}));
    hidden_pri = std::move(pri.hidden);
    auto [code, next_dec] = seq_dec(torch::cat({mov_in, att_vec, pri.z}, -1), hidden_dec, tta);
    hidden_dec = std::move(next_dec);
    mus.push_back(pri.mu);
    logvars.push_back(pri.logvar);
    codes.push_back(code.unsqueeze(1));
    weights.push_back(co_weights);
    mov_in = code.detach();
  }
  out.codes = torch::cat(codes, 1);
  out.att_weights = torch::cat(weights, -1);
  out.motions = mov_dec(out.codes);
  out.mus_pri = torch::cat(mus, 0);
  out.logvars_pri = torch::cat(logvars, 0);
  return out;
}

EvaluatorNetsImpl::EvaluatorNetsImpl(const NetConfig& c) {
  c.validate("NetConfig");
  text_encoder = register_module(
      "text_encoder", TextEncoderBiGRUCo(c.dim_word, c.dim_pos_ohot, c.dim_text_hidden_eval, c.dim_coemb_hidden));
  motion_encoder = register_module(
      "motion_encoder", MotionEncoderBiGRUCo(c.dim_movement_latent, c.dim_motion_hidden_eval, c.dim_coemb_hidden));
  movement_encoder = register_module(
      "movement_encoder", MovementConvEncoder(c.pose_enc_input(), c.dim_movement_enc_hidden, c.dim_movement_latent));
}

T2MNets::T2MNets(const NetConfig& c)
    : config(c),
      generator(c),
      estimator(c.dim_word, c.dim_pos_ohot, c.dim_len_hidden, c.num_classes),
      evaluator(c) {}

std::vector<StateEntry> T2MNets::entries(unsigned parts) {
  std::vector<StateEntry> out;
  auto append = [&](std::vector<StateEntry> more) {
    out.insert(out.end(), std::make_move_iterator(more.begin()), std::make_move_iterator(more.end()));
  };
  if (parts & kGenerator) append(state_entries(*generator));
  if (parts & kEstimator) append(state_entries(*estimator, "estimator."));
  if (parts & kEvaluator) append(state_entries(*evaluator));
  return out;
}

void T2MNets::load(const TensorMap& tensors, const std::string& source, unsigned parts) {
  load_state(entries(parts), tensors, source);
}

TensorMap T2MNets::state(unsigned parts) {
  TensorMap out;
  for (const StateEntry& e : entries(parts)) out.emplace(e.name, e.target.detach());
  return out;
}

void T2MNets::init(std::uint64_t seed) {
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  init_official(*generator, gen);
  init_official(*estimator, gen);
  init_official(*evaluator, gen);
}

void T2MNets::eval() {
  generator->eval();
  estimator->eval();
  evaluator->eval();
}

}  // namespace t2m::nets
