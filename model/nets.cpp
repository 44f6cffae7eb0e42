#include "model/nets.h"

#include <cmath>
#include <set>
#include <sstream>

#include "skeleton/error.h"

namespace t2m::nets {
namespace nn = torch::nn;

namespace {

nn::LeakyReLU leaky() { return nn::LeakyReLU(nn::LeakyReLUOptions().negative_slope(kLeakySlope)); }

nn::GRU bigru(std::int64_t input, std::int64_t hidden) {
  return nn::GRU(nn::GRUOptions(input, hidden).batch_first(true).bidirectional(true));
}

// Lengths as the packing needs them: CPU int64, one per sample, each in 1..max_len.
torch::Tensor checked_lengths(const torch::Tensor& lengths, std::int64_t batch, std::int64_t max_len,
                              const char* what) {
  if (batch < 1) fail("", what, "empty batch");
  if (!lengths.defined() || lengths.dim() != 1 || lengths.size(0) != batch)
    fail("", what, "lengths must be a 1-d tensor of " + std::to_string(batch) + " entries");
  torch::Tensor lens = lengths.to(torch::kCPU, torch::kInt64).contiguous();
  const auto lo = lens.min().item<std::int64_t>(), hi = lens.max().item<std::int64_t>();
  if (lo < 1 || hi > max_len)
    fail("", what, "lengths must lie in 1.." + std::to_string(max_len) + ", got " + std::to_string(lo) +
                       ".." + std::to_string(hi));
  return lens;
}

void check_input(const torch::Tensor& x, std::int64_t dims, std::int64_t last, const char* what) {
  if (!x.defined() || x.dim() != dims || x.size(-1) != last) {
    std::ostringstream s;
    s << "expected a " << dims << "-d tensor with last size " << last << ", got ";
    if (x.defined()) s << x.sizes(); else s << "undefined";
    fail("", what, s.str());
  }
}

}  // namespace

// ---- snippet autoencoder -------------------------------------------------------------------

MovementConvEncoderImpl::MovementConvEncoderImpl(std::int64_t input_size, std::int64_t hidden_size,
                                                 std::int64_t output_size) {
  main = register_module(
      "main", nn::Sequential(nn::Conv1d(nn::Conv1dOptions(input_size, hidden_size, 4).stride(2).padding(1)),
                             nn::Dropout(kEncoderDropout), leaky(),
                             nn::Conv1d(nn::Conv1dOptions(hidden_size, output_size, 4).stride(2).padding(1)),
                             nn::Dropout(kEncoderDropout), leaky()));
  out_net = register_module("out_net", nn::Linear(output_size, output_size));
}

torch::Tensor MovementConvEncoderImpl::forward(const torch::Tensor& inputs) {
  const auto in_channels = main[0]->as<nn::Conv1d>()->options.in_channels();
  check_input(inputs, 3, in_channels, "MovementConvEncoder input");
  return out_net(main->forward(inputs.permute({0, 2, 1})).permute({0, 2, 1}));
}

MovementConvDecoderImpl::MovementConvDecoderImpl(std::int64_t input_size, std::int64_t hidden_size,
                                                 std::int64_t output_size) {
  main = register_module(
      "main",
      nn::Sequential(
          nn::ConvTranspose1d(nn::ConvTranspose1dOptions(input_size, hidden_size, 4).stride(2).padding(1)),
          leaky(),
          nn::ConvTranspose1d(nn::ConvTranspose1dOptions(hidden_size, output_size, 4).stride(2).padding(1)),
          leaky()));
  out_net = register_module("out_net", nn::Linear(output_size, output_size));
}

torch::Tensor MovementConvDecoderImpl::forward(const torch::Tensor& inputs) {
  const auto in_channels = main[0]->as<nn::ConvTranspose1d>()->options.in_channels();
  check_input(inputs, 3, in_channels, "MovementConvDecoder input");
  return out_net(main->forward(inputs.permute({0, 2, 1})).permute({0, 2, 1}));
}

// ---- bidirectional GRU encoders ------------------------------------------------------------

BiGruOutput run_bigru(nn::GRU& gru, const torch::Tensor& hidden, const torch::Tensor& inputs,
                      const torch::Tensor& lengths, bool want_sequence) {
  const auto batch = inputs.size(0);
  const torch::Tensor lens = checked_lengths(lengths, batch, inputs.size(1), "GRU");
  const torch::Tensor h0 = hidden.repeat({1, batch, 1});
  // enforce_sorted=false: same numbers as the official sorted call, and unsorted batches also work.
  const auto packed = nn::utils::rnn::pack_padded_sequence(inputs, lens, /*batch_first=*/true,
                                                           /*enforce_sorted=*/false);
  auto [sequence, h_n] = gru->forward_with_packed_input(packed, h0);
  BiGruOutput out;
  out.last = torch::cat({h_n[0], h_n[1]}, -1);
  if (want_sequence)
    out.sequence = std::get<0>(nn::utils::rnn::pad_packed_sequence(sequence, /*batch_first=*/true));
  return out;
}

TextEncoderBiGRUImpl::TextEncoderBiGRUImpl(std::int64_t word_size, std::int64_t pos_size,
                                           std::int64_t hidden_size_)
    : hidden_size(hidden_size_) {
  pos_emb = register_module("pos_emb", nn::Linear(pos_size, word_size));
  input_emb = register_module("input_emb", nn::Linear(word_size, hidden_size));
  gru = register_module("gru", bigru(hidden_size, hidden_size));
  hidden = register_parameter("hidden", torch::randn({2, 1, hidden_size}));
}

std::tuple<torch::Tensor, torch::Tensor> TextEncoderBiGRUImpl::forward(const torch::Tensor& word_embs,
                                                                       const torch::Tensor& pos_onehot,
                                                                       const torch::Tensor& cap_lens) {
  check_input(word_embs, 3, input_emb->options.in_features(), "TextEncoderBiGRU word_embs");
  check_input(pos_onehot, 3, pos_emb->options.in_features(), "TextEncoderBiGRU pos_onehot");
  const torch::Tensor x = input_emb(word_embs + pos_emb(pos_onehot));
  BiGruOutput g = run_bigru(gru, hidden, x, cap_lens, /*want_sequence=*/true);

  // Official quirk: the backward half is flipped in time within each sequence's length, so word t
  // carries the backward state of word len-1-t. Padded rows (zeros) stay where they are.
  const auto batch = g.sequence.size(0), steps = g.sequence.size(1);
  const torch::Tensor lens = cap_lens.to(torch::kCPU, torch::kInt64).unsqueeze(1);  // (B,1)
  const torch::Tensor t = torch::arange(steps, torch::kInt64).unsqueeze(0);          // (1,T)
  const torch::Tensor index = torch::where(t < lens, lens - 1 - t, t);               // (B,T)
  const torch::Tensor backward = g.sequence.narrow(-1, hidden_size, hidden_size)
                                     .gather(1, index.unsqueeze(-1).expand({batch, steps, hidden_size}));
  const torch::Tensor word_hids = torch::cat({g.sequence.narrow(-1, 0, hidden_size), backward}, -1);
  return {word_hids, g.last};
}

MotionLenEstimatorBiGRUImpl::MotionLenEstimatorBiGRUImpl(std::int64_t word_size, std::int64_t pos_size,
                                                         std::int64_t hidden_size, std::int64_t output_size) {
  const std::int64_t nd = kLengthMlpWidth;
  pos_emb = register_module("pos_emb", nn::Linear(pos_size, word_size));
  input_emb = register_module("input_emb", nn::Linear(word_size, hidden_size));
  gru = register_module("gru", bigru(hidden_size, hidden_size));
  output = register_module(
      "output", nn::Sequential(nn::Linear(2 * hidden_size, nd), nn::LayerNorm(nn::LayerNormOptions({nd})),
                               leaky(), nn::Linear(nd, nd / 2), nn::LayerNorm(nn::LayerNormOptions({nd / 2})),
                               leaky(), nn::Linear(nd / 2, nd / 4),
                               nn::LayerNorm(nn::LayerNormOptions({nd / 4})), leaky(),
                               nn::Linear(nd / 4, output_size)));
  hidden = register_parameter("hidden", torch::randn({2, 1, hidden_size}));
}

torch::Tensor MotionLenEstimatorBiGRUImpl::forward(const torch::Tensor& word_embs,
                                                   const torch::Tensor& pos_onehot,
                                                   const torch::Tensor& cap_lens) {
  check_input(word_embs, 3, input_emb->options.in_features(), "MotionLenEstimatorBiGRU word_embs");
  check_input(pos_onehot, 3, pos_emb->options.in_features(), "MotionLenEstimatorBiGRU pos_onehot");
  const torch::Tensor x = input_emb(word_embs + pos_emb(pos_onehot));
  return output->forward(run_bigru(gru, hidden, x, cap_lens, false).last);
}

TextEncoderBiGRUCoImpl::TextEncoderBiGRUCoImpl(std::int64_t word_size, std::int64_t pos_size,
                                               std::int64_t hidden_size, std::int64_t output_size) {
  pos_emb = register_module("pos_emb", nn::Linear(pos_size, word_size));
  input_emb = register_module("input_emb", nn::Linear(word_size, hidden_size));
  gru = register_module("gru", bigru(hidden_size, hidden_size));
  output_net = register_module(
      "output_net",
      nn::Sequential(nn::Linear(2 * hidden_size, hidden_size), nn::LayerNorm(nn::LayerNormOptions({hidden_size})),
                     leaky(), nn::Linear(hidden_size, output_size)));
  hidden = register_parameter("hidden", torch::randn({2, 1, hidden_size}));
}

torch::Tensor TextEncoderBiGRUCoImpl::forward(const torch::Tensor& word_embs, const torch::Tensor& pos_onehot,
                                              const torch::Tensor& cap_lens) {
  check_input(word_embs, 3, input_emb->options.in_features(), "TextEncoderBiGRUCo word_embs");
  check_input(pos_onehot, 3, pos_emb->options.in_features(), "TextEncoderBiGRUCo pos_onehot");
  const torch::Tensor x = input_emb(word_embs + pos_emb(pos_onehot));
  return output_net->forward(run_bigru(gru, hidden, x, cap_lens, false).last);
}

MotionEncoderBiGRUCoImpl::MotionEncoderBiGRUCoImpl(std::int64_t input_size, std::int64_t hidden_size,
                                                   std::int64_t output_size) {
  input_emb = register_module("input_emb", nn::Linear(input_size, hidden_size));
  gru = register_module("gru", bigru(hidden_size, hidden_size));
  output_net = register_module(
      "output_net",
      nn::Sequential(nn::Linear(2 * hidden_size, hidden_size), nn::LayerNorm(nn::LayerNormOptions({hidden_size})),
                     leaky(), nn::Linear(hidden_size, output_size)));
  hidden = register_parameter("hidden", torch::randn({2, 1, hidden_size}));
}

torch::Tensor MotionEncoderBiGRUCoImpl::forward(const torch::Tensor& inputs, const torch::Tensor& m_lens) {
  check_input(inputs, 3, input_emb->options.in_features(), "MotionEncoderBiGRUCo input");
  return output_net->forward(run_bigru(gru, hidden, input_emb(inputs), m_lens, false).last);
}

// ---- temporal VAE ----------------------------------------------------------------------------

PositionalEncodingImpl::PositionalEncodingImpl(std::int64_t d_model, std::int64_t max_len) {
  // The official construction op for op (int64 positions times a float32 frequency row), so the
  // table is bit-identical to the saved buffers.
  const torch::Tensor position = torch::arange(0, max_len, torch::kInt64).unsqueeze(1);
  const torch::Tensor div_term =
      torch::exp(torch::arange(0, d_model, 2, torch::kInt64) * (-std::log(10000.0) / static_cast<double>(d_model)));
  const torch::Tensor angle = position * div_term;  // (max_len, ceil(d/2))
  torch::Tensor table = torch::zeros({max_len, d_model});
  using torch::indexing::Slice;
  table.index_put_({Slice(), Slice(0, torch::indexing::None, 2)}, torch::sin(angle));
  table.index_put_({Slice(), Slice(1, torch::indexing::None, 2)}, torch::cos(angle).narrow(1, 0, d_model / 2));
  pe = register_buffer("pe", table);
}

torch::Tensor PositionalEncodingImpl::forward(const torch::Tensor& positions) {
  // pe[p] as in Python: negative positions count from the end; beyond the table is an error.
  const auto max_len = pe.size(0);
  torch::Tensor p = positions.to(torch::kInt64);
  p = torch::where(p < 0, p + max_len, p);
  if (p.numel() && (p.min().item<std::int64_t>() < 0 || p.max().item<std::int64_t>() >= max_len))
    fail("", "PositionalEncoding", "position outside the table of " + std::to_string(max_len) + " rows");
  return pe.index_select(0, p.reshape({-1})).reshape([&] {
    auto s = p.sizes().vec();
    s.push_back(pe.size(1));
    return s;
  }());
}

TextDecoderImpl::TextDecoderImpl(std::int64_t text_size, std::int64_t input_size, std::int64_t output_size,
                                 std::int64_t hidden_size_, std::int64_t n_layers_, std::int64_t max_pe_len)
    : hidden_size(hidden_size_), n_layers(n_layers_) {
  emb = register_module("emb", nn::Sequential(nn::Linear(input_size, hidden_size),
                                              nn::LayerNorm(nn::LayerNormOptions({hidden_size})), leaky()));
  gru = register_module("gru", nn::ModuleList());
  for (std::int64_t i = 0; i < n_layers; ++i) gru->push_back(nn::GRUCell(hidden_size, hidden_size));
  z2init = register_module("z2init", nn::Linear(text_size, hidden_size * n_layers));
  positional_encoder = register_module("positional_encoder", PositionalEncoding(hidden_size, max_pe_len));
  mu_net = register_module("mu_net", nn::Linear(hidden_size, output_size));
  logvar_net = register_module("logvar_net", nn::Linear(hidden_size, output_size));
}

std::vector<torch::Tensor> TextDecoderImpl::get_init_hidden(const torch::Tensor& sentence) {
  return torch::split(z2init(sentence), hidden_size, -1);
}

PriorStep TextDecoderImpl::forward(const torch::Tensor& inputs, std::vector<torch::Tensor> hidden,
                                   const torch::Tensor& positions, const torch::Tensor& eps,
                                   c10::optional<at::Generator> generator) {
  if (static_cast<std::int64_t>(hidden.size()) != n_layers)
    fail("", "TextDecoder", "expected " + std::to_string(n_layers) + " hidden states");
  const torch::Tensor x = emb->forward(inputs) + positional_encoder(positions).detach();
  // Every layer reads the same x (official; immaterial for one layer).
  for (std::int64_t i = 0; i < n_layers; ++i)
    hidden[i] = gru[i]->as<nn::GRUCell>()->forward(x, hidden[i]);
  PriorStep out;
  out.mu = mu_net(hidden.back());
  out.logvar = logvar_net(hidden.back());
  const torch::Tensor std_dev = out.logvar.mul(0.5).exp();
  torch::Tensor noise = eps;
  if (!noise.defined()) noise = torch::randn(std_dev.sizes(), generator, std_dev.options());
  if (noise.sizes() != std_dev.sizes()) fail("", "TextDecoder", "eps shape differs from mu");
  out.z = noise.mul(std_dev).add(out.mu);
  out.hidden = std::move(hidden);
  return out;
}

TextVAEDecoderImpl::TextVAEDecoderImpl(std::int64_t text_size, std::int64_t input_size,
                                       std::int64_t output_size, std::int64_t hidden_size_,
                                       std::int64_t n_layers_, std::int64_t max_pe_len)
    : hidden_size(hidden_size_), n_layers(n_layers_) {
  emb = register_module("emb", nn::Sequential(nn::Linear(input_size, hidden_size),
                                              nn::LayerNorm(nn::LayerNormOptions({hidden_size})), leaky()));
  z2init = register_module("z2init", nn::Linear(text_size, hidden_size * n_layers));
  gru = register_module("gru", nn::ModuleList());
  for (std::int64_t i = 0; i < n_layers; ++i) gru->push_back(nn::GRUCell(hidden_size, hidden_size));
  positional_encoder = register_module("positional_encoder", PositionalEncoding(hidden_size, max_pe_len));
  output = register_module("output", nn::Sequential(nn::Linear(hidden_size, hidden_size),
                                                    nn::LayerNorm(nn::LayerNormOptions({hidden_size})),
                                                    leaky(), nn::Linear(hidden_size, output_size)));
}

std::vector<torch::Tensor> TextVAEDecoderImpl::get_init_hidden(const torch::Tensor& sentence) {
  return torch::split(z2init(sentence), hidden_size, -1);
}

std::tuple<torch::Tensor, std::vector<torch::Tensor>> TextVAEDecoderImpl::forward(
    const torch::Tensor& inputs, std::vector<torch::Tensor> hidden, const torch::Tensor& positions) {
  if (static_cast<std::int64_t>(hidden.size()) != n_layers)
    fail("", "TextVAEDecoder", "expected " + std::to_string(n_layers) + " hidden states");
  torch::Tensor h = emb->forward(inputs) + positional_encoder(positions).detach();
  for (std::int64_t i = 0; i < n_layers; ++i) {
    hidden[i] = gru[i]->as<nn::GRUCell>()->forward(h, hidden[i]);
    h = hidden[i];
  }
  return {output->forward(h), std::move(hidden)};
}

AttLayerImpl::AttLayerImpl(std::int64_t query_dim, std::int64_t key_dim, std::int64_t value_dim_)
    : value_dim(value_dim_) {
  W_q = register_module("W_q", nn::Linear(query_dim, value_dim));
  W_k = register_module("W_k", nn::Linear(nn::LinearOptions(key_dim, value_dim).bias(false)));
  W_v = register_module("W_v", nn::Linear(key_dim, value_dim));
}

std::tuple<torch::Tensor, torch::Tensor> AttLayerImpl::project_keys(const torch::Tensor& keys) {
  return {W_k(keys), W_v(keys)};  // (B, T, V) each
}

std::tuple<torch::Tensor, torch::Tensor> AttLayerImpl::attend(const torch::Tensor& query,
                                                              const torch::Tensor& key_set,
                                                              const torch::Tensor& values) {
  const torch::Tensor q = W_q(query).unsqueeze(-1);  // (B, V, 1)
  const torch::Tensor logits = torch::matmul(key_set, q) / std::sqrt(static_cast<double>(value_dim));
  const torch::Tensor weights = torch::softmax(logits, 1);  // over words; no padding mask
  return {(values * weights).sum(1), weights};
}

std::tuple<torch::Tensor, torch::Tensor> AttLayerImpl::forward(const torch::Tensor& query,
                                                               const torch::Tensor& keys) {
  auto [key_set, values] = project_keys(keys);
  return attend(query, key_set, values);
}

// ---- initialisation and weights --------------------------------------------------------------

void init_official(nn::Module& module, at::Generator& generator) {
  torch::NoGradGuard no_grad;
  auto xavier_normal = [&](torch::Tensor& w) {
    const auto receptive = w.dim() > 2 ? w[0][0].numel() : 1;
    const double fan_in = static_cast<double>(w.size(1) * receptive);
    const double fan_out = static_cast<double>(w.size(0) * receptive);
    w.normal_(0.0, std::sqrt(2.0 / (fan_in + fan_out)), generator);
  };
  auto weight_and_bias = [&](torch::Tensor& w, torch::Tensor& b) {
    xavier_normal(w);
    if (b.defined()) b.zero_();
  };
  for (const auto& m : module.modules(/*include_self=*/true)) {
    if (auto* l = m->as<nn::Linear>()) {
      weight_and_bias(l->weight, l->bias);
    } else if (auto* c = m->as<nn::Conv1d>()) {
      weight_and_bias(c->weight, c->bias);
    } else if (auto* t = m->as<nn::ConvTranspose1d>()) {
      weight_and_bias(t->weight, t->bias);
    } else if (auto* g = m->as<nn::GRU>()) {
      const double k = 1.0 / std::sqrt(static_cast<double>(g->options.hidden_size()));
      for (auto& p : g->parameters(/*recurse=*/false)) p.uniform_(-k, k, generator);
    } else if (auto* cell = m->as<nn::GRUCell>()) {
      const double k = 1.0 / std::sqrt(static_cast<double>(cell->options.hidden_size()));
      for (auto& p : cell->parameters(/*recurse=*/false)) p.uniform_(-k, k, generator);
    } else if (auto* ln = m->as<nn::LayerNorm>()) {
      if (ln->weight.defined()) ln->weight.fill_(1.0);
      if (ln->bias.defined()) ln->bias.zero_();
    }
    // The learned initial GRU states of the four bidirectional encoders: torch.randn.
    for (auto& p : m->named_parameters(/*recurse=*/false))
      if (p.key() == "hidden") p.value().normal_(0.0, 1.0, generator);
  }
}

std::vector<StateEntry> state_entries(nn::Module& module, const std::string& prefix) {
  std::vector<StateEntry> out;
  for (const auto& p : module.named_parameters(/*recurse=*/true)) out.push_back({prefix + p.key(), p.value()});
  for (const auto& b : module.named_buffers(/*recurse=*/true)) out.push_back({prefix + b.key(), b.value()});
  return out;
}

TensorMap state_of(const nn::Module& module, const std::string& prefix) {
  TensorMap out;
  for (const auto& p : module.named_parameters(true)) out.emplace(prefix + p.key(), p.value().detach());
  for (const auto& b : module.named_buffers(true)) out.emplace(prefix + b.key(), b.value().detach());
  return out;
}

void load_state(const std::vector<StateEntry>& entries, const TensorMap& tensors, const std::string& source) {
  std::vector<std::string> missing, wrong_shape, wrong_dtype, unexpected;
  std::set<std::string> expected;
  for (const StateEntry& e : entries) {
    expected.insert(e.name);
    const auto it = tensors.find(e.name);
    if (it == tensors.end() || !it->second.defined()) {
      missing.push_back(e.name);
      continue;
    }
    const torch::Tensor& t = it->second;
    if (t.sizes() != e.target.sizes()) {
      std::ostringstream s;
      s << e.name << " " << t.sizes() << " (expected " << e.target.sizes() << ")";
      wrong_shape.push_back(s.str());
    }
    if (t.scalar_type() != e.target.scalar_type())
      wrong_dtype.push_back(e.name + " " + c10::toString(t.scalar_type()) + " (expected " +
                            c10::toString(e.target.scalar_type()) + ")");
  }
  for (const auto& [name, t] : tensors)
    if (!expected.count(name)) unexpected.push_back(name);

  if (!missing.empty() || !wrong_shape.empty() || !wrong_dtype.empty() || !unexpected.empty()) {
    std::string message = "weights do not match the networks:";
    auto list = [&](const char* what, const std::vector<std::string>& names) {
      if (names.empty()) return;
      message += " " + std::to_string(names.size()) + " " + what + ": ";
      for (std::size_t i = 0; i < names.size(); ++i) message += (i ? ", " : "") + names[i];
      message += ";";
    };
    list("missing", missing);
    list("unexpected", unexpected);
    list("with wrong shape", wrong_shape);
    list("with wrong dtype", wrong_dtype);
    message.pop_back();
    fail(source, "", message);
  }
  torch::NoGradGuard no_grad;
  for (const StateEntry& e : entries) e.target.copy_(tensors.at(e.name));
}

namespace {
float* kept(std::vector<torch::Tensor>& keep, const torch::Tensor& t) {
  keep.push_back(t.detach().to(torch::kFloat32).contiguous());
  return keep.back().data_ptr<float>();
}
textenc::LinearParams linear_params(torch::nn::LinearImpl& l, std::vector<torch::Tensor>& keep) {
  return {kept(keep, l.weight), kept(keep, l.bias), l.options.out_features(), l.options.in_features()};
}
textenc::LinearParams linear_params(torch::nn::Linear& l, std::vector<torch::Tensor>& keep) {
  return linear_params(*l, keep);
}
}  // namespace

namespace {
bigru::Params bigru_params(torch::nn::GRU& gru, const torch::Tensor& hidden, std::vector<torch::Tensor>& keep) {
  bigru::Params g;
  g.input = gru->options.input_size();
  g.hidden = gru->options.hidden_size();
  const torch::Tensor h0 = hidden.detach().to(torch::kFloat32).contiguous();
  if (h0.numel() != 2 * g.hidden) fail("", "hidden", "not two initial states of the GRU's width");
  auto gp = gru->named_parameters();
  auto dir = [&](const std::string& suffix, std::int64_t which) {
    return bigru::DirectionParams{kept(keep, gp["weight_ih_l0" + suffix]), kept(keep, gp["weight_hh_l0" + suffix]),
                                  kept(keep, gp["bias_ih_l0" + suffix]), kept(keep, gp["bias_hh_l0" + suffix]),
                                  kept(keep, h0.view({2, -1})[which])};
  };
  g.forward = dir("", 0);
  g.backward = dir("_reverse", 1);
  return g;
}

snippet::ConvParams conv_params(torch::nn::Conv1dImpl& c, std::vector<torch::Tensor>& keep) {
  return {kept(keep, c.weight), kept(keep, c.bias), c.options.in_channels(), c.options.out_channels()};
}
}  // namespace

textenc::Params text_front_params(torch::nn::Linear& pos_emb, torch::nn::Linear& input_emb, torch::nn::GRU& gru,
                                  const torch::Tensor& hidden, std::vector<torch::Tensor>& keep) {
  textenc::Params t;
  t.pos_emb = linear_params(pos_emb, keep);
  t.input_emb = linear_params(input_emb, keep);
  t.gru = bigru_params(gru, hidden, keep);
  return t;
}

namespace {
mlphead::Params mlp_params(torch::nn::Sequential& mlp, std::size_t blocks, const std::string& name,
                           std::vector<torch::Tensor>& keep) {
  mlphead::Params p;
  p.slope = static_cast<float>(kLeakySlope);
  // (Linear, LayerNorm, LeakyReLU) x blocks, then a Linear.
  const auto children = mlp->children();
  if (children.size() != 3 * blocks + 1)
    fail("", name, "not the official MLP of " + std::to_string(3 * blocks + 1) + " layers");
  for (std::size_t i = 0; i + 1 < children.size(); i += 3) {
    auto* lin = children[i]->as<torch::nn::Linear>();
    auto* ln = children[i + 1]->as<torch::nn::LayerNorm>();
    if (lin == nullptr || ln == nullptr) fail("", name, "not the official Linear/LayerNorm blocks");
    mlphead::BlockParams b;
    b.linear = linear_params(*lin, keep);
    b.norm_weight = kept(keep, ln->weight);
    b.norm_bias = kept(keep, ln->bias);
    p.norm_eps = static_cast<float>(ln->options.eps());
    p.blocks.push_back(b);
  }
  auto* out = children.back()->as<torch::nn::Linear>();
  if (out == nullptr) fail("", name, "does not end in a Linear layer");
  p.output = linear_params(*out, keep);
  return p;
}

}  // namespace

lengthest::Params estimator_params(MotionLenEstimatorBiGRUImpl& e, std::vector<torch::Tensor>& keep) {
  lengthest::Params p;
  p.front = text_front_params(e.pos_emb, e.input_emb, e.gru, e.hidden, keep);
  p.mlp = mlp_params(e.output, 3, "estimator.output", keep);
  return p;
}

matching::TextParams matching_text_params(TextEncoderBiGRUCoImpl& text, std::vector<torch::Tensor>& keep) {
  matching::TextParams p;
  p.front = text_front_params(text.pos_emb, text.input_emb, text.gru, text.hidden, keep);
  p.head = mlp_params(text.output_net, 1, "text_encoder.output_net", keep);
  return p;
}

snippet::EncoderParams movement_encoder_params(MovementConvEncoderImpl& movement, const std::string& name,
                                               std::vector<torch::Tensor>& keep) {
  snippet::EncoderParams p;
  // main: Conv1d, Dropout, LeakyReLU, Conv1d, Dropout, LeakyReLU (the dropouts: identity here).
  auto* c1 = movement.main[0]->as<torch::nn::Conv1d>();
  auto* c2 = movement.main[3]->as<torch::nn::Conv1d>();
  if (c1 == nullptr || c2 == nullptr) fail("", name + ".main", "not the official two Conv1d layers");
  p.conv1 = conv_params(*c1, keep);
  p.conv2 = conv_params(*c2, keep);
  p.linear = linear_params(movement.out_net, keep);
  p.slope = static_cast<float>(kLeakySlope);
  return p;
}

matching::MotionParams matching_motion_params(MovementConvEncoderImpl& movement, MotionEncoderBiGRUCoImpl& motion,
                                              std::vector<torch::Tensor>& keep) {
  matching::MotionParams p;
  p.movement = movement_encoder_params(movement, "movement_encoder", keep);
  p.input_emb = linear_params(motion.input_emb, keep);
  p.gru = bigru_params(motion.gru, motion.hidden, keep);
  p.head = mlp_params(motion.output_net, 1, "motion_encoder.output_net", keep);
  return p;
}

}  // namespace t2m::nets
