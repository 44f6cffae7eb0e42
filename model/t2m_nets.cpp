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

const char* precision_name(StepPrecision precision) {
  switch (precision) {
    case StepPrecision::kFp32: return "fp32";
    case StepPrecision::kFp16: return "fp16";
    case StepPrecision::kInt8: return "int8";
    case StepPrecision::kBf16: return "bf16";
  }
  return "?";
}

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
  runtime::set_blas_threads(blas_threads > 0 ? blas_threads : threads);
}

int num_threads() { return runtime::threads(); }

namespace {
std::atomic<int> g_thread_users{0};
}

ThreadsLease::ThreadsLease() { g_thread_users.fetch_add(1); }

ThreadsLease::~ThreadsLease() {
  if (g_thread_users.fetch_sub(1) != 1) return;
  runtime::pool().park();
  // at::set_num_threads rebuilds caffe2's pthreadpool with that many threads (n - 1 workers), which
  // nothing here uses between generations.
  if (g_torch_threads.load() > 1) {
    torch::set_num_threads(1);
    g_torch_threads.store(1);
  }
}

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

// ---- the inference step loop -----------------------------------------------------------------

// One linear layer of the step loop: the module's float32 weight (N, K) and bias, and for the
// reduced precisions a packed copy (fp16, int8, bf16).
struct StepLinear {
  torch::Tensor weight, bias;
  gemv::PackedWeights packed;

  gemv::Weights view() const {
    if (packed.rows > 0) return packed.view();
    gemv::Weights w;
    w.rows = weight.size(0);
    w.cols = weight.size(1);
    w.data = weight.data_ptr<float>();
    w.bias = bias.data_ptr<float>();
    return w;
  }
};

// The per-step layers of the prior (seq_pri) and the generator (seq_dec), and the attention query.
struct StepWeights {
  StepLinear att_q, pri_emb, pri_mu, pri_logvar, dec_emb, dec_out0, dec_out3;
  std::vector<StepLinear> pri_ih, pri_hh, dec_ih, dec_hh;  // per GRU layer

  template <typename F>
  void for_each(F&& f) const {
    for (const StepLinear* l : {&att_q, &pri_emb, &pri_mu, &pri_logvar, &dec_emb, &dec_out0, &dec_out3}) f(*l);
    for (const auto* group : {&pri_ih, &pri_hh, &dec_ih, &dec_hh})
      for (const StepLinear& l : *group) f(l);
  }
};

namespace {

namespace nn = torch::nn;

StepLinear step_linear(const torch::Tensor& weight, const torch::Tensor& bias, StepPrecision precision,
                       const char* name) {
  if (weight.scalar_type() != torch::kFloat32 || !weight.is_contiguous() || !bias.defined() ||
      !bias.is_contiguous())
    fail("", "generate", std::string("the step loop needs contiguous float32 weights with biases (") + name + ")");
  StepLinear l{weight, bias, {}};
  if (precision == StepPrecision::kFp32) return l;
  const gemv::WeightType type = precision == StepPrecision::kFp16   ? gemv::WeightType::kF16
                                : precision == StepPrecision::kInt8 ? gemv::WeightType::kI8
                                                                    : gemv::WeightType::kBF16;
  l.packed = gemv::pack(weight.data_ptr<float>(), bias.data_ptr<float>(), weight.size(0), weight.size(1), type, name);
  l.weight = l.bias = torch::Tensor();  // the snapshot holds what it computes with, nothing more
  return l;
}

StepLinear step_linear(const nn::Linear& l, StepPrecision precision, const char* name) {
  return step_linear(l->weight, l->bias, precision, name);
}
StepLinear step_linear(nn::Sequential seq, std::size_t index, StepPrecision precision, const char* name) {
  const auto* l = seq[index]->as<nn::Linear>();
  return step_linear(l->weight, l->bias, precision, name);
}

StepWeights step_weights(T2MGeneratorImpl& g, StepPrecision precision) {
  StepWeights w;
  w.att_q = step_linear(g.att_layer->W_q, precision, "att_layer.W_q");
  w.pri_emb = step_linear(g.seq_pri->emb, 0, precision, "seq_pri.emb.0");
  w.pri_mu = step_linear(g.seq_pri->mu_net, precision, "seq_pri.mu_net");
  w.pri_logvar = step_linear(g.seq_pri->logvar_net, precision, "seq_pri.logvar_net");
  w.dec_emb = step_linear(g.seq_dec->emb, 0, precision, "seq_dec.emb.0");
  w.dec_out0 = step_linear(g.seq_dec->output, 0, precision, "seq_dec.output.0");
  w.dec_out3 = step_linear(g.seq_dec->output, 3, precision, "seq_dec.output.3");
  for (std::int64_t i = 0; i < g.config.n_layers; ++i) {
    const auto* p = g.seq_pri->gru[i]->as<nn::GRUCell>();
    w.pri_ih.push_back(step_linear(p->weight_ih, p->bias_ih, precision, "seq_pri.gru.weight_ih"));
    w.pri_hh.push_back(step_linear(p->weight_hh, p->bias_hh, precision, "seq_pri.gru.weight_hh"));
    const auto* d = g.seq_dec->gru[i]->as<nn::GRUCell>();
    w.dec_ih.push_back(step_linear(d->weight_ih, d->bias_ih, precision, "seq_dec.gru.weight_ih"));
    w.dec_hh.push_back(step_linear(d->weight_hh, d->bias_hh, precision, "seq_dec.gru.weight_hh"));
  }
  return w;
}

// Rows of a (B, width) float32 matrix, row s at data + s * stride (each row contiguous).
struct Rows {
  float* data;
  std::int64_t stride;
  float* row(std::int64_t s) const { return data + s * stride; }
};
Rows rows(const torch::Tensor& t) { return {t.data_ptr<float>(), t.stride(0)}; }

// y (B, N) = x (B, K) W^T + b.
struct LinearCall {
  const StepLinear* layer;
  Rows x, y;
};

// Runs groups of independent linear layers for the step loop on the runtime's thread pool. The
// weights are cut into blocks of rows, the chunks of one pool stage, taken by whichever thread is
// free; each block reads its rows once for the whole batch (model/batched_gemv.h). A row's result
// does not depend on the batch, the block cut, the thread that runs it or the thread count.
class StepLinears {
 public:
  StepLinears(StepPrecision precision, std::int64_t batch, runtime::ThreadPool& pool)
      : precision_(precision), batch_(batch), pool_(pool) {}

  // The samples [0, batch) the next stages compute (the step loop's running ones).
  void set_batch(std::int64_t batch) { batch_ = batch; }

  // One pool stage: the calls' row blocks, then `tasks` chunks of other work (task(t, worker)) that
  // reads none of the calls' outputs, taken by whichever thread is free once the blocks are gone.
  using Task = std::function<void(std::int64_t, int)>;
  void run(std::initializer_list<LinearCall> calls, std::int64_t tasks = 0, const Task& task = nullptr) {
    run_stage(calls.begin(), calls.size(), 0, 0, [](std::int64_t, std::int64_t) {}, tasks, task);
  }
  void run(const LinearCall* calls, std::size_t count) {
    run_stage(calls, count, 0, 0, [](std::int64_t, std::int64_t) {}, 0, nullptr);
  }

  // Layers whose rows are consumed `width` at a time (the GRU's r, z, n gates; mu and logvar): the
  // block [a, b) of the width is rows p * width + [a, b) of every call and part p, then `after(a, b)`
  // in the same chunk, so it reads only rows that chunk wrote (no stage between). `more`: layers
  // that share the stage, in plain row blocks after the aligned ones.
  template <typename After>
  void run_aligned(std::initializer_list<LinearCall> calls, std::int64_t width, After&& after,
                   const std::vector<LinearCall>& more = {}) {
    stage_.assign(calls.begin(), calls.end());
    stage_.insert(stage_.end(), more.begin(), more.end());
    run_stage(stage_.data(), stage_.size(), calls.size(), width, after, 0, nullptr);
  }

 private:
  // The first `aligned` calls aligned on `width` (run_aligned), the rest in blocks of kRowBlock rows,
  // then the tasks.
  template <typename After>
  void run_stage(const LinearCall* calls, std::size_t count, std::size_t aligned, std::int64_t width,
                 After&& after, std::int64_t tasks, const Task& task) {
    round_inputs(calls, count);
    const std::int64_t aligned_blocks = aligned > 0 ? blocks_of(width, kAlignedBlock) : 0;
    std::int64_t blocks = aligned_blocks;
    for (std::size_t c = aligned; c < count; ++c) blocks += blocks_of(calls[c].layer->view().rows, kRowBlock);
    pool_.run(blocks + tasks, [&](std::int64_t k, int worker) {
      if (k >= blocks) return task(k - blocks, worker);
      if (k < aligned_blocks) {
        const std::int64_t a = k * kAlignedBlock, b = std::min(a + kAlignedBlock, width);
        for (std::size_t c = 0; c < aligned; ++c)
          for (std::int64_t part = 0; part < calls[c].layer->view().rows; part += width)
            run_rows(calls[c], c, part + a, part + b);
        return after(a, b);
      }
      std::size_t c = aligned;
      std::int64_t first = k - aligned_blocks;  // block `first` of call c
      for (; first >= blocks_of(calls[c].layer->view().rows, kRowBlock); ++c)
        first -= blocks_of(calls[c].layer->view().rows, kRowBlock);
      run_rows(calls[c], c, first * kRowBlock, std::min((first + 1) * kRowBlock, calls[c].layer->view().rows));
    });
  }

  // 128 rows of a 1024-wide float32 layer are 512 KB: a chunk of 10 to 50 us, small enough that a
  // thread descheduled while it holds one delays the stage little, large enough to amortise the
  // claim; the rows stay in a core's cache while each group of samples reads them.
  static constexpr std::int64_t kRowBlock = 128;
  // Aligned blocks take these rows from each of several parts (3 gates: 192 rows, 16 chunks of a
  // 1024-unit GRU). 64 rather than 32 since each thread keeps to its end of a stage (the pool's
  // two-ended claim): 1 motion 2-12 % and 4 motions 2-8 % faster at the official sizes; 16 was
  // slower everywhere.
  static constexpr std::int64_t kAlignedBlock = 64;

  static std::int64_t blocks_of(std::int64_t rows, std::int64_t block) { return (rows + block - 1) / block; }

  // int8 and bf16: the group's inputs rounded once, by the calling thread, before the stage (a few
  // microseconds); call c's samples at q[at[c]] (scales at scale[scale_at[c]]) or xr[at[c]].
  void round_inputs(const LinearCall* calls, std::size_t count) {
    if (precision_ != StepPrecision::kInt8 && precision_ != StepPrecision::kBf16) return;
    const auto batch = static_cast<std::size_t>(batch_);
    // Calls that read the same input (the output layer, the query and W_hh h all read the
    // generator's state) share its one rounding: the same numbers, computed once.
    at_.resize(count);
    scale_at_.resize(count);
    plane_at_.resize(count);
    own_.resize(count);
    std::size_t total = 0, inputs = 0, plane_total = 0;
    for (std::size_t c = 0; c < count; ++c) {
      std::size_t same = 0;
      while (same < c && !(calls[same].x.data == calls[c].x.data && calls[same].x.stride == calls[c].x.stride &&
                           calls[same].layer->view().cols == calls[c].layer->view().cols))
        ++same;
      own_[c] = same == c;
      if (!own_[c]) {
        at_[c] = at_[same];
        scale_at_[c] = scale_at_[same];
        plane_at_[c] = plane_at_[same];
        continue;
      }
      const std::int64_t cols = calls[c].layer->view().cols;
      at_[c] = total;
      scale_at_[c] = inputs++ * batch;
      plane_at_[c] = plane_total;
      total += batch * static_cast<std::size_t>(cols);
      plane_total += batch * static_cast<std::size_t>(gemv::input_plane_bytes(cols));
    }
    if (precision_ == StepPrecision::kBf16) xr_.resize(total);
    if (precision_ == StepPrecision::kInt8) {
      q_.resize(total);
      scale_.resize(inputs * batch);
      planes_.resize(gemv::input_planes_read() ? plane_total : 0);
    }
    for (std::size_t c = 0; c < count; ++c) {
      if (!own_[c]) continue;
      const gemv::Weights v = calls[c].layer->view();
      if (precision_ == StepPrecision::kBf16)
        gemv::round_bf16_input(calls[c].x.data, calls[c].x.stride, batch_, v.cols, xr_.data() + at_[c]);
      else
        gemv::quantize_input(calls[c].x.data, calls[c].x.stride, batch_, v.cols, q_.data() + at_[c],
                             scale_.data() + scale_at_[c], planes(c));
    }
  }

  // Rows [begin, end) of call c (the c-th of its group, for its rounded input).
  void run_rows(const LinearCall& call, std::size_t c, std::int64_t begin, std::int64_t end) const {
    gemv::Job job;
    job.weights = call.layer->view();
    job.row_begin = begin;
    job.row_end = end;
    job.batch = batch_;
    job.x = call.x.data;
    job.x_stride = call.x.stride;
    job.y = call.y.data;
    job.y_stride = call.y.stride;
    if (precision_ == StepPrecision::kInt8) job.xq = {q_.data() + at_[c], scale_.data() + scale_at_[c], planes(c)};
    if (precision_ == StepPrecision::kBf16) job.xr = xr_.data() + at_[c];
    job.run();
  }

  // Call c's input planes, where the kernel path reads them (else none is split).
  std::uint8_t* planes(std::size_t c) { return planes_.empty() ? nullptr : planes_.data() + plane_at_[c]; }
  const std::uint8_t* planes(std::size_t c) const {
    return planes_.empty() ? nullptr : planes_.data() + plane_at_[c];
  }

  StepPrecision precision_;
  std::int64_t batch_;
  runtime::ThreadPool& pool_;
  std::vector<std::int16_t> q_;
  std::vector<std::uint8_t> planes_;  // q_ as the AVX-512 int8 kernel reads it (gemv::QuantizedInput)
  std::vector<float> scale_, xr_;
  std::vector<std::size_t> at_, scale_at_, plane_at_;  // per call: its rounded input's offsets in q_ or xr_, scale_, planes_
  std::vector<char> own_;                    // per call: the first to read its input (rounds it)
  std::vector<LinearCall> stage_;  // run_aligned's calls
};

// A LayerNorm's affine parameters and eps as plain rows, with the LeakyReLU after it in the emb /
// output Sequentials (model/row_norm.h).
rownorm::Norm row_norm(const nn::LayerNormImpl& ln) {
  rownorm::Norm n;
  n.gamma = ln.weight.data_ptr<float>();
  n.beta = ln.bias.data_ptr<float>();
  n.eps = ln.options.eps();
  n.slope = static_cast<float>(kLeakySlope);
  return n;
}

// z = eps * exp(logvar / 2) + mu for one sample (the reparameterisation of TextDecoder::forward).
void reparameterise(const float* eps, const float* mu, const float* logvar, std::int64_t n, float* z) {
  for (std::int64_t j = 0; j < n; ++j) z[j] = eps[j] * std::exp(logvar[j] * 0.5f) + mu[j];
}

// The attention of one step, sample by sample: scaled dot products of the query with each word's
// key, a softmax over the words (no padding mask, official) and the weighted sum of the values.
// A handful of words: plain loops, not a BLAS call a step (whose idle threads then spin). Each
// sample's sums run in one fixed order, in double. The pool's workers may run samples at once.
class WordAttention {
 public:
  // keys[r], values[r]: text r's (words_r, dim) float32, contiguous; sample s attends over the words
  // of text text_of[s] (one text may serve every sample).
  WordAttention(std::vector<torch::Tensor> keys, std::vector<torch::Tensor> values,
                std::vector<std::int64_t> text_of, int threads)
      : keys_(std::move(keys)), values_(std::move(values)), text_of_(std::move(text_of)),
        dim_(keys_.front().size(1)), scale_(1.0 / std::sqrt(static_cast<double>(dim_))),
        scratch_(static_cast<std::size_t>(threads)) {
    for (const torch::Tensor& k : keys_) words_ = std::max(words_, k.size(0));
  }

  std::int64_t words() const { return words_; }  // the most words of any text

  // att_vec (dim) and weights[t * weight_stride] (t below the text's words) for sample s of the
  // query (dim), on pool worker `worker` (its scratch).
  void run(std::int64_t s, const float* query, float* att_vec, float* weights, std::int64_t weight_stride,
           int worker) {
    const auto text = static_cast<std::size_t>(text_of_[static_cast<std::size_t>(s)]);
    const std::int64_t words = keys_[text].size(0);
    const float* keys = keys_[text].data_ptr<float>();
    const float* values = values_[text].data_ptr<float>();
    Scratch& mine = scratch_[static_cast<std::size_t>(worker)];
    mine.logits.resize(static_cast<std::size_t>(words));
    double peak = -std::numeric_limits<double>::infinity();
    for (std::int64_t t = 0; t < words; ++t) {
      mine.logits[t] = dot(keys + t * dim_, query) * scale_;
      peak = std::max(peak, mine.logits[t]);
    }
    double total = 0.0;
    for (double& l : mine.logits) total += (l = std::exp(l - peak));
    mine.sums.assign(static_cast<std::size_t>(dim_), 0.0);
    for (std::int64_t t = 0; t < words; ++t) {
      const double w = mine.logits[t] / total;
      weights[t * weight_stride] = static_cast<float>(w);
      const float* v = values + t * dim_;
      for (std::int64_t k = 0; k < dim_; ++k) mine.sums[k] += w * v[k];
    }
    for (std::int64_t k = 0; k < dim_; ++k) att_vec[k] = static_cast<float>(mine.sums[k]);
  }

 private:
  // Four partial sums (column k into k % 4), then added pairwise: a fixed order, four times the
  // throughput of one chain of dependent additions.
  double dot(const float* a, const float* b) const {
    double part[4] = {0.0, 0.0, 0.0, 0.0};
    std::int64_t k = 0;
    for (; k + 4 <= dim_; k += 4)
      for (int l = 0; l < 4; ++l) part[l] += static_cast<double>(a[k + l]) * b[k + l];
    for (; k < dim_; ++k) part[0] += static_cast<double>(a[k]) * b[k];
    return (part[0] + part[1]) + (part[2] + part[3]);
  }

  struct Scratch {
    std::vector<double> logits, sums;
  };

  std::vector<torch::Tensor> keys_, values_;
  std::vector<std::int64_t> text_of_;
  std::int64_t words_ = 0, dim_;
  double scale_;
  std::vector<Scratch> scratch_;  // per worker of the pool
};

torch::Tensor rows_for(const torch::Tensor& t, std::int64_t batch) {
  return t.size(0) == batch ? t.contiguous() : t.expand({batch, -1}).contiguous();
}

}  // namespace

void T2MGeneratorImpl::set_step_precision(StepPrecision precision) {
  torch::NoGradGuard no_grad;
  precision_ = precision;
  snapshot_runtime();
  reduced_ = precision == StepPrecision::kFp32 ? nullptr
                                               : std::make_shared<const StepWeights>(step_weights(*this, precision));
}

bool T2MGeneratorImpl::step_weights_fit_half() {
  torch::NoGradGuard no_grad;
  bool fits = true;
  step_weights(*this, StepPrecision::kFp32).for_each([&](const StepLinear& l) {
    for (const torch::Tensor* t : {&l.weight, &l.bias})
      fits = fits && t->to(torch::kHalf).to(torch::kFloat32).equal(*t);
  });
  return fits;
}

struct T2MGeneratorImpl::PrologueWeights {
  gemv::PackedWeights keys, values, init_pri, init_dec;
  std::int64_t hidden_pri = 0, hidden_dec = 0;
};

void T2MGeneratorImpl::snapshot_runtime() {
  torch::NoGradGuard no_grad;
  auto* d1 = mov_dec->main[0]->as<nn::ConvTranspose1d>();
  auto* d2 = mov_dec->main[2]->as<nn::ConvTranspose1d>();
  const auto f32 = [](const torch::Tensor& t) { return t.to(torch::kFloat32).contiguous(); };
  // Contiguous float32 copies live only while the decoder packs its own.
  const torch::Tensor w1 = f32(d1->weight), b1 = f32(d1->bias), w2 = f32(d2->weight), b2 = f32(d2->bias),
                      wl = f32(mov_dec->out_net->weight), bl = f32(mov_dec->out_net->bias);
  snippet::DecoderParams p;
  p.deconv1 = {w1.data_ptr<float>(), b1.data_ptr<float>(), w1.size(0), w1.size(1)};
  p.deconv2 = {w2.data_ptr<float>(), b2.data_ptr<float>(), w2.size(0), w2.size(1)};
  p.linear_weight = wl.data_ptr<float>();
  p.linear_bias = bl.data_ptr<float>();
  p.slope = static_cast<float>(kLeakySlope);
  if (w1.size(2) != snippet::Decoder::kFramesPerCode || w2.size(2) != snippet::Decoder::kFramesPerCode ||
      wl.size(0) != w2.size(1) || wl.size(1) != w2.size(1))
    fail("", "mov_dec", "not the official decoder's shape (kernel 4, a square linear layer on the pose)");
  decoder_ = std::make_shared<const snippet::Decoder>(p, "mov_dec");

  std::vector<torch::Tensor> keep;
  const textenc::Params t = text_front_params(text_enc->pos_emb, text_enc->input_emb, text_enc->gru, text_enc->hidden, keep);
  text_encoder_ = std::make_shared<const textenc::Encoder>(t, "text_enc");
  {
    const snippet::Encoder enc(movement_encoder_params(*mov_enc, "mov_enc", keep), "mov_enc");
    const std::int64_t frames = config.unit_length;
    const std::vector<float> zeros(static_cast<std::size_t>(frames * enc.input()), 0.0f);
    initial_code_ = torch::empty({1, enc.latent()});
    enc.run(zeros.data(), frames, enc.input(), frames, 1, initial_code_.data_ptr<float>(), "mov_enc");
  }

  auto packed = [&](nn::Linear& l, const std::string& name) {
    const torch::Tensor w = f32(l->weight);
    const torch::Tensor b = l->bias.defined() ? f32(l->bias) : torch::Tensor();  // W_k has none (official)
    return gemv::pack(w.data_ptr<float>(), b.defined() ? b.data_ptr<float>() : nullptr, w.size(0), w.size(1),
                      gemv::WeightType::kF32, name);
  };
  auto weights = std::make_shared<PrologueWeights>();
  weights->keys = packed(att_layer->W_k, "att_layer.W_k");
  weights->values = packed(att_layer->W_v, "att_layer.W_v");
  weights->init_pri = packed(seq_pri->z2init, "seq_pri.z2init");
  weights->init_dec = packed(seq_dec->z2init, "seq_dec.z2init");
  weights->hidden_pri = seq_pri->hidden_size;
  weights->hidden_dec = seq_dec->hidden_size;
  prologue_ = std::move(weights);
}

namespace {
// y (rows of w.rows) = W x + b for `rows` rows of x, 8 rows a product: a row's numbers are its own.
torch::Tensor project_rows(const gemv::PackedWeights& w, const torch::Tensor& x, const char* name) {
  const torch::Tensor in = x.to(torch::kFloat32).contiguous();
  if (in.size(-1) != w.cols) fail("", name, "takes rows of " + std::to_string(w.cols) + " values");
  const std::int64_t rows = in.numel() / w.cols;
  std::vector<std::int64_t> shape(in.sizes().begin(), in.sizes().end());
  shape.back() = w.rows;
  torch::Tensor out = torch::empty(shape);
  gemv::linear_rows(w, in.data_ptr<float>(), rows, out.data_ptr<float>());
  return out;
}
}  // namespace

const torch::Tensor& T2MGeneratorImpl::runtime_initial_code() {
  if (!initial_code_.defined()) snapshot_runtime();
  return initial_code_;
}

std::pair<torch::Tensor, torch::Tensor> T2MGeneratorImpl::project_keys(const torch::Tensor& word_hids) const {
  if (!prologue_) fail("", "generate", "the runtime's snapshot is not taken (encode_text takes it)");
  return {project_rows(prologue_->keys, word_hids, "att_layer.W_k"),
          project_rows(prologue_->values, word_hids, "att_layer.W_v")};
}

std::vector<torch::Tensor> T2MGeneratorImpl::init_hidden(const torch::Tensor& sentence, bool pri) const {
  if (!prologue_) fail("", "generate", "the runtime's snapshot is not taken (encode_text takes it)");
  const torch::Tensor h = project_rows(pri ? prologue_->init_pri : prologue_->init_dec, sentence,
                                      pri ? "seq_pri.z2init" : "seq_dec.z2init");
  std::vector<torch::Tensor> layers;
  for (const torch::Tensor& l : torch::split(h, pri ? prologue_->hidden_pri : prologue_->hidden_dec, -1))
    layers.push_back(l.contiguous());
  return layers;
}

std::pair<torch::Tensor, torch::Tensor> T2MGeneratorImpl::encode_text(const torch::Tensor& word_embs,
                                                                      const torch::Tensor& pos_ohot,
                                                                      std::int64_t length) {
  if (!text_encoder_) snapshot_runtime();
  const textenc::Encoder& e = *text_encoder_;
  if (word_embs.dim() != 3 || word_embs.size(0) != 1 || word_embs.size(2) != e.word_size() || pos_ohot.dim() != 3 ||
      pos_ohot.size(2) != e.pos_size() || length < 1 || length > word_embs.size(1) || length > pos_ohot.size(1))
    fail("", "text_enc", "one caption of (1, T, " + std::to_string(e.word_size()) + ") words and (1, T, " +
                             std::to_string(e.pos_size()) + ") parts of speech with 1..T words");
  const torch::Tensor w = word_embs[0].narrow(0, 0, length).to(torch::kFloat32).contiguous();
  const torch::Tensor p = pos_ohot[0].narrow(0, 0, length).to(torch::kFloat32).contiguous();
  const std::int64_t h = e.hidden();
  std::vector<float> seq(static_cast<std::size_t>(length * 2 * h));
  torch::Tensor sentence = torch::empty({1, 2 * h});
  e.run(w.data_ptr<float>(), p.data_ptr<float>(), length, seq.data(), sentence.data_ptr<float>(), "text_enc");
  // The official quirk (TextEncoderBiGRU::forward): word t carries the backward state of word length-1-t.
  torch::Tensor word_hids = torch::empty({1, length, 2 * h});
  float* out = word_hids.data_ptr<float>();
  for (std::int64_t t = 0; t < length; ++t) {
    std::copy_n(seq.data() + t * 2 * h, h, out + t * 2 * h);
    std::copy_n(seq.data() + (length - 1 - t) * 2 * h + h, h, out + t * 2 * h + h);
  }
  return {word_hids, sentence};
}

std::vector<torch::Tensor> T2MGeneratorImpl::decode_each(const torch::Tensor& codes,
                                                         const std::vector<std::int64_t>& lengths) {
  if (!codes.defined() || codes.dim() != 3 || codes.size(0) != static_cast<std::int64_t>(lengths.size()))
    fail("", "decode_each", "codes must be (B, T, latent) with one length per sample");
  for (std::int64_t k : lengths)
    if (k < 1 || k > codes.size(1)) fail("", "decode_each", "a length outside 1.." + std::to_string(codes.size(1)));
  if (!decoder_) snapshot_runtime();
  const snippet::Decoder& dec = *decoder_;
  const SingleThreadedBlas one_thread_blas;  // its GEMMs run on the pool's threads, each on its own
  if (codes.size(2) != dec.latent())
    fail("", "decode_each", "codes of " + std::to_string(codes.size(2)) + " values, the decoder takes " +
                                std::to_string(dec.latent()));
  const torch::Tensor c = codes.to(torch::kFloat32).contiguous();
  const auto n = static_cast<std::int64_t>(lengths.size());
  std::vector<torch::Tensor> out(lengths.size());
  for (std::int64_t k = 0; k < n; ++k)
    out[static_cast<std::size_t>(k)] =
        torch::empty({lengths[static_cast<std::size_t>(k)] * snippet::Decoder::kFramesPerCode, dec.pose()});
  // The decoder's stages are a fixed cut into blocks of weight rows (model/snippet_decoder.h), so
  // a sample comes out the same whether its blocks run in order on one thread (Decoder::run) or
  // as pool stages over every sample's blocks: the same numbers whatever the batch and the
  // threads. With at least one sample a thread, each sample on one thread (one stage, no
  // hand-offs); with fewer (1 motion on 2 threads), every block a chunk, so that one sample's
  // decoding takes all the threads (one 196-frame sample: 3.2 ms on one thread, 2.2 on two).
  // The buffers (1.2 MB a 196-frame sample at the official sizes) are each thread's own, kept
  // from call to call: fresh pages cost a fault and a zeroing each, about as long as the products.
  auto prepare = [&](snippet::Decoder::Work& w, std::int64_t k) {
    const auto i = static_cast<std::size_t>(k);
    dec.prepare(w, c.data_ptr<float>() + k * c.size(1) * c.size(2), lengths[i], out[i].data_ptr<float>(),
                "decode_each sample " + std::to_string(k));
  };
  runtime::ThreadPool& pool = runtime::pool();
  if (n >= pool.threads()) {
    pool.run(n, [&](std::int64_t k, int) {
      thread_local snippet::Decoder::Work mine;
      prepare(mine, k);
      dec.run(mine);
    });
    return out;
  }
  // Fewer samples than threads: every sample's buffers live through all the stages.
  thread_local std::vector<snippet::Decoder::Work> kept;
  if (kept.size() < lengths.size()) kept.resize(lengths.size());
  std::vector<snippet::Decoder::Work>& work = kept;
  for (std::int64_t k = 0; k < n; ++k) prepare(work[static_cast<std::size_t>(k)], k);
  for (int stage = 0; stage < snippet::Decoder::kStages; ++stage) {
    const std::int64_t blocks = dec.chunks(stage);
    pool.run(n * blocks, [&](std::int64_t chunk, int) {
      dec.run_chunk(stage, chunk % blocks, work[static_cast<std::size_t>(chunk / blocks)]);
    });
    if (stage + 1 < snippet::Decoder::kStages)
      pool.run(n, [&](std::int64_t k, int) { dec.gather(stage, work[static_cast<std::size_t>(k)]); });
  }
  return out;
}

// What generate() computes before its steps: per sample its text's keys and values, its start
// state and its codes.
struct T2MGeneratorImpl::Prologue {
  std::int64_t batch = 0;
  std::vector<std::int64_t> codes;        // per sample (the old interface allows 0)
  std::vector<torch::Tensor> keys, values;  // per text: (words, dim)
  std::vector<std::int64_t> text_of;      // per sample
  std::vector<torch::Tensor> h_pri, h_dec;  // per layer: (B, hidden), contiguous, owned
  torch::Tensor mov_in0;                  // (B, latent)
  bool snapshot = false;                  // fill Generation::end
  // Samples leave the batch after their last code: their steps past it are not computed (the
  // codes, attention weights, mus and logvars there stay 0). Off for the old interface, whose
  // callers decode every step.
  bool drop_finished = false;
};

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

  // The texts encoded together, as the official batched call does: every row attends over the
  // batch's padded width (no padding mask). c0 and the initial states for one text row are shared.
  Prologue p;
  p.batch = batch;
  p.codes.assign(codes_left.data_ptr<std::int64_t>(), codes_left.data_ptr<std::int64_t>() + batch);
  p.mov_in0 = rows_for(runtime_initial_code(), batch);
  // The runtime's encoder, caption by caption, padded as torch's packed batch pads them: to the
  // longest caption, with zero states past each one's length.
  if (!cap_lens.defined() || cap_lens.numel() != word_embs.size(0))
    fail("", "generate", "cap_lens must hold one length per text row");
  const torch::Tensor lens = cap_lens.to(torch::kCPU, torch::kInt64).contiguous();
  const std::int64_t rows = word_embs.size(0), width = lens.max().item<std::int64_t>();
  if (width < 1 || width > word_embs.size(1)) fail("", "generate", "caption lengths must be 1.." + std::to_string(word_embs.size(1)));
  torch::Tensor word_hids = torch::zeros({rows, width, 2 * text_enc->hidden_size});
  torch::Tensor sentence = torch::empty({rows, 2 * text_enc->hidden_size});
  for (std::int64_t r = 0; r < rows; ++r) {
    const std::int64_t len = lens.data_ptr<std::int64_t>()[r];
    auto [wh, se] = encode_text(word_embs.narrow(0, r, 1), pos_ohot.narrow(0, r, 1), len);
    word_hids[r].narrow(0, 0, len).copy_(wh[0]);
    sentence[r].copy_(se[0]);
  }
  const auto [key_set, values] = project_keys(word_hids);
  for (std::int64_t r = 0; r < key_set.size(0); ++r) {
    p.keys.push_back(key_set[r].contiguous());
    p.values.push_back(values[r].contiguous());
  }
  for (std::int64_t s = 0; s < batch; ++s) p.text_of.push_back(key_set.size(0) == 1 ? 0 : s);
  p.h_pri = init_hidden(sentence, true);
  p.h_dec = init_hidden(sentence, false);
  for (auto& h : p.h_pri) h = rows_for(h, batch);
  for (auto& h : p.h_dec) h = rows_for(h, batch);
  Generation out = run_steps(p, noise, steps);
  if (decode) out.motions = mov_dec(out.codes);
  return out;
}

Generation T2MGeneratorImpl::generate(const Conditions& c, const NoiseFn& noise, std::int64_t steps) {
  torch::NoGradGuard no_grad;
  const auto batch = static_cast<std::int64_t>(c.codes.size());
  if (batch < 1 || c.text_of.size() != c.codes.size())
    fail("", "generate", "conditions need one text and one code count per sample");
  if (!c.word_embs.defined() || c.word_embs.dim() != 3 || !c.pos_ohot.defined() || !c.cap_lens.defined() ||
      c.pos_ohot.size(0) != c.word_embs.size(0) || c.cap_lens.numel() != c.word_embs.size(0))
    fail("", "generate", "the text tensors must have one row per text");
  const std::int64_t texts = c.word_embs.size(0);
  for (std::size_t s = 0; s < c.codes.size(); ++s) {
    if (c.codes[s] < 1) fail("", "generate", "sample " + std::to_string(s) + " has no code to make");
    if (c.text_of[s] < 0 || c.text_of[s] >= texts)
      fail("", "generate", "sample " + std::to_string(s) + " names no text of the call");
  }
  const SingleThreadedBlas one_thread_blas;  // whatever torch op is left here wakes no BLAS pool beside the steps
  Prologue p;
  p.batch = batch;
  p.codes = c.codes;
  p.text_of = c.text_of;
  p.snapshot = true;
  p.drop_finished = true;
  // Each text alone (batch 1): its encoding, keys, values and initial states are those of a caption
  // generated by itself, whatever else shares the call.
  const torch::Tensor lens = c.cap_lens.to(torch::kCPU, torch::kInt64).contiguous();
  std::vector<std::vector<torch::Tensor>> init_pri, init_dec;
  for (std::int64_t t = 0; t < texts; ++t) {
    auto [word_hids, sentence] =
        encode_text(c.word_embs.narrow(0, t, 1), c.pos_ohot.narrow(0, t, 1), lens.data_ptr<std::int64_t>()[t]);
    const auto [key_set, values] = project_keys(word_hids);
    p.keys.push_back(key_set[0].contiguous());
    p.values.push_back(values[0].contiguous());
    if (!c.start || c.start_code_only) {
      init_pri.push_back(init_hidden(sentence, true));
      init_dec.push_back(init_hidden(sentence, false));
    }
  }
  auto gather = [&](const std::vector<std::vector<torch::Tensor>>& per_text, std::size_t layer) {
    std::vector<torch::Tensor> picked;
    for (std::int64_t t : c.text_of) picked.push_back(per_text[static_cast<std::size_t>(t)][layer]);
    return torch::cat(picked, 0).contiguous();
  };
  if (c.start) {
    const GenerationState& st = *c.start;
    auto check = [&](const torch::Tensor& t, const char* what) {
      if (!t.defined() || t.dim() != 2 || t.size(0) != batch)
        fail("", "generate", std::string("the start state's ") + what + " must have one row per sample");
      return t.to(torch::kFloat32).contiguous().clone();
    };
    if (!c.start_code_only && (static_cast<std::int64_t>(st.h_pri.size()) != config.n_layers ||
                               static_cast<std::int64_t>(st.h_dec.size()) != config.n_layers))
      fail("", "generate", "the start state needs one hidden state per GRU layer");
    p.mov_in0 = check(st.mov_in, "code");
    if (c.start_code_only) {
      for (std::size_t l = 0; l < init_pri.front().size(); ++l) p.h_pri.push_back(gather(init_pri, l));
      for (std::size_t l = 0; l < init_dec.front().size(); ++l) p.h_dec.push_back(gather(init_dec, l));
    } else {
      for (const auto& h : st.h_pri) p.h_pri.push_back(check(h, "prior state"));
      for (const auto& h : st.h_dec) p.h_dec.push_back(check(h, "generator state"));
    }
  } else {
    for (std::size_t l = 0; l < init_pri.front().size(); ++l) p.h_pri.push_back(gather(init_pri, l));
    for (std::size_t l = 0; l < init_dec.front().size(); ++l) p.h_dec.push_back(gather(init_dec, l));
    p.mov_in0 = rows_for(runtime_initial_code(), batch);
  }
  return run_steps(p, noise, steps);
}

Generation T2MGeneratorImpl::run_steps(const Prologue& p, const NoiseFn& noise, std::int64_t steps) {
  const std::int64_t batch = p.batch;
  const std::int64_t most_codes = *std::max_element(p.codes.begin(), p.codes.end());
  if (steps < 0) steps = most_codes;
  if (steps < 1) fail("", "generate", "no step to run (m_lens below one unit)");

  const bool reduced = precision_ != StepPrecision::kFp32;
  const StepWeights fp32_weights = reduced ? StepWeights{} : step_weights(*this, StepPrecision::kFp32);
  const StepWeights& w = reduced ? *reduced_ : fp32_weights;
  runtime::ThreadPool& pool = runtime::pool();
  const int threads = pool.threads();
  StepLinears linears(precision_, batch, pool);
  const gemv::Isa isa = gemv::chosen_isa();  // the GRU updates' and norms' path, as the products'

  // With drop_finished the samples run longest first, so that those still running are always the
  // rows [0, active): a step computes only them (a sample's numbers never depend on the others in
  // its batch), and with lengths drawn from the estimator the last steps carry a few samples, not
  // all. Row s of every buffer below is sample order[s]; the outputs are written in the callers'
  // order.
  std::vector<std::int64_t> order(static_cast<std::size_t>(batch));
  std::iota(order.begin(), order.end(), 0);
  if (p.drop_finished)
    std::stable_sort(order.begin(), order.end(), [&](std::int64_t a, std::int64_t b) {
      return p.codes[static_cast<std::size_t>(a)] > p.codes[static_cast<std::size_t>(b)];
    });
  bool permuted = false;
  for (std::int64_t s = 0; s < batch; ++s) permuted |= order[static_cast<std::size_t>(s)] != s;
  std::vector<std::int64_t> left_of(static_cast<std::size_t>(batch)), text_of(static_cast<std::size_t>(batch));
  for (std::size_t s = 0; s < order.size(); ++s) {
    left_of[s] = p.codes[static_cast<std::size_t>(order[s])];
    text_of[s] = p.text_of[static_cast<std::size_t>(order[s])];
  }
  const torch::Tensor order_index = torch::from_blob(order.data(), {batch}, torch::kInt64);
  auto in_order = [&](const torch::Tensor& t) {
    return permuted ? t.index_select(0, order_index).contiguous() : t.clone();
  };
  // The samples step i computes: those with a code left to make (all of them without drop_finished).
  auto running = [&](std::int64_t i) {
    if (!p.drop_finished) return batch;
    std::int64_t n = 0;
    while (n < batch && left_of[static_cast<std::size_t>(n)] > i) ++n;
    return n;
  };

  // What does not change over the steps: c0 (or the start's code), the words' attention keys and
  // values, the initial states (the prologue's).
  Generation out;
  out.mov_in0 = p.mov_in0;
  WordAttention attention(p.keys, p.values, text_of, threads);
  std::vector<torch::Tensor> h_pri, h_dec;  // updated in place by the steps
  for (const auto& h : p.h_pri) h_pri.push_back(in_order(h));
  for (const auto& h : p.h_dec) h_dec.push_back(in_order(h));
  const torch::Tensor pe_pri = seq_pri->positional_encoder->pe.contiguous();
  const torch::Tensor pe_dec = seq_dec->positional_encoder->pe.contiguous();
  if (most_codes >= std::min(pe_pri.size(0), pe_dec.size(0)))
    fail("", "PositionalEncoding", "position outside the table of " + std::to_string(pe_pri.size(0)) + " rows");
  const rownorm::Norm ln_pri = row_norm(*seq_pri->emb[1]->as<nn::LayerNorm>());
  const rownorm::Norm ln_dec = row_norm(*seq_dec->emb[1]->as<nn::LayerNorm>());
  const rownorm::Norm ln_out = row_norm(*seq_dec->output[1]->as<nn::LayerNorm>());

  // Buffers reused by every step. `in` = [mov_in | att_vec | z]: the prior reads its first two parts,
  // the generator all three (the official torch.cat inputs, without the copies).
  const auto lat = config.dim_movement_latent, att = att_layer->value_dim, dz = config.dim_z;
  const auto f32 = torch::TensorOptions().dtype(torch::kFloat32);
  const torch::Tensor in = torch::empty({batch, lat + att + dz}, f32);
  in.narrow(1, 0, lat).copy_(in_order(out.mov_in0));
  const Rows in_pri = rows(in), in_dec = rows(in), in_mov = rows(in), in_att = rows(in.narrow(1, lat, att));
  const Rows in_z = rows(in.narrow(1, lat + att, dz));
  std::vector<torch::Tensor> storage;  // what the Rows below point into
  auto buffer = [&](const StepLinear& l) {
    storage.push_back(torch::empty({batch, l.view().rows}, f32));
    return rows(storage.back());
  };
  const Rows query = buffer(w.att_q), pri_e = buffer(w.pri_emb), dec_e = buffer(w.dec_emb), dec_o0 = buffer(w.dec_out0);
  const Rows pri_gi = buffer(w.pri_ih[0]), dec_gi = buffer(w.dec_ih[0]);
  std::vector<Rows> pri_gh, dec_gh;
  for (std::int64_t l = 0; l < config.n_layers; ++l) {
    pri_gh.push_back(buffer(w.pri_hh[l]));
    dec_gh.push_back(buffer(w.dec_hh[l]));
  }
  // The layer norms' outputs, computed by the calling thread between the stages (a few microseconds).
  struct Normalised {
    Rows pri_x, dec_x, o;
  };
  const Normalised mine{buffer(w.pri_emb), buffer(w.dec_emb), buffer(w.dec_out0)};
  const auto fresh = [&](torch::IntArrayRef shape) {
    return p.drop_finished ? torch::zeros(shape, f32) : torch::empty(shape, f32);
  };
  out.codes = fresh({batch, steps, lat});
  out.att_weights = torch::zeros({batch, attention.words(), steps}, f32);  // a shorter text's rows stay 0
  out.mus_pri = fresh({steps * batch, dz});  // row i * batch + s: in the loop's order until the end
  out.logvars_pri = fresh({steps * batch, dz});

  std::vector<Rows> hs_pri, hs_dec;
  for (const torch::Tensor& h : h_pri) hs_pri.push_back(rows(h));
  for (const torch::Tensor& h : h_dec) hs_dec.push_back(rows(h));
  // The recurrent halves of the GRUs (W_hh h) read only the states a step starts from: the prior's
  // run beside its mu and logvar of the step before, the generator's beside its output layer (with
  // the attention query, which reads the same state).
  std::vector<LinearCall> pri_recurrent, dec_recurrent;
  for (std::int64_t l = 0; l < config.n_layers; ++l) {
    pri_recurrent.push_back({&w.pri_hh[l], hs_pri[l], pri_gh[l]});
    dec_recurrent.push_back({&w.dec_hh[l], hs_dec[l], dec_gh[l]});
  }

  // Per sample: the positional row of step i, tta = m_len / unit_length - i held at 0 past the end.
  const std::int64_t* left = left_of.data();
  const Rows pe_pri_rows = rows(pe_pri), pe_dec_rows = rows(pe_dec);
  auto tta = [&](std::int64_t s, std::int64_t i) { return std::max<std::int64_t>(left[s] - i, 0); };
  const std::int64_t hid_pri = h_pri[0].size(1), hid_dec = h_dec[0].size(1);
  const Rows weights = rows(out.att_weights);
  // Step i's attention, sample s: from the query of the generator's state before step i.
  auto attend = [&](std::int64_t i, std::int64_t s, int worker) {
    attention.run(s, query.row(s), in_att.row(s), weights.row(order[static_cast<std::size_t>(s)]) + i, steps, worker);
  };
  // Step 0's recurrent halves, query and attention; each later step's come in stages of the step
  // before.
  {
    std::vector<LinearCall> first{{&w.att_q, hs_dec.back(), query}};
    first.insert(first.end(), pri_recurrent.begin(), pri_recurrent.end());
    first.insert(first.end(), dec_recurrent.begin(), dec_recurrent.end());
    linears.set_batch(running(0));
    linears.run(first.data(), first.size());
    pool.run(running(0), [&](std::int64_t s, int worker) { attend(0, s, worker); });
  }

  // One step, on the calling thread: the layers' row blocks (and the attention's samples) are pool
  // stages, 7 a step, each waiting on the one before; what is cheap (layer norms, rounding of the
  // inputs) the caller does between them.
  std::vector<LinearCall> calls;  // a stage's, reused
  const std::vector<LinearCall> none;
  auto step = [&](std::int64_t i, Rows eps) {
    const bool next = i + 1 < steps;
    const std::int64_t active = running(i), active_next = next ? running(i + 1) : 0;
    linears.set_batch(active);
    // Prior: every layer reads the same x (official).
    linears.run({{&w.pri_emb, in_pri, pri_e}});
    for (std::int64_t s = 0; s < active; ++s)
      rownorm::norm_leaky(isa, pri_e.row(s), hid_pri, ln_pri, pe_pri_rows.row(tta(s, i)), mine.pri_x.row(s));
    for (std::int64_t l = 0; l < config.n_layers; ++l) {
      const Rows gh = pri_gh[l], h = hs_pri[l];
      linears.run_aligned({{&w.pri_ih[l], mine.pri_x, pri_gi}}, hid_pri, [&](std::int64_t a, std::int64_t b) {
        for (std::int64_t s = 0; s < active; ++s)
          gru::update(isa, pri_gi.row(s), gh.row(s), hid_pri, a, b, h.row(s), h.row(s));
      });
    }
    // mu and logvar straight into this step's rows of the stacked outputs, then z; beside them the
    // next step's W_hh h of the prior.
    const Rows mu{rows(out.mus_pri).row(i * batch), dz}, logvar{rows(out.logvars_pri).row(i * batch), dz};
    linears.run_aligned({{&w.pri_mu, hs_pri.back(), mu}, {&w.pri_logvar, hs_pri.back(), logvar}}, dz,
                        [&](std::int64_t a, std::int64_t b) {
                          for (std::int64_t s = 0; s < active; ++s)
                            reparameterise(eps.row(s) + a, mu.row(s) + a, logvar.row(s) + a, b - a, in_z.row(s) + a);
                        },
                        next ? pri_recurrent : none);

    // Generator; its code goes straight into the next step's input.
    linears.run({{&w.dec_emb, in_dec, dec_e}});
    for (std::int64_t s = 0; s < active; ++s)
      rownorm::norm_leaky(isa, dec_e.row(s), hid_dec, ln_dec, pe_dec_rows.row(tta(s, i)), mine.dec_x.row(s));
    Rows x = mine.dec_x;
    for (std::int64_t l = 0; l < config.n_layers; ++l) {
      const Rows gh = dec_gh[l], h = hs_dec[l];
      linears.run_aligned({{&w.dec_ih[l], x, dec_gi}}, hid_dec, [&](std::int64_t a, std::int64_t b) {
        for (std::int64_t s = 0; s < active; ++s)
          gru::update(isa, dec_gi.row(s), gh.row(s), hid_dec, a, b, h.row(s), h.row(s));
      });
      x = h;
    }
    // The next step's query and W_hh h of the generator read the state the output layer reads, and
    // its attention only the query: they share the output's two stages (the attention writes
    // att_vec, which no part of this step reads any more).
    calls.assign({{&w.dec_out0, x, dec_o0}});
    if (next) {
      calls.push_back({&w.att_q, x, query});
      calls.insert(calls.end(), dec_recurrent.begin(), dec_recurrent.end());
    }
    linears.run(calls.data(), calls.size());
    for (std::int64_t s = 0; s < active; ++s)
      rownorm::norm_leaky(isa, dec_o0.row(s), hid_dec, ln_out, nullptr, mine.o.row(s));
    linears.run({{&w.dec_out3, mine.o, in_mov}}, active_next,
                [&](std::int64_t s, int worker) { attend(i + 1, s, worker); });
  };

  const Rows codes = rows(out.codes);
  const torch::Tensor eps_in_order = torch::empty({batch, dz}, f32);  // the noise's rows, permuted
  const Rows eps_rows = rows(eps_in_order);
  if (p.snapshot) {
    for (const auto& h : h_pri) out.end.h_pri.push_back(torch::empty_like(h));
    for (const auto& h : h_dec) out.end.h_dec.push_back(torch::empty_like(h));
    out.end.mov_in = torch::empty({batch, lat}, f32);
  }
  for (std::int64_t i = 0; i < steps; ++i) {
    // The noise is drawn before the step's region: the NoiseFn may call torch or user code.
    const torch::Tensor eps = noise(i, {batch, dz}).to(torch::kFloat32).contiguous();
    if (eps.sizes() != torch::IntArrayRef{batch, dz}) fail("", "TextDecoder", "eps shape differs from mu");
    const std::int64_t active = running(i);
    if (permuted)
      for (std::int64_t s = 0; s < active; ++s) {
        const float* from = eps.data_ptr<float>() + order[static_cast<std::size_t>(s)] * dz;
        std::copy(from, from + dz, eps_rows.row(s));
      }
    step(i, permuted ? eps_rows : rows(eps));
    for (std::int64_t s = 0; s < active; ++s)
      std::copy(in_mov.row(s), in_mov.row(s) + lat, codes.row(order[static_cast<std::size_t>(s)]) + i * lat);
    // The state of each sample whose last step this was, for a later call to continue from.
    for (std::int64_t s = 0; p.snapshot && s < active; ++s) {
      if (left[s] != i + 1) continue;
      const std::int64_t to = order[static_cast<std::size_t>(s)];
      for (std::size_t l = 0; l < h_pri.size(); ++l) out.end.h_pri[l][to].copy_(h_pri[l][s]);
      for (std::size_t l = 0; l < h_dec.size(); ++l) out.end.h_dec[l][to].copy_(h_dec[l][s]);
      out.end.mov_in[to].copy_(out.codes[to][i]);
    }
  }
  if (permuted) {
    // mus and logvars back in the callers' order: sample order[s] is column s of each step.
    std::vector<std::int64_t> inverse(order.size());
    for (std::size_t s = 0; s < order.size(); ++s)
      inverse[static_cast<std::size_t>(order[s])] = static_cast<std::int64_t>(s);
    const torch::Tensor back = torch::from_blob(inverse.data(), {batch}, torch::kInt64);
    out.mus_pri = out.mus_pri.view({steps, batch, dz}).index_select(1, back).reshape({steps * batch, dz});
    out.logvars_pri = out.logvars_pri.view({steps, batch, dz}).index_select(1, back).reshape({steps * batch, dz});
  }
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
