#include "model/generator_runtime.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <functional>
#include <limits>
#include <numeric>

#include "model/batched_gemv.h"
#include "model/gru_gates.h"
#include "model/linear_rows.h"
#include "model/row_norm.h"
#include "model/safetensors.h"
#include "model/runtime/thread_pool.h"
#include "model/snippet_decoder.h"
#include "model/snippet_encoder.h"
#include "model/text_gru_encoder.h"
#include "skeleton/error.h"

namespace t2m::infer {

const char* precision_name(StepPrecision precision) {
  switch (precision) {
    case StepPrecision::kFp32: return "fp32";
    case StepPrecision::kFp16: return "fp16";
    case StepPrecision::kInt8: return "int8";
    case StepPrecision::kBf16: return "bf16";
  }
  return "fp32";
}

namespace {

// The step loop's buffers on cache lines, as torch's tensors were: the kernels' 64-byte loads of a
// row then never straddle two lines (rows of float32 inputs read from 16-byte aligned vectors made
// 4 motions in fp32 1.6 times as slow).
using Buffer = gemv::AlignedVector<float>;

// One linear layer of the step loop, packed at the step precision (float32 as it is, on cache lines).
using StepLinear = gemv::PackedWeights;

gemv::WeightType weight_type(StepPrecision precision) {
  switch (precision) {
    case StepPrecision::kFp16: return gemv::WeightType::kF16;
    case StepPrecision::kInt8: return gemv::WeightType::kI8;
    case StepPrecision::kBf16: return gemv::WeightType::kBF16;
    default: return gemv::WeightType::kF32;
  }
}

// The per-step layers of the prior (seq_pri) and the generator (seq_dec), and the attention query.
struct StepWeights {
  StepLinear att_q, pri_emb, pri_mu, pri_logvar, dec_emb, dec_out0, dec_out3;
  std::vector<StepLinear> pri_ih, pri_hh, dec_ih, dec_hh;  // per GRU layer
};

// A GRUCell's two halves as linear layers (rows r, z, n).
textenc::LinearParams gru_half(const params::TensorSource& s, const std::string& prefix, const char* half,
                               std::int64_t hidden, std::int64_t input) {
  return {s.at(prefix + ".weight_" + half, {3 * hidden, input}), s.at(prefix + ".bias_" + half, {3 * hidden}),
          3 * hidden, input};
}

// A LayerNorm's affine parameters (torch's default eps, the official one) with the LeakyReLU after
// it in the emb / output Sequentials (model/row_norm.h), kept by the runtime.
struct OwnedNorm {
  std::vector<float> gamma, beta;
  rownorm::Norm norm() const {
    rownorm::Norm n;
    n.gamma = gamma.data();
    n.beta = beta.data();
    n.eps = 1e-5;
    n.slope = static_cast<float>(nets::kLeakySlope);
    return n;
  }
};
OwnedNorm owned_norm(const params::TensorSource& s, const std::string& prefix, std::int64_t width) {
  const float* g = s.at(prefix + ".weight", {width});
  const float* b = s.at(prefix + ".bias", {width});
  return {std::vector<float>(g, g + width), std::vector<float>(b, b + width)};
}

// Rows of a (B, width) float32 matrix, row s at data + s * stride (each row contiguous).
struct Rows {
  float* data;
  std::int64_t stride;
  float* row(std::int64_t s) const { return data + s * stride; }
};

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
  // keys[r], values[r]: text r's (words_r, dim) float32; sample s attends over the words of text
  // text_of[s] (one text may serve every sample). The vectors must outlive the attention.
  WordAttention(const std::vector<std::vector<float>>& keys, const std::vector<std::vector<float>>& values,
                std::int64_t dim, std::vector<std::int64_t> text_of, int threads)
      : keys_(keys), values_(values), text_of_(std::move(text_of)), dim_(dim),
        scale_(1.0 / std::sqrt(static_cast<double>(dim_))), scratch_(static_cast<std::size_t>(threads)) {
    for (const auto& k : keys_) words_ = std::max(words_, static_cast<std::int64_t>(k.size()) / dim_);
  }

  std::int64_t words() const { return words_; }  // the most words of any text

  // att_vec (dim) and weights[t * weight_stride] (t below the text's words) for sample s of the
  // query (dim), on pool worker `worker` (its scratch).
  void run(std::int64_t s, const float* query, float* att_vec, float* weights, std::int64_t weight_stride,
           int worker) {
    const auto text = static_cast<std::size_t>(text_of_[static_cast<std::size_t>(s)]);
    const std::int64_t words = static_cast<std::int64_t>(keys_[text].size()) / dim_;
    const float* keys = keys_[text].data();
    const float* values = values_[text].data();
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

  const std::vector<std::vector<float>>& keys_;
  const std::vector<std::vector<float>>& values_;
  std::vector<std::int64_t> text_of_;
  std::int64_t words_ = 0, dim_;
  double scale_;
  std::vector<Scratch> scratch_;  // per worker of the pool
};

// The step loop's layers by their official names and shapes, in StepWeights' order: att_q, pri_emb,
// pri_mu, pri_logvar, dec_emb, dec_out0, dec_out3, then per GRU layer pri_ih, pri_hh, dec_ih, dec_hh.
std::vector<std::pair<std::string, textenc::LinearParams>> step_params(const nets::NetConfig& c,
                                                                       const params::TensorSource& s) {
  const std::int64_t hp = c.dim_pri_hidden, hd = c.dim_dec_hidden;
  std::vector<std::pair<std::string, textenc::LinearParams>> out;
  auto lin = [&](const std::string& name, std::int64_t rows, std::int64_t cols) {
    out.emplace_back(name, params::linear(s, name, rows, cols));
  };
  lin("att_layer.W_q", c.dim_att_vec, hd);
  lin("seq_pri.emb.0", hp, c.pri_input());
  lin("seq_pri.mu_net", c.dim_z, hp);
  lin("seq_pri.logvar_net", c.dim_z, hp);
  lin("seq_dec.emb.0", hd, c.dec_input());
  lin("seq_dec.output.0", hd, hd);
  lin("seq_dec.output.3", c.dim_movement_latent, hd);
  for (std::int64_t i = 0; i < c.n_layers; ++i) {
    const std::string p = "seq_pri.gru." + std::to_string(i), d = "seq_dec.gru." + std::to_string(i);
    out.emplace_back(p + ".weight_ih", gru_half(s, p, "ih", hp, hp));
    out.emplace_back(p + ".weight_hh", gru_half(s, p, "hh", hp, hp));
    out.emplace_back(d + ".weight_ih", gru_half(s, d, "ih", hd, hd));
    out.emplace_back(d + ".weight_hh", gru_half(s, d, "hh", hd, hd));
  }
  return out;
}

StepWeights step_weights(const nets::NetConfig& c, const params::TensorSource& s, StepPrecision precision) {
  std::vector<StepLinear> packed;
  for (const auto& [name, p] : step_params(c, s))
    packed.push_back(gemv::pack(p.weight, p.bias, p.out, p.in, weight_type(precision), s.source() + " " + name));
  StepWeights w;
  auto next = packed.begin();
  for (StepLinear* l : {&w.att_q, &w.pri_emb, &w.pri_mu, &w.pri_logvar, &w.dec_emb, &w.dec_out0, &w.dec_out3})
    *l = std::move(*next++);
  for (std::int64_t i = 0; i < c.n_layers; ++i)
    for (std::vector<StepLinear>* group : {&w.pri_ih, &w.pri_hh, &w.dec_ih, &w.dec_hh}) group->push_back(std::move(*next++));
  return w;
}

// Whether x is exactly a float16 value: a round trip through half (as torch's .to(kHalf)) returns it.
bool fits_half(float x) { return safetensors::half_to_float(safetensors::float_to_half(x)) == x; }

// The positional table (max_pe_len, hidden) of `prefix`.
std::vector<float> owned_table(const params::TensorSource& s, const std::string& name, std::int64_t rows,
                               std::int64_t cols) {
  const float* p = s.at(name, {rows, cols});
  return std::vector<float>(p, p + rows * cols);
}

}  // namespace

struct GeneratorRuntime::Impl {
  std::unique_ptr<textenc::Encoder> text_encoder;
  std::unique_ptr<snippet::Decoder> decoder;
  gemv::PackedWeights keys, values, init_pri, init_dec;  // the prologue's, float32
  std::vector<float> initial_code;
  StepWeights step;
  OwnedNorm ln_pri, ln_dec, ln_out;
  std::vector<float> pe_pri, pe_dec;  // (max_pe_len, hidden)
};

GeneratorRuntime::GeneratorRuntime(const nets::NetConfig& c, const params::TensorSource& s, StepPrecision precision)
    : impl_(std::make_unique<Impl>()), config_(c), precision_(precision) {
  config_.validate("network");
  Impl& m = *impl_;
  const std::string source = s.source();
  m.text_encoder = std::make_unique<textenc::Encoder>(
      params::text_front(s, "text_enc", c.dim_word, c.dim_pos_ohot, c.dim_text_hidden), source + " text_enc");
  snippet::DecoderParams dp =
      params::movement_decoder(s, "mov_dec", c.dim_movement_latent, c.dim_movement_dec_hidden, c.dim_pose);
  dp.slope = static_cast<float>(nets::kLeakySlope);
  m.decoder = std::make_unique<snippet::Decoder>(dp, source + " mov_dec");
  {
    snippet::EncoderParams ep =
        params::movement_encoder(s, "mov_enc", c.pose_enc_input(), c.dim_movement_enc_hidden, c.dim_movement_latent);
    ep.slope = static_cast<float>(nets::kLeakySlope);
    const snippet::Encoder enc(ep, source + " mov_enc");
    const std::int64_t frames = c.unit_length;
    const std::vector<float> zeros(static_cast<std::size_t>(frames * enc.input()), 0.0f);
    m.initial_code.resize(static_cast<std::size_t>(enc.latent()));
    enc.run(zeros.data(), frames, enc.input(), frames, 1, m.initial_code.data(), "mov_enc");
  }
  const std::int64_t text = c.text_size();
  auto packed = [&](const std::string& name, std::int64_t out, std::int64_t in, bool bias) {
    const float* w = s.at(name + ".weight", {out, in});
    const float* b = bias ? s.at(name + ".bias", {out}) : nullptr;
    return gemv::pack(w, b, out, in, gemv::WeightType::kF32, source + " " + name);
  };
  m.keys = packed("att_layer.W_k", c.dim_att_vec, text, false);  // W_k has no bias (official)
  m.values = packed("att_layer.W_v", c.dim_att_vec, text, true);
  m.init_pri = packed("seq_pri.z2init", c.dim_pri_hidden * c.n_layers, text, true);
  m.init_dec = packed("seq_dec.z2init", c.dim_dec_hidden * c.n_layers, text, true);
  m.step = step_weights(c, s, precision);
  m.ln_pri = owned_norm(s, "seq_pri.emb.1", c.dim_pri_hidden);
  m.ln_dec = owned_norm(s, "seq_dec.emb.1", c.dim_dec_hidden);
  m.ln_out = owned_norm(s, "seq_dec.output.1", c.dim_dec_hidden);
  m.pe_pri = owned_table(s, "seq_pri.positional_encoder.pe", c.max_pe_len, c.dim_pri_hidden);
  m.pe_dec = owned_table(s, "seq_dec.positional_encoder.pe", c.max_pe_len, c.dim_dec_hidden);
}

GeneratorRuntime::~GeneratorRuntime() = default;

bool GeneratorRuntime::step_weights_fit_half(const nets::NetConfig& config, const params::TensorSource& tensors) {
  for (const auto& [name, p] : step_params(config, tensors)) {
    for (std::int64_t k = 0; k < p.out * p.in; ++k)
      if (!fits_half(p.weight[k])) return false;
    for (std::int64_t k = 0; k < p.out; ++k)
      if (!fits_half(p.bias[k])) return false;
  }
  return true;
}

const std::vector<float>& GeneratorRuntime::initial_code() const { return impl_->initial_code; }
std::int64_t GeneratorRuntime::key_dim() const { return impl_->keys.rows; }
std::int64_t GeneratorRuntime::pose() const { return impl_->decoder->pose(); }

void GeneratorRuntime::encode_text(const float* words, const float* pos, std::int64_t length, float* word_hids,
                                   float* sentence) const {
  const textenc::Encoder& e = *impl_->text_encoder;
  if (length < 1) fail("", "text_enc", "a caption of at least one word");
  const std::int64_t h = e.hidden();
  std::vector<float> seq(static_cast<std::size_t>(length * 2 * h));
  e.run(words, pos, length, seq.data(), sentence, "text_enc");
  // The official quirk (TextEncoderBiGRU::forward): word t carries the backward state of word length-1-t.
  for (std::int64_t t = 0; t < length; ++t) {
    std::copy_n(seq.data() + t * 2 * h, h, word_hids + t * 2 * h);
    std::copy_n(seq.data() + (length - 1 - t) * 2 * h + h, h, word_hids + t * 2 * h + h);
  }
}

void GeneratorRuntime::project_keys(const float* word_hids, std::int64_t rows, float* keys, float* values) const {
  gemv::linear_rows(impl_->keys, word_hids, rows, keys);
  gemv::linear_rows(impl_->values, word_hids, rows, values);
}

std::vector<std::vector<float>> GeneratorRuntime::init_hidden(const float* sentence, std::int64_t rows,
                                                              bool pri) const {
  const gemv::PackedWeights& w = pri ? impl_->init_pri : impl_->init_dec;
  const std::int64_t hidden = pri ? config_.dim_pri_hidden : config_.dim_dec_hidden;
  std::vector<float> h(static_cast<std::size_t>(rows * w.rows));
  gemv::linear_rows(w, sentence, rows, h.data());
  std::vector<std::vector<float>> layers(static_cast<std::size_t>(config_.n_layers));
  for (std::int64_t l = 0; l < config_.n_layers; ++l) {
    auto& out = layers[static_cast<std::size_t>(l)];
    out.resize(static_cast<std::size_t>(rows * hidden));
    for (std::int64_t r = 0; r < rows; ++r)
      std::copy_n(h.data() + r * w.rows + l * hidden, hidden, out.data() + r * hidden);
  }
  return layers;
}

void GeneratorRuntime::decode_each(const float* codes, std::int64_t stride, const std::vector<std::int64_t>& lengths,
                                   const std::vector<float*>& out) const {
  const snippet::Decoder& dec = *impl_->decoder;
  const auto n = static_cast<std::int64_t>(lengths.size());
  if (out.size() != lengths.size()) fail("", "decode_each", "one output per sample");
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
    dec.prepare(w, codes + k * stride, lengths[i], out[i], "decode_each sample " + std::to_string(k));
  };
  runtime::ThreadPool& pool = runtime::pool();
  if (n >= pool.threads()) {
    pool.run(n, [&](std::int64_t k, int) {
      thread_local snippet::Decoder::Work mine;
      prepare(mine, k);
      dec.run(mine);
    });
    return;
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
}

StepsOutput GeneratorRuntime::run_steps(const StepsInput& p, const Noise& noise, std::int64_t steps) const {
  const Impl& m = *impl_;
  const nets::NetConfig& c = config_;
  const std::int64_t batch = p.batch;
  if (batch < 1 || static_cast<std::int64_t>(p.codes.size()) != batch ||
      static_cast<std::int64_t>(p.text_of.size()) != batch)
    fail("", "generate", "the steps need one code count and one text per sample");
  if (p.keys.empty() || p.keys.size() != p.values.size()) fail("", "generate", "the steps need each text's keys and values");
  for (std::int64_t t : p.text_of)
    if (t < 0 || t >= static_cast<std::int64_t>(p.keys.size())) fail("", "generate", "a sample names no text of the call");
  const std::int64_t lat = c.dim_movement_latent, att = c.dim_att_vec, dz = c.dim_z;
  const std::int64_t hid_pri = c.dim_pri_hidden, hid_dec = c.dim_dec_hidden;
  auto check_rows = [&](const std::vector<float>& v, std::int64_t width, const char* what) {
    if (static_cast<std::int64_t>(v.size()) != batch * width)
      fail("", "generate", std::string("the start's ") + what + " must have one row per sample");
  };
  if (static_cast<std::int64_t>(p.start.h_pri.size()) != c.n_layers ||
      static_cast<std::int64_t>(p.start.h_dec.size()) != c.n_layers)
    fail("", "generate", "the start state needs one hidden state per GRU layer");
  for (const auto& h : p.start.h_pri) check_rows(h, hid_pri, "prior state");
  for (const auto& h : p.start.h_dec) check_rows(h, hid_dec, "generator state");
  check_rows(p.start.mov_in, lat, "code");
  const std::int64_t most_codes = *std::max_element(p.codes.begin(), p.codes.end());
  if (steps < 0) steps = most_codes;
  if (steps < 1) fail("", "generate", "no step to run (m_lens below one unit)");
  if (most_codes >= c.max_pe_len)
    fail("", "PositionalEncoding", "position outside the table of " + std::to_string(c.max_pe_len) + " rows");

  const StepWeights& w = m.step;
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
  std::vector<std::int64_t> left_of(static_cast<std::size_t>(batch)), text_of(static_cast<std::size_t>(batch));
  for (std::size_t s = 0; s < order.size(); ++s) {
    left_of[s] = p.codes[static_cast<std::size_t>(order[s])];
    text_of[s] = p.text_of[static_cast<std::size_t>(order[s])];
  }
  auto in_order = [&](const std::vector<float>& v, std::int64_t width) {
    Buffer out(v.size());
    for (std::int64_t s = 0; s < batch; ++s)
      std::copy_n(v.data() + order[static_cast<std::size_t>(s)] * width, width, out.data() + s * width);
    return out;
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
  StepsOutput out;
  out.batch = batch;
  out.steps = steps;
  WordAttention attention(p.keys, p.values, att, text_of, threads);
  out.words = attention.words();
  std::vector<Buffer> h_pri, h_dec;  // updated in place by the steps
  for (const auto& h : p.start.h_pri) h_pri.push_back(in_order(h, hid_pri));
  for (const auto& h : p.start.h_dec) h_dec.push_back(in_order(h, hid_dec));
  const rownorm::Norm ln_pri = m.ln_pri.norm(), ln_dec = m.ln_dec.norm(), ln_out = m.ln_out.norm();

  // Buffers reused by every step. `in` = [mov_in | att_vec | z]: the prior reads its first two parts,
  // the generator all three (the official torch.cat inputs, without the copies).
  const std::int64_t in_width = lat + att + dz;
  Buffer in(static_cast<std::size_t>(batch * in_width));
  {
    const Buffer mov = in_order(p.start.mov_in, lat);
    for (std::int64_t s = 0; s < batch; ++s) std::copy_n(mov.data() + s * lat, lat, in.data() + s * in_width);
  }
  const Rows in_pri{in.data(), in_width}, in_dec = in_pri, in_mov = in_pri, in_att{in.data() + lat, in_width};
  const Rows in_z{in.data() + lat + att, in_width};
  std::deque<Buffer> storage;  // what the Rows below point into
  auto buffer = [&](const StepLinear& l) {
    storage.emplace_back(static_cast<std::size_t>(batch * l.rows));
    return Rows{storage.back().data(), l.rows};
  };
  const Rows query = buffer(w.att_q), pri_e = buffer(w.pri_emb), dec_e = buffer(w.dec_emb), dec_o0 = buffer(w.dec_out0);
  const Rows pri_gi = buffer(w.pri_ih[0]), dec_gi = buffer(w.dec_ih[0]);
  std::vector<Rows> pri_gh, dec_gh;
  for (std::int64_t l = 0; l < c.n_layers; ++l) {
    pri_gh.push_back(buffer(w.pri_hh[static_cast<std::size_t>(l)]));
    dec_gh.push_back(buffer(w.dec_hh[static_cast<std::size_t>(l)]));
  }
  // The layer norms' outputs, computed by the calling thread between the stages (a few microseconds).
  struct Normalised {
    Rows pri_x, dec_x, o;
  };
  const Normalised mine{buffer(w.pri_emb), buffer(w.dec_emb), buffer(w.dec_out0)};
  out.codes.assign(static_cast<std::size_t>(batch * steps * lat), 0.0f);
  out.att_weights.assign(static_cast<std::size_t>(batch * out.words * steps), 0.0f);  // a shorter text's rows stay 0
  out.mus.assign(static_cast<std::size_t>(steps * batch * dz), 0.0f);  // row i * batch + s: in the loop's order until the end
  out.logvars.assign(static_cast<std::size_t>(steps * batch * dz), 0.0f);

  std::vector<Rows> hs_pri, hs_dec;
  for (auto& h : h_pri) hs_pri.push_back(Rows{h.data(), hid_pri});
  for (auto& h : h_dec) hs_dec.push_back(Rows{h.data(), hid_dec});
  // The recurrent halves of the GRUs (W_hh h) read only the states a step starts from: the prior's
  // run beside its mu and logvar of the step before, the generator's beside its output layer (with
  // the attention query, which reads the same state).
  std::vector<LinearCall> pri_recurrent, dec_recurrent;
  for (std::int64_t l = 0; l < c.n_layers; ++l) {
    pri_recurrent.push_back({&w.pri_hh[static_cast<std::size_t>(l)], hs_pri[static_cast<std::size_t>(l)],
                             pri_gh[static_cast<std::size_t>(l)]});
    dec_recurrent.push_back({&w.dec_hh[static_cast<std::size_t>(l)], hs_dec[static_cast<std::size_t>(l)],
                             dec_gh[static_cast<std::size_t>(l)]});
  }

  // Per sample: the positional row of step i, tta = m_len / unit_length - i held at 0 past the end.
  const std::int64_t* left = left_of.data();
  const Rows pe_pri_rows{const_cast<float*>(m.pe_pri.data()), hid_pri};
  const Rows pe_dec_rows{const_cast<float*>(m.pe_dec.data()), hid_dec};
  auto tta = [&](std::int64_t s, std::int64_t i) { return std::max<std::int64_t>(left[s] - i, 0); };
  const Rows weights{out.att_weights.data(), out.words * steps};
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
  const Rows mus_rows{out.mus.data(), dz}, logvar_rows{out.logvars.data(), dz};
  auto step = [&](std::int64_t i, Rows eps) {
    const bool next = i + 1 < steps;
    const std::int64_t active = running(i), active_next = next ? running(i + 1) : 0;
    linears.set_batch(active);
    // Prior: every layer reads the same x (official).
    linears.run({{&w.pri_emb, in_pri, pri_e}});
    for (std::int64_t s = 0; s < active; ++s)
      rownorm::norm_leaky(isa, pri_e.row(s), hid_pri, ln_pri, pe_pri_rows.row(tta(s, i)), mine.pri_x.row(s));
    for (std::int64_t l = 0; l < c.n_layers; ++l) {
      const Rows gh = pri_gh[static_cast<std::size_t>(l)], h = hs_pri[static_cast<std::size_t>(l)];
      linears.run_aligned({{&w.pri_ih[static_cast<std::size_t>(l)], mine.pri_x, pri_gi}}, hid_pri,
                          [&](std::int64_t a, std::int64_t b) {
                            for (std::int64_t s = 0; s < active; ++s)
                              gru::update(isa, pri_gi.row(s), gh.row(s), hid_pri, a, b, h.row(s), h.row(s));
                          });
    }
    // mu and logvar straight into this step's rows of the stacked outputs, then z; beside them the
    // next step's W_hh h of the prior.
    const Rows mu{mus_rows.row(i * batch), dz}, logvar{logvar_rows.row(i * batch), dz};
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
    for (std::int64_t l = 0; l < c.n_layers; ++l) {
      const Rows gh = dec_gh[static_cast<std::size_t>(l)], h = hs_dec[static_cast<std::size_t>(l)];
      linears.run_aligned({{&w.dec_ih[static_cast<std::size_t>(l)], x, dec_gi}}, hid_dec,
                          [&](std::int64_t a, std::int64_t b) {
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

  const Rows codes{out.codes.data(), steps * lat};
  Buffer eps(static_cast<std::size_t>(batch * dz)), eps_in_order(static_cast<std::size_t>(batch * dz));
  if (p.snapshot) {
    for (const auto& h : h_pri) out.end.h_pri.emplace_back(h.size(), 0.0f);
    for (const auto& h : h_dec) out.end.h_dec.emplace_back(h.size(), 0.0f);
    out.end.mov_in.assign(static_cast<std::size_t>(batch * lat), 0.0f);
  }
  for (std::int64_t i = 0; i < steps; ++i) {
    // The noise is drawn before the step's stages: it may call user code.
    noise(i, eps.data());
    const std::int64_t active = running(i);
    for (std::int64_t s = 0; s < active; ++s)
      std::copy_n(eps.data() + order[static_cast<std::size_t>(s)] * dz, dz, eps_in_order.data() + s * dz);
    step(i, Rows{eps_in_order.data(), dz});
    for (std::int64_t s = 0; s < active; ++s)
      std::copy(in_mov.row(s), in_mov.row(s) + lat, codes.row(order[static_cast<std::size_t>(s)]) + i * lat);
    // The state of each sample whose last step this was, for a later call to continue from.
    for (std::int64_t s = 0; p.snapshot && s < active; ++s) {
      if (left[s] != i + 1) continue;
      const std::int64_t to = order[static_cast<std::size_t>(s)];
      for (std::size_t l = 0; l < h_pri.size(); ++l)
        std::copy_n(h_pri[l].data() + s * hid_pri, hid_pri, out.end.h_pri[l].data() + to * hid_pri);
      for (std::size_t l = 0; l < h_dec.size(); ++l)
        std::copy_n(h_dec[l].data() + s * hid_dec, hid_dec, out.end.h_dec[l].data() + to * hid_dec);
      std::copy_n(codes.row(to) + i * lat, lat, out.end.mov_in.data() + to * lat);
    }
  }
  // mus and logvars back in the callers' order: sample order[s] is column s of each step.
  bool permuted = false;
  for (std::int64_t s = 0; s < batch; ++s) permuted |= order[static_cast<std::size_t>(s)] != s;
  if (permuted) {
    for (std::vector<float>* v : {&out.mus, &out.logvars}) {
      std::vector<float> back(v->size());
      for (std::int64_t i = 0; i < steps; ++i)
        for (std::int64_t s = 0; s < batch; ++s)
          std::copy_n(v->data() + (i * batch + s) * dz, dz, back.data() + (i * batch + order[static_cast<std::size_t>(s)]) * dz);
      *v = std::move(back);
    }
  }
  return out;
}

}  // namespace t2m::infer

namespace t2m::infer {

StepsOutput GeneratorRuntime::generate(const Conditions& c, const Noise& noise, std::int64_t steps) const {
  const auto batch = static_cast<std::int64_t>(c.codes.size());
  const auto texts = static_cast<std::int64_t>(c.texts.size());
  if (batch < 1 || c.text_of.size() != c.codes.size())
    fail("", "generate", "conditions need one text and one code count per sample");
  for (std::size_t s = 0; s < c.codes.size(); ++s) {
    if (c.codes[s] < 1) fail("", "generate", "sample " + std::to_string(s) + " has no code to make");
    if (c.text_of[s] < 0 || c.text_of[s] >= texts)
      fail("", "generate", "sample " + std::to_string(s) + " names no text of the call");
  }
  StepsInput in;
  in.batch = batch;
  in.codes = c.codes;
  in.text_of = c.text_of;
  in.snapshot = true;
  in.drop_finished = true;
  const std::int64_t h2 = config_.text_size(), kd = key_dim();
  std::vector<std::vector<std::vector<float>>> init_pri, init_dec;  // per text, per layer (1, hidden)
  for (const TextRows& t : c.texts) {
    if (t.length < 1 || t.words == nullptr || t.pos == nullptr) fail("", "text_enc", "a caption of at least one word");
    std::vector<float> word_hids(static_cast<std::size_t>(t.length * h2)), sentence(static_cast<std::size_t>(h2));
    encode_text(t.words, t.pos, t.length, word_hids.data(), sentence.data());
    std::vector<float> keys(static_cast<std::size_t>(t.length * kd)), values(keys.size());
    project_keys(word_hids.data(), t.length, keys.data(), values.data());
    in.keys.push_back(std::move(keys));
    in.values.push_back(std::move(values));
    if (!c.start || c.start_code_only) {
      init_pri.push_back(init_hidden(sentence.data(), 1, true));
      init_dec.push_back(init_hidden(sentence.data(), 1, false));
    }
  }
  auto gather = [&](const std::vector<std::vector<std::vector<float>>>& per_text) {
    std::vector<std::vector<float>> layers(static_cast<std::size_t>(config_.n_layers));
    for (std::size_t l = 0; l < layers.size(); ++l)
      for (std::int64_t t : c.text_of) {
        const auto& row = per_text[static_cast<std::size_t>(t)][l];
        layers[l].insert(layers[l].end(), row.begin(), row.end());
      }
    return layers;
  };
  if (c.start) {
    in.start.mov_in = c.start->mov_in;
    if (c.start_code_only) {
      in.start.h_pri = gather(init_pri);
      in.start.h_dec = gather(init_dec);
    } else {
      in.start.h_pri = c.start->h_pri;
      in.start.h_dec = c.start->h_dec;
    }
  } else {
    in.start.h_pri = gather(init_pri);
    in.start.h_dec = gather(init_dec);
    for (std::int64_t s = 0; s < batch; ++s)
      in.start.mov_in.insert(in.start.mov_in.end(), impl_->initial_code.begin(), impl_->initial_code.end());
  }
  return run_steps(in, noise, steps);
}

}  // namespace t2m::infer
