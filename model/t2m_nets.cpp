#include "model/t2m_nets.h"

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Parallel.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <numeric>
#include <vector>

#include "model/batched_gemv.h"
#include "model/gru_gates.h"
#include "model/linear_rows.h"
#include "model/row_norm.h"
#include "model/runtime/system_info.h"
#include "model/runtime/thread_pool.h"
#include "skeleton/error.h"

namespace t2m::nets {

namespace {

// While the runtime's threads share out the work (the prologue, the steps, the samples' decoding),
// each BLAS call must stay on its thread (OpenBLAS's own pool, absent from other BLAS builds: nothing to set).
class SingleThreadedBlas {
 public:
  SingleThreadedBlas() {
    saved_ = runtime::blas_threads();
    if (saved_ > 1) runtime::set_blas_threads(1);
  }
  ~SingleThreadedBlas() {
    if (saved_ > 1) runtime::set_blas_threads(saved_);
  }
  SingleThreadedBlas(const SingleThreadedBlas&) = delete;
  SingleThreadedBlas& operator=(const SingleThreadedBlas&) = delete;

 private:
  int saved_ = 0;
};

std::atomic<int> g_torch_threads{0};  // what set_num_threads last gave libtorch (0: nothing yet)

// When the last runtime::ThreadsLease ends: at::set_num_threads rebuilds caffe2's pthreadpool with
// that many threads (n - 1 workers), which nothing here uses between generations.
void release_torch_threads() {
  if (g_torch_threads.load() > 1) {
    torch::set_num_threads(1);
    g_torch_threads.store(1);
  }
}

}  // namespace

void set_num_threads(int threads, int blas_threads, int torch_threads) {
  if (threads <= 0) threads = runtime::hardware_threads();
  runtime::set_threads(threads);
  if (torch_threads <= 0) torch_threads = threads;
  // torch::set_num_threads rebuilds libtorch's pthreadpool at every call, even for the same count,
  // and the new workers spin for milliseconds on the cores the next sampling needs: only on a change.
  // (get_num_threads is the calling thread's OpenMP setting, so the count given last is kept too.)
  if (torch::get_num_threads() != torch_threads || g_torch_threads.load() != torch_threads) {
    torch::set_num_threads(torch_threads);
    g_torch_threads.store(torch_threads);
  }
  runtime::set_last_lease_hook(&release_torch_threads);
  runtime::set_blas_threads(blas_threads > 0 ? blas_threads : threads);
}

int num_threads() { return runtime::threads(); }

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

Generation T2MGeneratorImpl::generate_modules(const torch::Tensor& word_embs, const torch::Tensor& pos_ohot,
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
  if (word_hids.size(0) != batch) fail("", "generate", "the text tensors must have one row per sample");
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

// ---- inference: the runtime (model/generator_runtime.h) over this module's parameters ----------

std::vector<std::pair<std::int64_t, std::uintptr_t>> T2MGeneratorImpl::parameter_signature() {
  // Every in-place change (an optimiser step, load_state's copy_) bumps a tensor's version; a new
  // storage changes its address.
  std::vector<std::pair<std::int64_t, std::uintptr_t>> sig;
  auto add = [&](const torch::Tensor& t) {
    sig.emplace_back(t._version(), reinterpret_cast<std::uintptr_t>(t.data_ptr()));
  };
  for (const auto& t : named_parameters(true)) add(t.value());
  for (const auto& t : named_buffers(true)) add(t.value());
  return sig;
}

namespace {
// This module's parameters and buffers by their state-dict names, as contiguous float32 copies kept
// in `keep` while the runtime packs its own.
params::MapSource module_tensors(torch::nn::Module& m, std::vector<torch::Tensor>& keep) {
  params::MapSource s("T2MGenerator");
  auto add = [&](const std::string& name, const torch::Tensor& t) {
    keep.push_back(t.detach().to(torch::kFloat32).contiguous());
    s.add(name, {keep.back().data_ptr<float>(), keep.back().sizes().vec()});
  };
  for (const auto& t : m.named_parameters(true)) add(t.key(), t.value());
  for (const auto& t : m.named_buffers(true)) add(t.key(), t.value());
  return s;
}

torch::Tensor tensor_of(std::vector<float>&& v, std::vector<std::int64_t> shape) {
  auto* owned = new std::vector<float>(std::move(v));
  return torch::from_blob(owned->data(), shape, [owned](void*) { delete owned; }, torch::kFloat32);
}

std::vector<float> floats_of(const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kFloat32).contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

// One text row's tensors (1, ·, ·) as the contiguous float32 the runtime reads.
torch::Tensor text_rows(const torch::Tensor& t) { return t.to(torch::kFloat32).contiguous(); }
}  // namespace

void T2MGeneratorImpl::snapshot_runtime() {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> keep;
  const params::MapSource tensors = module_tensors(*this, keep);
  runtime_ = std::make_shared<const infer::GeneratorRuntime>(config, tensors, precision_);
  runtime_signature_ = parameter_signature();
}

const infer::GeneratorRuntime& T2MGeneratorImpl::runtime() {
  if (!runtime_ || runtime_signature_ != parameter_signature()) snapshot_runtime();
  return *runtime_;
}

void T2MGeneratorImpl::set_step_precision(StepPrecision precision) {
  precision_ = precision;
  snapshot_runtime();
}

bool T2MGeneratorImpl::step_weights_fit_half() {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> keep;
  return infer::GeneratorRuntime::step_weights_fit_half(config, module_tensors(*this, keep));
}

std::vector<torch::Tensor> T2MGeneratorImpl::decode_each(const torch::Tensor& codes,
                                                         const std::vector<std::int64_t>& lengths) {
  if (!codes.defined() || codes.dim() != 3 || codes.size(0) != static_cast<std::int64_t>(lengths.size()))
    fail("", "decode_each", "codes must be (B, T, latent) with one length per sample");
  for (std::int64_t k : lengths)
    if (k < 1 || k > codes.size(1)) fail("", "decode_each", "a length outside 1.." + std::to_string(codes.size(1)));
  const infer::GeneratorRuntime& rt = runtime();
  if (codes.size(2) != config.dim_movement_latent)
    fail("", "decode_each", "codes of " + std::to_string(codes.size(2)) + " values, the decoder takes " +
                                std::to_string(config.dim_movement_latent));
  const torch::Tensor c = codes.to(torch::kFloat32).contiguous();
  std::vector<torch::Tensor> out;
  std::vector<float*> to;
  for (std::int64_t k : lengths) {
    out.push_back(torch::empty({k * snippet::Decoder::kFramesPerCode, rt.pose()}));
    to.push_back(out.back().data_ptr<float>());
  }
  rt.decode_each(c.data_ptr<float>(), c.size(1) * c.size(2), lengths, to);
  return out;
}

Generation T2MGeneratorImpl::from_steps(infer::StepsOutput&& s, const torch::Tensor& mov_in0, bool snapshot) const {
  const std::int64_t b = s.batch, t = s.steps;
  Generation g;
  g.mov_in0 = mov_in0;
  g.codes = tensor_of(std::move(s.codes), {b, t, config.dim_movement_latent});
  g.att_weights = tensor_of(std::move(s.att_weights), {b, s.words, t});
  g.mus_pri = tensor_of(std::move(s.mus), {t * b, config.dim_z});
  g.logvars_pri = tensor_of(std::move(s.logvars), {t * b, config.dim_z});
  if (snapshot) {
    for (auto& h : s.end.h_pri) g.end.h_pri.push_back(tensor_of(std::move(h), {b, config.dim_pri_hidden}));
    for (auto& h : s.end.h_dec) g.end.h_dec.push_back(tensor_of(std::move(h), {b, config.dim_dec_hidden}));
    g.end.mov_in = tensor_of(std::move(s.end.mov_in), {b, config.dim_movement_latent});
  }
  return g;
}

namespace {
infer::Noise runtime_noise(const NoiseFn& noise, std::int64_t batch, std::int64_t dz) {
  return [&noise, batch, dz](std::int64_t step, float* eps) {
    // The noise is drawn before the step's stages: the NoiseFn may call torch or user code.
    const torch::Tensor e = noise(step, {batch, dz}).to(torch::kFloat32).contiguous();
    if (e.sizes() != torch::IntArrayRef{batch, dz}) fail("", "TextDecoder", "eps shape differs from mu");
    std::copy_n(e.data_ptr<float>(), batch * dz, eps);
  };
}

// rows of one sample's row repeated batch times.
std::vector<float> repeated(const std::vector<float>& row, std::int64_t batch) {
  std::vector<float> out;
  out.reserve(row.size() * static_cast<std::size_t>(batch));
  for (std::int64_t s = 0; s < batch; ++s) out.insert(out.end(), row.begin(), row.end());
  return out;
}
}  // namespace

Generation T2MGeneratorImpl::generate(const torch::Tensor& word_embs, const torch::Tensor& pos_ohot,
                                      const torch::Tensor& cap_lens, const torch::Tensor& m_lens,
                                      const NoiseFn& noise, std::int64_t steps, bool decode) {
  if (torch::GradMode::is_enabled()) return generate_modules(word_embs, pos_ohot, cap_lens, m_lens, noise, steps);
  if (!m_lens.defined() || m_lens.dim() != 1 || m_lens.size(0) < 1)
    fail("", "generate", "m_lens must hold one length per sample");
  const auto batch = m_lens.size(0);
  if (!word_embs.defined() || word_embs.dim() != 3 || (word_embs.size(0) != batch && word_embs.size(0) != 1))
    fail("", "generate", "the text tensors must have one row per sample, or one row for all");
  const torch::Tensor codes_left =
      torch::div(m_lens.to(torch::kCPU, torch::kInt64), config.unit_length, "floor").contiguous();
  const SingleThreadedBlas one_thread_blas;  // whatever torch op is left here wakes no BLAS pool beside the steps
  const infer::GeneratorRuntime& rt = runtime();

  // The texts encoded together, as the official batched call does: every row attends over the
  // batch's padded width (no padding mask). c0 and the initial states for one text row are shared.
  infer::StepsInput in;
  in.batch = batch;
  in.codes.assign(codes_left.data_ptr<std::int64_t>(), codes_left.data_ptr<std::int64_t>() + batch);
  in.start.mov_in = repeated(rt.initial_code(), batch);
  // The runtime's encoder, caption by caption, padded as torch's packed batch pads them: to the
  // longest caption, with zero states past each one's length.
  if (!cap_lens.defined() || cap_lens.numel() != word_embs.size(0) || !pos_ohot.defined() || pos_ohot.dim() != 3 ||
      pos_ohot.size(0) != word_embs.size(0) || word_embs.size(2) != config.dim_word || pos_ohot.size(2) != config.dim_pos_ohot)
    fail("", "generate", "cap_lens must hold one length per text row, with (rows, T, " + std::to_string(config.dim_word) +
                             ") words and (rows, T, " + std::to_string(config.dim_pos_ohot) + ") parts of speech");
  const torch::Tensor lens = cap_lens.to(torch::kCPU, torch::kInt64).contiguous();
  const std::int64_t rows = word_embs.size(0), width = lens.max().item<std::int64_t>();
  if (width < 1 || width > word_embs.size(1) || width > pos_ohot.size(1))
    fail("", "generate", "caption lengths must be 1.." + std::to_string(word_embs.size(1)));
  const std::int64_t h2 = config.text_size();
  std::vector<float> word_hids(static_cast<std::size_t>(rows * width * h2), 0.0f);
  std::vector<float> sentence(static_cast<std::size_t>(rows * h2));
  const torch::Tensor we = text_rows(word_embs), po = text_rows(pos_ohot);
  for (std::int64_t r = 0; r < rows; ++r) {
    const std::int64_t len = lens.data_ptr<std::int64_t>()[r];
    if (len < 1) fail("", "text_enc", "a caption of at least one word");
    rt.encode_text(we[r].data_ptr<float>(), po[r].data_ptr<float>(), len, word_hids.data() + r * width * h2,
                   sentence.data() + r * h2);
  }
  const std::int64_t kd = rt.key_dim();
  std::vector<float> keys(static_cast<std::size_t>(rows * width * kd)), values(keys.size());
  rt.project_keys(word_hids.data(), rows * width, keys.data(), values.data());
  for (std::int64_t r = 0; r < rows; ++r) {
    in.keys.emplace_back(keys.begin() + r * width * kd, keys.begin() + (r + 1) * width * kd);
    in.values.emplace_back(values.begin() + r * width * kd, values.begin() + (r + 1) * width * kd);
  }
  for (std::int64_t s = 0; s < batch; ++s) in.text_of.push_back(rows == 1 ? 0 : s);
  auto start = [&](bool pri) {
    std::vector<std::vector<float>> layers = rt.init_hidden(sentence.data(), rows, pri);
    if (rows == 1)
      for (auto& l : layers) l = repeated(l, batch);
    return layers;
  };
  in.start.h_pri = start(true);
  in.start.h_dec = start(false);
  const torch::Tensor mov_in0 = tensor_of(std::vector<float>(in.start.mov_in), {batch, config.dim_movement_latent});
  Generation out = from_steps(rt.run_steps(in, runtime_noise(noise, batch, config.dim_z), steps), mov_in0, false);
  if (decode) out.motions = mov_dec(out.codes);
  return out;
}

Generation T2MGeneratorImpl::generate(const Conditions& c, const NoiseFn& noise, std::int64_t steps) {
  torch::NoGradGuard no_grad;
  const auto batch = static_cast<std::int64_t>(c.codes.size());
  if (!c.word_embs.defined() || c.word_embs.dim() != 3 || !c.pos_ohot.defined() || !c.cap_lens.defined() ||
      c.pos_ohot.dim() != 3 || c.pos_ohot.size(0) != c.word_embs.size(0) || c.cap_lens.numel() != c.word_embs.size(0) ||
      c.word_embs.size(2) != config.dim_word || c.pos_ohot.size(2) != config.dim_pos_ohot)
    fail("", "generate", "the text tensors must have one row per text");
  const SingleThreadedBlas one_thread_blas;  // whatever torch op is left here wakes no BLAS pool beside the steps
  const infer::GeneratorRuntime& rt = runtime();
  const torch::Tensor lens = c.cap_lens.to(torch::kCPU, torch::kInt64).contiguous();
  const torch::Tensor we = text_rows(c.word_embs), po = text_rows(c.pos_ohot);
  infer::Conditions rc;
  for (std::int64_t t = 0; t < we.size(0); ++t) {
    const std::int64_t len = lens.data_ptr<std::int64_t>()[t];
    if (len < 1 || len > we.size(1) || len > po.size(1))
      fail("", "text_enc", "one caption of 1.." + std::to_string(we.size(1)) + " words");
    rc.texts.push_back({we[t].data_ptr<float>(), po[t].data_ptr<float>(), len});
  }
  rc.text_of = c.text_of;
  rc.codes = c.codes;
  rc.start_code_only = c.start_code_only;
  infer::StepState start;
  if (c.start) {
    const GenerationState& st = *c.start;
    auto check = [&](const torch::Tensor& t, const char* what) {
      if (!t.defined() || t.dim() != 2 || t.size(0) != batch)
        fail("", "generate", std::string("the start state's ") + what + " must have one row per sample");
      return floats_of(t);
    };
    if (!c.start_code_only && (static_cast<std::int64_t>(st.h_pri.size()) != config.n_layers ||
                               static_cast<std::int64_t>(st.h_dec.size()) != config.n_layers))
      fail("", "generate", "the start state needs one hidden state per GRU layer");
    start.mov_in = check(st.mov_in, "code");
    if (!c.start_code_only) {
      for (const auto& h : st.h_pri) start.h_pri.push_back(check(h, "prior state"));
      for (const auto& h : st.h_dec) start.h_dec.push_back(check(h, "generator state"));
    }
    rc.start = &start;
  }
  infer::StepsOutput out = rt.generate(rc, runtime_noise(noise, batch, config.dim_z), steps);
  const torch::Tensor mov_in0 =
      c.start ? tensor_of(std::vector<float>(start.mov_in), {batch, config.dim_movement_latent})
              : tensor_of(repeated(rt.initial_code(), batch), {batch, config.dim_movement_latent});
  return from_steps(std::move(out), mov_in0, true);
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

T2MNets::T2MNets(const NetConfig& c, unsigned parts) : config(c), built(parts & kAllParts) {
  if (built & kGenerator) generator = T2MGenerator(c);
  if (built & kEstimator) estimator = MotionLenEstimatorBiGRU(c.dim_word, c.dim_pos_ohot, c.dim_len_hidden, c.num_classes);
  if (built & kEvaluator) evaluator = EvaluatorNets(c);
}

std::vector<StateEntry> T2MNets::entries(unsigned parts) {
  if ((parts & kAllParts & ~built) != 0) fail("", "T2MNets", "asked for a part that was not built");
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
  // The generator's snapshots (reduced step weights, the runtime's decoder and text encoder) are
  // of the weights before: take them again.
  if ((parts & kGenerator) && generator) generator->set_step_precision(generator->step_precision());
}

TensorMap T2MNets::state(unsigned parts) {
  TensorMap out;
  for (const StateEntry& e : entries(parts)) out.emplace(e.name, e.target.detach());
  return out;
}

void T2MNets::init(std::uint64_t seed) {
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  if (built & kGenerator) init_official(*generator, gen);
  if (built & kEstimator) init_official(*estimator, gen);
  if (built & kEvaluator) init_official(*evaluator, gen);
}

void T2MNets::eval() {
  if (built & kGenerator) generator->eval();
  if (built & kEstimator) estimator->eval();
  if (built & kEvaluator) evaluator->eval();
}

}  // namespace t2m::nets
