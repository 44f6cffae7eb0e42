#include "model/trainer.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "model/bundle.h"
#include "model/safetensors_torch.h"
#include "model/t2m_nets.h"
#include "model/train_data.h"
#include "model/train_losses.h"
#include "model/text/word_vectors.h"
#include "skeleton/atomic_file.h"
#include "skeleton/error.h"
#include "skeleton/npy.h"
#include "skeleton/progress.h"

namespace t2m::train {
namespace fs = std::filesystem;
using json = nlohmann::json;
using nets::TensorMap;

// ---- losses -------------------------------------------------------------------------------

torch::Tensor kl_criterion(const torch::Tensor& mu1, const torch::Tensor& logvar1, const torch::Tensor& mu2,
                           const torch::Tensor& logvar2, double divisor) {
  const torch::Tensor sigma1 = logvar1.mul(0.5).exp();
  const torch::Tensor sigma2 = logvar2.mul(0.5).exp();
  const torch::Tensor kld =
      torch::log(sigma2 / sigma1) + (logvar1.exp() + (mu1 - mu2).pow(2)) / (2 * logvar2.exp()) - 0.5;
  return kld.sum() / divisor;
}

torch::Tensor contrastive_loss(const torch::Tensor& a, const torch::Tensor& b, double label, double margin) {
  namespace F = torch::nn::functional;
  const torch::Tensor d = F::pairwise_distance(a, b, F::PairwiseDistanceFuncOptions().p(2).eps(1e-6));
  return ((1.0 - label) * d.pow(2) + label * torch::clamp_min(margin - d, 0.0).pow(2)).mean();
}

torch::Tensor autoencoder_loss(const torch::Tensor& recon, const torch::Tensor& motion, const torch::Tensor& codes,
                               double lambda_sparsity, double lambda_smooth) {
  const auto t = codes.size(1);
  const torch::Tensor rec = torch::l1_loss(recon, motion);
  const torch::Tensor sparsity = codes.abs().mean();
  const torch::Tensor smooth = torch::l1_loss(codes.narrow(1, 1, t - 1), codes.narrow(1, 0, t - 1));
  return rec + lambda_sparsity * sparsity + lambda_smooth * smooth;
}

// ---- names --------------------------------------------------------------------------------

const char* stage_name(Stage stage) {
  switch (stage) {
    case Stage::Autoencoder: return "autoencoder";
    case Stage::Length: return "length";
    case Stage::Generator: return "generator";
    case Stage::Evaluator: return "evaluator";
  }
  return "?";
}

std::optional<Stage> parse_stage(const std::string& name) {
  for (Stage s : all_stages())
    if (name == stage_name(s)) return s;
  return std::nullopt;
}

const std::vector<Stage>& all_stages() {
  static const std::vector<Stage> stages{Stage::Autoencoder, Stage::Length, Stage::Generator, Stage::Evaluator};
  return stages;
}

namespace {

constexpr std::uint64_t kValStream = 0x76616c;   // "val": validation batches
constexpr std::uint64_t kInitStream = 0x696e6974;  // "init": network initialisation
constexpr std::uint64_t kRngStream = 0x726e67;    // "rng": the stage's torch generator
constexpr const char* kCheckpointFormat = "t2m-train-checkpoint";

// ---- tensors of a batch -------------------------------------------------------------------

torch::Tensor wrap(const std::vector<float>& v, std::vector<std::int64_t> shape) {
  return torch::from_blob(const_cast<float*>(v.data()), shape, torch::kFloat32).clone();
}
torch::Tensor wrap(const std::vector<std::int64_t>& v) {
  return torch::from_blob(const_cast<std::int64_t*>(v.data()), {static_cast<std::int64_t>(v.size())}, torch::kInt64)
      .clone();
}

struct Tensors {
  torch::Tensor word, pos, cap_lens, motion, m_lens;
};

Tensors tensors_of(const Batch& b) {
  Tensors t;
  if (!b.word_emb.empty()) {
    t.word = wrap(b.word_emb, {b.size, b.text_length, b.word_dim});
    t.pos = wrap(b.pos_ohot, {b.size, b.text_length, static_cast<std::int64_t>(text::kPosCategories)});
    t.cap_lens = wrap(b.cap_lens);
  }
  if (b.frames > 0) t.motion = wrap(b.motion, {b.size, b.frames, b.dim});
  t.m_lens = wrap(b.m_lens);
  return t;
}

// ---- optimisers ---------------------------------------------------------------------------

// One trained network with its own Adam (the official code has one optimiser per network).
struct Trained {
  std::string name;  // checkpoint prefix, e.g. "text_enc"
  torch::nn::Module* module = nullptr;
  std::unique_ptr<torch::optim::Adam> adam;
};

Trained make_trained(const std::string& name, torch::nn::Module& module, double lr) {
  Trained t;
  t.name = name;
  t.module = &module;
  std::vector<torch::Tensor> params;
  for (const auto& p : module.parameters())
    if (p.requires_grad()) params.push_back(p);
  t.adam = std::make_unique<torch::optim::Adam>(params, torch::optim::AdamOptions(lr));
  return t;
}

std::string state_key(const torch::Tensor& p) { return c10::guts::to_string(p.unsafeGetTensorImpl()); }

void save_adam(const Trained& t, TensorMap& out) {
  auto& state = t.adam->state();
  for (const auto& p : t.module->named_parameters()) {
    const auto it = state.find(state_key(p.value()));
    if (it == state.end()) continue;
    const auto& s = static_cast<const torch::optim::AdamParamState&>(*it->second);
    const std::string base = "optim." + t.name + "." + p.key();
    out[base + ".exp_avg"] = s.exp_avg().detach().clone();
    out[base + ".exp_avg_sq"] = s.exp_avg_sq().detach().clone();
    out[base + ".step"] = torch::tensor({s.step()}, torch::kInt64);
  }
}

void load_adam(Trained& t, const TensorMap& in, const std::string& source) {
  auto& state = t.adam->state();
  for (const auto& p : t.module->named_parameters()) {
    if (!p.value().requires_grad()) continue;
    const std::string base = "optim." + t.name + "." + p.key();
    const auto avg = in.find(base + ".exp_avg"), sq = in.find(base + ".exp_avg_sq"), step = in.find(base + ".step");
    if (avg == in.end() && sq == in.end() && step == in.end()) continue;  // never stepped
    if (avg == in.end() || sq == in.end() || step == in.end() || avg->second.sizes() != p.value().sizes() ||
        sq->second.sizes() != p.value().sizes())
      fail(source, base, "incomplete or mis-shaped optimiser state");
    auto s = std::make_unique<torch::optim::AdamParamState>();
    s->step(step->second.item<std::int64_t>());
    s->exp_avg(avg->second.clone());
    s->exp_avg_sq(sq->second.clone());
    state[state_key(p.value())] = std::move(s);
  }
}

void zero_grad(std::vector<Trained>& nets) {
  for (Trained& t : nets) t.adam->zero_grad();
}

void clip_and_step(std::vector<Trained>& nets, double clip) {
  if (clip > 0)
    for (Trained& t : nets) torch::nn::utils::clip_grad_norm_(t.module->parameters(), clip);
  for (Trained& t : nets) t.adam->step();
}

// ---- RNG states ---------------------------------------------------------------------------

torch::Tensor rng_state(at::Generator& g) {
  std::lock_guard<std::mutex> lock(g.mutex());
  return g.get_state().clone();
}
void set_rng_state(at::Generator& g, const torch::Tensor& state) {
  std::lock_guard<std::mutex> lock(g.mutex());
  g.set_state(state);
}

// ---- checkpoints --------------------------------------------------------------------------

// The counters of a stage between steps.
struct Progress {
  int epoch = 0;            // epoch being run (generator: global sub-epoch counter)
  int batch = 0;            // next batch within it
  std::int64_t step = 0;    // optimiser steps so far
  double loss_sum = 0;      // train losses of the current epoch so far
  int loss_count = 0;
  double best_val = std::numeric_limits<double>::infinity();
  bool finished = false;
  double seconds = 0;
  std::vector<EpochRecord> epochs;
  // Generator curriculum.
  int schedule_len = 0;
  int sub_epoch = 0;
  int stop_count = 0;
  double min_val = std::numeric_limits<double>::infinity();
  bool bucketed = false;  // the curriculum is over; sub_epoch counts the bucketed epochs
};

json progress_to_json(const Progress& p) {
  json e = json::array();
  for (const EpochRecord& r : p.epochs)
    e.push_back({{"epoch", r.epoch}, {"schedule_len", r.schedule_len}, {"train_loss", r.train_loss},
                 {"val_loss", r.val_loss}});
  auto finite_or_null = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  return {{"epoch", p.epoch},       {"batch", p.batch},
          {"step", p.step},         {"loss_sum", p.loss_sum},
          {"loss_count", p.loss_count}, {"best_val", finite_or_null(p.best_val)},
          {"finished", p.finished}, {"seconds", p.seconds},
          {"epochs", e},            {"schedule_len", p.schedule_len},
          {"sub_epoch", p.sub_epoch}, {"stop_count", p.stop_count},
          {"min_val", finite_or_null(p.min_val)}, {"bucketed", p.bucketed}};
}

Progress progress_from_json(const json& j) {
  Progress p;
  auto num_or_inf = [](const json& v) {
    return v.is_null() ? std::numeric_limits<double>::infinity() : v.get<double>();
  };
  p.epoch = j.at("epoch").get<int>();
  p.batch = j.at("batch").get<int>();
  p.step = j.at("step").get<std::int64_t>();
  p.loss_sum = j.at("loss_sum").get<double>();
  p.loss_count = j.at("loss_count").get<int>();
  p.best_val = num_or_inf(j.at("best_val"));
  p.finished = j.at("finished").get<bool>();
  p.seconds = j.at("seconds").get<double>();
  for (const json& r : j.at("epochs"))
    p.epochs.push_back({r.at("epoch").get<int>(), r.at("schedule_len").get<int>(), r.at("train_loss").get<double>(),
                        r.at("val_loss").get<double>()});
  p.schedule_len = j.at("schedule_len").get<int>();
  p.sub_epoch = j.at("sub_epoch").get<int>();
  p.stop_count = j.at("stop_count").get<int>();
  p.min_val = num_or_inf(j.at("min_val"));
  p.bucketed = j.value("bucketed", false);  // absent in checkpoints from before the bucketed epochs
  return p;
}

struct Checkpoint {
  Progress progress;
  TensorMap tensors;
  nets::NetConfig network;
};

fs::path stage_dir(const TrainOptions& o, Stage s) { return o.out / stage_name(s); }

// Writes <dir>/<tag>.<step>.safetensors, then <dir>/<tag>.json pointing at it (the commit point), then
// removes the older weights files of that tag.
void write_checkpoint(const fs::path& dir, const std::string& tag, Stage stage, const Progress& progress,
                      const TensorMap& tensors, const TrainConfig& config) {
  fs::create_directories(dir);
  char name[64];
  std::snprintf(name, sizeof name, "%s.%09lld.safetensors", tag.c_str(), static_cast<long long>(progress.step));
  const fs::path weights = dir / name;
  safetensors::save_tensors(weights, tensors,
                            {{"format", kCheckpointFormat}, {"stage", stage_name(stage)}});
  json j = {{"format", kCheckpointFormat},
            {"version", 1},
            {"stage", stage_name(stage)},
            {"weights", std::string(name)},
            {"bytes", static_cast<std::uint64_t>(fs::file_size(weights))},
            {"sha256", bundle::sha256_file(weights)},
            {"progress", progress_to_json(progress)},
            {"network", config.network.to_json()},
            {"config", json::parse(config_to_json(config))}};
  write_file_atomic(dir / (tag + ".json"), j.dump(2) + "\n");
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string f = entry.path().filename().string();
    if (f != name && f.rfind(tag + ".", 0) == 0 && entry.path().extension() == ".safetensors") {
      std::error_code ec;
      fs::remove(entry.path(), ec);
    }
  }
}

bool checkpoint_exists(const fs::path& dir, const std::string& tag) { return fs::exists(dir / (tag + ".json")); }

Checkpoint read_checkpoint(const fs::path& dir, const std::string& tag, Stage stage) {
  const fs::path sidecar = dir / (tag + ".json");
  std::ifstream in(sidecar);
  if (!in) fail(sidecar.string(), "", "no checkpoint (cannot open)");
  std::stringstream ss;
  ss << in.rdbuf();
  json j;
  try {
    j = json::parse(ss.str());
  } catch (const json::exception& e) {
    fail(sidecar.string(), "", std::string("corrupt checkpoint sidecar (not valid JSON): ") + e.what());
  }
  Checkpoint c;
  fs::path weights;
  std::string sha;
  std::uint64_t bytes = 0;
  try {
    if (j.at("format") != kCheckpointFormat) fail(sidecar.string(), "format", "not a t2m training checkpoint");
    if (j.at("stage") != stage_name(stage))
      fail(sidecar.string(), "stage", "is " + j.at("stage").dump() + ", expected \"" + stage_name(stage) + "\"");
    weights = dir / j.at("weights").get<std::string>();
    sha = j.at("sha256").get<std::string>();
    bytes = j.at("bytes").get<std::uint64_t>();
    c.progress = progress_from_json(j.at("progress"));
    c.network = nets::NetConfig::from_json(j.at("network"), sidecar.string() + ": network");
  } catch (const json::exception& e) {
    fail(sidecar.string(), "", std::string("corrupt checkpoint sidecar: ") + e.what());
  }
  if (!fs::exists(weights)) fail(weights.string(), "", "checkpoint weights missing (named by " + sidecar.string() + ")");
  if (fs::file_size(weights) != bytes)
    fail(weights.string(), "", "corrupt or truncated checkpoint: " + std::to_string(fs::file_size(weights)) +
                                   " bytes, the sidecar says " + std::to_string(bytes) + "; refusing to resume from it");
  if (bundle::sha256_file(weights) != sha)
    fail(weights.string(), "", "corrupt checkpoint: SHA-256 differs from " + sidecar.string() + "; refusing to use it");
  for (auto& [k, v] : safetensors::load_tensors(weights)) c.tensors.emplace(k, v);
  return c;
}

// The entries of `tensors` under "<from>" renamed to "<to>".
TensorMap with_prefix(const TensorMap& tensors, const std::string& from, const std::string& to = "") {
  TensorMap out;
  for (const auto& [k, v] : tensors)
    if (k.rfind(from, 0) == 0) out.emplace(to + k.substr(from.size()), v);
  return out;
}

void put_state(TensorMap& out, const torch::nn::Module& module, const std::string& prefix) {
  for (auto& [k, v] : nets::state_of(module, prefix)) out["model." + k] = v.detach().clone();
}

void load_module(torch::nn::Module& module, const std::string& prefix, const TensorMap& model, const std::string& source) {
  torch::NoGradGuard no_grad;
  nets::load_state(nets::state_entries(module, prefix), with_prefix(model, prefix, prefix), source);
}

// ---- shared context -----------------------------------------------------------------------

struct Context {
  TrainOptions options;
  TrainConfig config;
  Stats meta;
  std::unique_ptr<text::WordVectors> vectors;
  std::unique_ptr<text::WordVectorizer> vectorizer;
  DataSplit train, val;
  at::Generator rng;  // the stage's own torch generator (noise, teacher forcing, shifts)
};

text::WordVectors load_vectors(const TrainOptions& o) {
  if (o.vectors.empty())
    fail("--vectors", "", "no word vectors given (a GloVe text file, e.g. from tools/train_word_vectors.sh, or a "
                          ".npy matrix with --words)");
  if (!fs::exists(o.vectors)) fail(o.vectors.string(), "", "no such word vector file");
  if (o.vectors.extension() == ".npy") {
    if (o.words.empty()) fail(o.vectors.string(), "", "a .npy matrix needs its word list (--words words.txt)");
    return text::read_vocab_npy(o.words, o.vectors);
  }
  return text::read_glove_text(o.vectors);
}

void write_meta(const fs::path& out, const Stats& meta) {
  fs::create_directories(out / "meta");
  const std::vector<std::size_t> shape{meta.mean.size()};
  write_npy(out / "meta" / "mean.npy", meta.mean.data(), shape);
  write_npy(out / "meta" / "std.npy", meta.std.data(), shape);
}

std::unique_ptr<Context> make_context(Stage stage, const TrainOptions& o) {
  auto c = std::make_unique<Context>();
  c->options = o;
  c->config = o.config;
  c->config.validate("config");
  const TrainConfig& cfg = c->config;
  const int dim = static_cast<int>(cfg.network.dim_pose);
  if (cfg.network.unit_length != kUnitLength) fail("config", "network.unit_length", "training supports 4 only");
  if (!fs::is_directory(o.data)) fail(o.data.string(), "", "no such dataset folder");
  c->meta = feature_scaled(read_dataset_stats(o.data, dim), cfg.feat_bias, cfg.feat_bias_applications);
  if (stage != Stage::Autoencoder) {
    c->vectors = std::make_unique<text::WordVectors>(load_vectors(o));
    if (static_cast<std::int64_t>(c->vectors->dim) != cfg.network.dim_word)
      fail(o.vectors.string(), "dim", "word vectors have " + std::to_string(c->vectors->dim) +
                                          " values, the network expects " + std::to_string(cfg.network.dim_word));
    c->vectorizer = std::make_unique<text::WordVectorizer>(*c->vectors);
  }
  DataOptions d;
  d.dim_pose = dim;
  d.min_length = cfg.min_length;
  d.seed = cfg.seed;
  const bool texts = stage != Stage::Autoencoder;
  c->train = load_split(o.data, "train", c->meta, d, texts);
  c->val = load_split(o.data, "val", c->meta, d, texts);
  fs::create_directories(o.out);
  write_meta(o.out, c->meta);
  c->rng = at::make_generator<at::CPUGeneratorImpl>(mix_seed(cfg.seed, kRngStream, static_cast<std::uint64_t>(stage)));
  return c;
}

std::uint64_t batch_seed(const TrainConfig& cfg, Stage stage, std::uint64_t stream, int epoch, int batch) {
  return mix_seed(cfg.seed, (static_cast<std::uint64_t>(stage) << 32) | stream, static_cast<std::uint64_t>(epoch),
                  static_cast<std::uint64_t>(batch));
}

// ---- the stages ---------------------------------------------------------------------------

// What differs between stages; the loop, checkpoints, progress and resume are shared.
class Runner {
 public:
  explicit Runner(Context& c, Stage s) : ctx(c), stage(s) {}
  virtual ~Runner() = default;
  // Batches of training epoch `epoch` (0: the stage is over, e.g. the curriculum ran out of clips).
  virtual int batches(const Progress& p) = 0;
  // Thread-safe, torch-free: batch b of epoch `epoch`.
  virtual std::function<Batch(int)> maker(const Progress& p) = 0;
  virtual double step(const Batch& b) = 0;
  virtual double validate(const Progress& p) = 0;
  virtual void save(TensorMap& out) = 0;
  virtual void load(const TensorMap& in, const std::string& source) = 0;
  // After validation: updates p (epoch, best, curriculum, finished). Returns true for a new best.
  virtual bool end_epoch(Progress& p, double val) {
    ++p.epoch;
    p.batch = 0;
    const bool best = val < p.best_val;
    if (best) p.best_val = val;
    if (p.epoch >= stage_config().epochs) p.finished = true;
    return best;
  }
  virtual void start(Progress&) {}
  // No full batch of training data for epoch p.epoch (the caller has checked it is not the first).
  virtual void out_of_data(Progress& p) { p.finished = true; }
  virtual std::string status(const Progress& p) const {
    return "epoch " + std::to_string(p.epoch + 1) + "/" + std::to_string(stage_config().epochs);
  }
  const StageConfig& stage_config() const {
    switch (stage) {
      case Stage::Autoencoder: return ctx.config.autoencoder;
      case Stage::Length: return ctx.config.length;
      case Stage::Generator: return ctx.config.generator;
      case Stage::Evaluator: return ctx.config.evaluator;
    }
    return ctx.config.autoencoder;
  }
  int capped(std::size_t n, int cap) const {
    return cap > 0 ? std::min<int>(static_cast<int>(n), cap) : static_cast<int>(n);
  }

  // Mean loss over the validation batches made by `make` (count of them).
  template <typename Fn>
  double mean_over(int count, const std::function<Batch(int)>& make, Fn loss) {
    if (count == 0) return std::numeric_limits<double>::quiet_NaN();
    double sum = 0;
    BatchQueue q(0, count, make);
    while (auto b = q.next()) sum += loss(*b);
    return sum / count;
  }

  Context& ctx;
  Stage stage;
  std::vector<Trained> trained;
};

void save_trained(const std::vector<Trained>& trained, TensorMap& out) {
  for (const Trained& t : trained) save_adam(t, out);
}
void load_trained(std::vector<Trained>& trained, const TensorMap& in, const std::string& source) {
  for (Trained& t : trained) load_adam(t, in, source);
}

// Loads the autoencoder's latest encoder (and decoder) into the given modules.
void load_autoencoder(const TrainOptions& o, torch::nn::Module* encoder, torch::nn::Module* decoder,
                      const nets::NetConfig& network) {
  const fs::path dir = stage_dir(o, Stage::Autoencoder);
  if (!checkpoint_exists(dir, "latest"))
    fail(dir.string(), "", "no autoencoder checkpoint: run `t2m train autoencoder` first");
  Checkpoint ae = read_checkpoint(dir, "latest", Stage::Autoencoder);
  if (ae.network != network) fail(dir.string(), "network", "the autoencoder was trained with other network sizes");
  const std::string source = (dir / "latest.json").string();
  torch::NoGradGuard no_grad;
  if (encoder)
    nets::load_state(nets::state_entries(*encoder), with_prefix(ae.tensors, "model.movement_enc."), source);
  if (decoder)
    nets::load_state(nets::state_entries(*decoder), with_prefix(ae.tensors, "model.movement_dec."), source);
}

class AutoencoderRunner : public Runner {
 public:
  AutoencoderRunner(Context& c)
      : Runner(c, Stage::Autoencoder),
        enc(c.config.network.pose_enc_input(), c.config.network.dim_movement_enc_hidden,
            c.config.network.dim_movement_latent),
        dec(c.config.network.dim_movement_latent, c.config.network.dim_movement_dec_hidden, c.config.network.dim_pose),
        train_windows(c.train, c.config.window),
        val_windows(c.val, c.config.window) {
    if (train_windows.size() < c.config.autoencoder.batch_size)
      fail(c.options.data.string(), "train", "fewer autoencoder windows than one batch");
    at::Generator g = at::make_generator<at::CPUGeneratorImpl>(mix_seed(c.config.seed, kInitStream, 0));
    nets::init_official(*enc, g);
    nets::init_official(*dec, g);
    trained.push_back(make_trained("movement_enc", *enc, c.config.autoencoder.lr));
    trained.push_back(make_trained("movement_dec", *dec, c.config.autoencoder.lr));
  }
  int batches(const Progress&) override {
    const int n = static_cast<int>(train_windows.size() / stage_config().batch_size);
    return capped(static_cast<std::size_t>(n), stage_config().max_batches);
  }
  std::function<Batch(int)> maker(const Progress& p) override {
    auto plan = std::make_shared<std::vector<std::vector<std::int64_t>>>(
        epoch_batches(train_windows.size(), stage_config().batch_size, batch_seed(ctx.config, stage, 0, p.epoch, -1)));
    return [this, plan](int b) { return window_batch(ctx.train, train_windows, (*plan)[b]); };
  }
  torch::Tensor loss(const Batch& b) {
    const Tensors t = tensors_of(b);
    const auto dim = t.motion.size(-1);
    const torch::Tensor codes = enc(t.motion.narrow(-1, 0, dim - 4));
    return autoencoder_loss(dec(codes), t.motion, codes, ctx.config.lambda_sparsity, ctx.config.lambda_smooth);
  }
  double step(const Batch& b) override {
    enc->train();
    dec->train();
    zero_grad(trained);
    torch::Tensor l = loss(b);
    l.backward();
    clip_and_step(trained, stage_config().grad_clip);
    return l.item<double>();
  }
  double validate(const Progress& p) override {
    enc->eval();
    dec->eval();
    torch::NoGradGuard no_grad;
    auto plan = std::make_shared<std::vector<std::vector<std::int64_t>>>(epoch_batches(
        val_windows.size(), stage_config().batch_size, batch_seed(ctx.config, stage, kValStream, p.epoch, -1), false));
    const int count = capped(plan->size(), stage_config().val_batches);
    return mean_over(count, [this, plan](int b) { return window_batch(ctx.val, val_windows, (*plan)[b]); },
                     [this](const Batch& b) { return loss(b).item<double>(); });
  }
  void save(TensorMap& out) override {
    put_state(out, *enc, "movement_enc.");
    put_state(out, *dec, "movement_dec.");
    save_trained(trained, out);
  }
  void load(const TensorMap& in, const std::string& source) override {
    load_module(*enc, "movement_enc.", with_prefix(in, "model."), source);
    load_module(*dec, "movement_dec.", with_prefix(in, "model."), source);
    load_trained(trained, in, source);
  }

  nets::MovementConvEncoder enc;
  nets::MovementConvDecoder dec;
  WindowIndex train_windows, val_windows;
};

// Batches of text items (length, generator, evaluator).
std::function<Batch(int)> item_maker(Context& ctx, Stage stage, const DataSplit& split, std::vector<int> pool,
                                     int batch_size, CropKind kind, int max_length, std::uint64_t stream, int epoch,
                                     bool drop_last) {
  auto plan = std::make_shared<std::vector<std::vector<std::int64_t>>>(epoch_batches(
      static_cast<std::int64_t>(pool.size()), batch_size, batch_seed(ctx.config, stage, stream, epoch, -1), drop_last));
  auto items = std::make_shared<std::vector<int>>(std::move(pool));
  const TrainConfig* cfg = &ctx.config;
  const text::WordVectorizer* vec = ctx.vectorizer.get();
  return [plan, items, &split, cfg, vec, stage, stream, epoch, kind, max_length](int b) {
    std::vector<int> chosen;
    for (std::int64_t i : (*plan)[b]) chosen.push_back((*items)[static_cast<std::size_t>(i)]);
    Rng rng(batch_seed(*cfg, stage, stream, epoch, b));
    return text_batch(split, chosen, kind, max_length, *vec, rng);
  };
}

int plan_size(std::size_t pool, int batch_size, bool drop_last) {
  const std::size_t n = pool / static_cast<std::size_t>(batch_size);
  return static_cast<int>(n + (!drop_last && pool % batch_size ? 1 : 0));
}

std::vector<int> all_items(const DataSplit& s) { return items_at_least(s, 0); }

constexpr int kLengthCrop = 20;  // the length estimator's dataset keeps max_length 20 (docs/official_t2m.md §4.2)

class LengthRunner : public Runner {
 public:
  LengthRunner(Context& c)
      : Runner(c, Stage::Length),
        est(c.config.network.dim_word, c.config.network.dim_pos_ohot, c.config.network.dim_len_hidden,
            c.config.network.num_classes) {
    if (static_cast<int>(c.train.items.size()) < c.config.length.batch_size)
      fail(c.options.data.string(), "train", "fewer text-motion items than one batch");
    at::Generator g = at::make_generator<at::CPUGeneratorImpl>(mix_seed(c.config.seed, kInitStream, 1));
    nets::init_official(*est, g);
    trained.push_back(make_trained("estimator", *est, c.config.length.lr));
  }
  int batches(const Progress&) override {
    return capped(static_cast<std::size_t>(plan_size(ctx.train.items.size(), stage_config().batch_size, true)),
                  stage_config().max_batches);
  }
  std::function<Batch(int)> maker(const Progress& p) override {
    return item_maker(ctx, stage, ctx.train, all_items(ctx.train), stage_config().batch_size, CropKind::Length,
                      kLengthCrop, 0, p.epoch, true);
  }
  torch::Tensor loss(const Batch& b) {
    const Tensors t = tensors_of(b);
    const torch::Tensor labels = torch::div(t.m_lens, kUnitLength, "floor");
    if (labels.max().item<std::int64_t>() >= ctx.config.network.num_classes)
      fail("config", "network.num_classes", "too few length classes for a clip of " +
                                                std::to_string(t.m_lens.max().item<std::int64_t>()) + " frames");
    return torch::cross_entropy_loss(est(t.word, t.pos, t.cap_lens), labels);
  }
  double step(const Batch& b) override {
    est->train();
    zero_grad(trained);
    torch::Tensor l = loss(b);
    l.backward();
    clip_and_step(trained, stage_config().grad_clip);
    return l.item<double>();
  }
  double validate(const Progress& p) override {
    est->eval();
    torch::NoGradGuard no_grad;
    const int count =
        capped(static_cast<std::size_t>(plan_size(ctx.val.items.size(), stage_config().batch_size, false)),
               stage_config().val_batches);
    return mean_over(count,
                     item_maker(ctx, stage, ctx.val, all_items(ctx.val), stage_config().batch_size, CropKind::Length,
                                kLengthCrop, kValStream, p.epoch, false),
                     [this](const Batch& b) { return loss(b).item<double>(); });
  }
  void save(TensorMap& out) override {
    put_state(out, *est, "estimator.");
    save_trained(trained, out);
  }
  void load(const TensorMap& in, const std::string& source) override {
    load_module(*est, "estimator.", with_prefix(in, "model."), source);
    load_trained(trained, in, source);
  }

  nets::MotionLenEstimatorBiGRU est;
};

struct GeneratorLosses {
  torch::Tensor total, motion, codes, kl;
};

// CompTrainerV6.forward + backward_G for one batch: posterior z, teacher forcing all-or-nothing.
GeneratorLosses generator_forward(nets::T2MGeneratorImpl& g, const Tensors& t, bool teacher_force, double lambda_kld,
                                  at::Generator& rng) {
  const auto batch = t.motion.size(0), dim = t.motion.size(-1);
  const torch::Tensor codes_gt = g.mov_enc(t.motion.narrow(-1, 0, dim - 4)).detach();  // (B, S, latent)
  const auto steps = codes_gt.size(1);
  torch::Tensor mov_in = g.initial_code(batch);
  auto [word_hids, sentence] = g.text_enc(t.word, t.pos, t.cap_lens);
  std::vector<torch::Tensor> h_pos = g.seq_post->get_init_hidden(sentence);
  std::vector<torch::Tensor> h_pri = g.seq_pri->get_init_hidden(sentence);
  std::vector<torch::Tensor> h_dec = g.seq_dec->get_init_hidden(sentence);
  const torch::Tensor codes_left = torch::div(t.m_lens, kUnitLength, "floor");
  std::vector<torch::Tensor> mus_post, logvars_post, mus_pri, logvars_pri, fake;
  for (std::int64_t i = 0; i < steps; ++i) {
    const torch::Tensor target = codes_gt.select(1, i);
    auto [att, weights] = g.att_layer(h_dec.back(), word_hids);
    (void)weights;
    const torch::Tensor tta = codes_left - i;
    nets::PriorStep post = g.seq_post->forward(torch::cat({mov_in, target, att}, -1), h_pos, tta, torch::Tensor(), rng);
    nets::PriorStep pri = g.seq_pri->forward(torch::cat({mov_in, att}, -1), h_pri, tta, torch::Tensor(), rng);
    h_pos = std::move(post.hidden);
    h_pri = std::move(pri.hidden);
    auto [code, next_dec] = g.seq_dec(torch::cat({mov_in, att, post.z}, -1), h_dec, tta);
    h_dec = std::move(next_dec);
    mus_post.push_back(post.mu);
    logvars_post.push_back(post.logvar);
    mus_pri.push_back(pri.mu);
    logvars_pri.push_back(pri.logvar);
    fake.push_back(code.unsqueeze(1));
    mov_in = teacher_force ? target.detach() : code.detach();
  }
  const torch::Tensor fake_codes = torch::cat(fake, 1);
  const torch::Tensor fake_motion = g.mov_dec(fake_codes);
  GeneratorLosses l;
  l.motion = torch::smooth_l1_loss(fake_motion, t.motion);
  l.codes = torch::smooth_l1_loss(fake_codes, codes_gt);
  l.kl = kl_criterion(torch::cat(mus_post, 0), torch::cat(logvars_post, 0), torch::cat(mus_pri, 0),
                      torch::cat(logvars_pri, 0), static_cast<double>(batch * steps));
  l.total = l.motion + l.codes + lambda_kld * l.kl;
  return l;
}

class GeneratorRunner : public Runner {
 public:
  GeneratorRunner(Context& c) : Runner(c, Stage::Generator), gen(c.config.network) {
    at::Generator g = at::make_generator<at::CPUGeneratorImpl>(mix_seed(c.config.seed, kInitStream, 2));
    nets::init_official(*gen, g);
    load_autoencoder(c.options, gen->mov_enc.ptr().get(), gen->mov_dec.ptr().get(), c.config.network);
    for (auto& p : gen->mov_enc->parameters()) p.set_requires_grad(false);  // frozen, always eval
    const double lr = c.config.generator.lr;
    trained.push_back(make_trained("text_enc", *gen->text_enc, lr));
    trained.push_back(make_trained("seq_pri", *gen->seq_pri, lr));
    trained.push_back(make_trained("seq_post", *gen->seq_post, lr));
    trained.push_back(make_trained("seq_dec", *gen->seq_dec, lr));
    trained.push_back(make_trained("att_layer", *gen->att_layer, lr));
    trained.push_back(make_trained("mov_dec", *gen->mov_dec, lr * c.config.mov_dec_lr_scale));
    if (c.config.bucket_balance > 0.0 && c.config.bucket_epochs > 0) {
      bucket_repeats_ = content_balance_repeats(c.train, c.options.data, c.config.bucket_balance,
                                                 c.config.bucket_max_repeat);
      bucket_pool_ = 0;
      for (int r : bucket_repeats_) bucket_pool_ += static_cast<std::size_t>(r);
    } else {
      bucket_pool_ = c.train.items.size();
    }
  }
  int max_length(const Progress& p) const { return p.schedule_len * kUnitLength; }
  void start(Progress& p) override {
    if (p.schedule_len == 0) p.schedule_len = ctx.config.schedule_start;
    // A generator finished under a config with fewer bucketed epochs continues into the new ones.
    if (p.finished && !p.bucketed) end_curriculum(p);
    if (p.finished && p.bucketed && p.sub_epoch < ctx.config.bucket_epochs) p.finished = false;
  }
  void out_of_data(Progress& p) override {
    if (p.bucketed)
      p.finished = true;
    else
      end_curriculum(p);
  }
  int batches(const Progress& p) override {
    const auto pool = p.bucketed ? bucket_pool_ : items_at_least(ctx.train, max_length(p)).size();
    return capped(static_cast<std::size_t>(plan_size(pool, stage_config().batch_size, true)),
                  stage_config().max_batches);
  }
  std::function<Batch(int)> maker(const Progress& p) override {
    if (p.bucketed) return bucket_maker(ctx.train, 0, p.epoch, true);
    return item_maker(ctx, stage, ctx.train, items_at_least(ctx.train, max_length(p)), stage_config().batch_size,
                      CropKind::Generator, max_length(p), 0, p.epoch, true);
  }
  void modes(bool training) {
    gen->train(training);
    gen->mov_enc->eval();
  }
  double step(const Batch& b) override {
    modes(true);
    const Tensors t = tensors_of(b);
    const bool tf = torch::rand({1}, ctx.rng).item<double>() < ctx.config.tf_ratio;
    zero_grad(trained);
    GeneratorLosses l = generator_forward(*gen, t, tf, ctx.config.lambda_kld, ctx.rng);
    l.total.backward();
    clip_and_step(trained, stage_config().grad_clip);
    return l.total.item<double>();
  }
  double validate(const Progress& p) override {
    modes(false);
    torch::NoGradGuard no_grad;
    const int seed_epoch = p.bucketed ? kBucketValEpoch : p.epoch;
    at::Generator val_rng =
        at::make_generator<at::CPUGeneratorImpl>(batch_seed(ctx.config, stage, kValStream, seed_epoch, -2));
    std::vector<int> pool = p.bucketed ? all_items(ctx.val) : items_at_least(ctx.val, max_length(p));
    const int count = capped(static_cast<std::size_t>(plan_size(pool.size(), stage_config().batch_size, false)),
                             stage_config().val_batches);
    return mean_over(count,
                     p.bucketed ? bucket_maker(ctx.val, kValStream, seed_epoch, false)
                                : item_maker(ctx, stage, ctx.val, pool, stage_config().batch_size, CropKind::Generator,
                                             max_length(p), kValStream, p.epoch, false),
                     [&](const Batch& b) {
                       return generator_forward(*gen, tensors_of(b), false, ctx.config.lambda_kld, val_rng)
                           .total.item<double>();
                     });
  }
  // The curriculum (docs/official_t2m.md §4.3): up to max_sub_epochs passes per schedule length, early stop after
  // `patience` validations without improvement or a rise of max_rise; then the next length.
  bool end_epoch(Progress& p, double val) override {
    ++p.epoch;
    p.batch = 0;
    if (p.bucketed) {
      const bool best = val < p.min_val;
      if (best) p.min_val = p.best_val = val;
      if (++p.sub_epoch >= ctx.config.bucket_epochs) p.finished = true;
      return best;
    }
    bool best = false;
    bool advance = false;
    if (!std::isfinite(val)) {
      // No validation clip this long: judge by the training loss instead of stopping blind.
      val = p.epochs.empty() ? 0.0 : p.epochs.back().train_loss;
    }
    if (val < p.min_val) {
      p.min_val = val;
      p.stop_count = 0;
      best = true;
    } else if (p.stop_count < ctx.config.patience) {
      ++p.stop_count;
    } else {
      advance = true;
    }
    if (val - p.min_val >= ctx.config.max_rise) advance = true;
    if (++p.sub_epoch >= stage_config().epochs) advance = true;
    if (advance) {
      ++p.schedule_len;
      p.sub_epoch = 0;
      p.stop_count = 0;
      p.min_val = std::numeric_limits<double>::infinity();
      if (p.schedule_len > ctx.config.schedule_end) end_curriculum(p);
    }
    if (best) p.best_val = val;
    return best;
  }
  std::string status(const Progress& p) const override {
    if (p.bucketed)
      return "every length, epoch " + std::to_string(p.sub_epoch + 1) + "/" + std::to_string(ctx.config.bucket_epochs);
    return "length " + std::to_string(p.schedule_len) + "/" + std::to_string(ctx.config.schedule_end) + " pass " +
           std::to_string(p.sub_epoch + 1);
  }
  void save(TensorMap& out) override {
    put_state(out, *gen, "");
    save_trained(trained, out);
  }
  void load(const TensorMap& in, const std::string& source) override {
    torch::NoGradGuard no_grad;
    nets::load_state(nets::state_entries(*gen), with_prefix(in, "model."), source);
    load_trained(trained, in, source);
  }

  nets::T2MGenerator gen;

 private:
  // Validation of the bucketed epochs sees the same batches and noise each epoch, so their losses compare.
  static constexpr int kBucketValEpoch = -1;
  std::vector<int> bucket_repeats_;  // per train item, with bucket_balance > 0; empty: every item once
  std::size_t bucket_pool_ = 0;      // items of one bucketed epoch, repeats counted

  void end_curriculum(Progress& p) {
    p.finished = ctx.config.bucket_epochs == 0;
    if (p.finished) return;
    p.bucketed = true;
    p.sub_epoch = 0;
    p.stop_count = 0;
    p.min_val = std::numeric_limits<double>::infinity();
  }
  // Batches of train_data.h length_batches: each item cropped at its batch's length.
  std::function<Batch(int)> bucket_maker(const DataSplit& split, std::uint64_t stream, int epoch, bool drop_last) {
    auto plan = std::make_shared<std::vector<LengthBatch>>(
        length_batches(split, stage_config().batch_size, ctx.config.schedule_end * kUnitLength,
                       batch_seed(ctx.config, stage, stream, epoch, -1), drop_last,
                       &split == &ctx.train && !bucket_repeats_.empty() ? &bucket_repeats_ : nullptr));
    const TrainConfig* cfg = &ctx.config;
    const text::WordVectorizer* vec = ctx.vectorizer.get();
    const Stage st = stage;
    return [plan, &split, cfg, vec, st, stream, epoch](int b) {
      const LengthBatch& batch = (*plan)[static_cast<std::size_t>(b)];
      Rng rng(batch_seed(*cfg, st, stream, epoch, b));
      return text_batch(split, batch.items, CropKind::Generator, batch.max_length, *vec, rng);
    };
  }
};

class EvaluatorRunner : public Runner {
 public:
  EvaluatorRunner(Context& c) : Runner(c, Stage::Evaluator), ev(c.config.network) {
    if (static_cast<int>(c.train.items.size()) < c.config.evaluator.batch_size)
      fail(c.options.data.string(), "train", "fewer text-motion items than one batch");
    at::Generator g = at::make_generator<at::CPUGeneratorImpl>(mix_seed(c.config.seed, kInitStream, 3));
    nets::init_official(*ev, g);
    load_autoencoder(c.options, ev->movement_encoder.ptr().get(), nullptr, c.config.network);
    for (auto& p : ev->movement_encoder->parameters()) p.set_requires_grad(false);
    trained.push_back(make_trained("text_encoder", *ev->text_encoder, c.config.evaluator.lr));
    trained.push_back(make_trained("motion_encoder", *ev->motion_encoder, c.config.evaluator.lr));
  }
  int batches(const Progress&) override {
    return capped(static_cast<std::size_t>(plan_size(ctx.train.items.size(), stage_config().batch_size, true)),
                  stage_config().max_batches);
  }
  std::function<Batch(int)> maker(const Progress& p) override {
    return item_maker(ctx, stage, ctx.train, all_items(ctx.train), stage_config().batch_size, CropKind::Evaluator, 0,
                      0, p.epoch, true);
  }
  // TextMotionMatchTrainer.forward + backward: motions sorted by length, text embeddings permuted alike.
  torch::Tensor loss(const Batch& b, at::Generator& rng) {
    const Tensors t = tensors_of(b);
    const torch::Tensor align = std::get<1>(torch::sort(t.m_lens, /*stable=*/true, /*dim=*/0, /*descending=*/true));
    const torch::Tensor motion = t.motion.index_select(0, align);
    const torch::Tensor m_lens = t.m_lens.index_select(0, align);
    const auto dim = motion.size(-1);
    torch::Tensor movements;
    {
      torch::NoGradGuard no_grad;
      movements = ev->movement_encoder(motion.narrow(-1, 0, dim - 4)).detach();
    }
    const torch::Tensor motion_emb = ev->motion_encoder(movements, torch::div(m_lens, kUnitLength, "floor"));
    const torch::Tensor text_emb = ev->text_encoder(t.word, t.pos, t.cap_lens).index_select(0, align);
    const auto batch = t.motion.size(0);
    const torch::Tensor pos = contrastive_loss(text_emb, motion_emb, 0.0, ctx.config.margin);
    // numpy randint(0, B - 1): a shift in 0..B-2 (0 makes the "negatives" the positives: official quirk).
    const std::int64_t shift = torch::randint(0, std::max<std::int64_t>(batch - 1, 1), {1}, rng).item<std::int64_t>();
    const torch::Tensor idx = torch::remainder(torch::arange(batch, torch::kInt64) + shift, batch);
    const torch::Tensor neg = contrastive_loss(text_emb, motion_emb.index_select(0, idx), 1.0, ctx.config.margin);
    return pos + neg;
  }
  void modes(bool training) {
    ev->train(training);
    ev->movement_encoder->eval();
  }
  double step(const Batch& b) override {
    modes(true);
    zero_grad(trained);
    torch::Tensor l = loss(b, ctx.rng);
    l.backward();
    clip_and_step(trained, stage_config().grad_clip);
    return l.item<double>();
  }
  double validate(const Progress& p) override {
    modes(false);
    torch::NoGradGuard no_grad;
    at::Generator val_rng =
        at::make_generator<at::CPUGeneratorImpl>(batch_seed(ctx.config, stage, kValStream, p.epoch, -2));
    const int count =
        capped(static_cast<std::size_t>(plan_size(ctx.val.items.size(), stage_config().batch_size, true)),
               stage_config().val_batches);
    return mean_over(count,
                     item_maker(ctx, stage, ctx.val, all_items(ctx.val), stage_config().batch_size,
                                CropKind::Evaluator, 0, kValStream, p.epoch, true),
                     [&](const Batch& b) { return loss(b, val_rng).item<double>(); });
  }
  void save(TensorMap& out) override {
    put_state(out, *ev, "");
    save_trained(trained, out);
  }
  void load(const TensorMap& in, const std::string& source) override {
    torch::NoGradGuard no_grad;
    nets::load_state(nets::state_entries(*ev), with_prefix(in, "model."), source);
    load_trained(trained, in, source);
  }

  nets::EvaluatorNets ev;
};

std::unique_ptr<Runner> make_runner(Stage stage, Context& c) {
  switch (stage) {
    case Stage::Autoencoder: return std::make_unique<AutoencoderRunner>(c);
    case Stage::Length: return std::make_unique<LengthRunner>(c);
    case Stage::Generator: return std::make_unique<GeneratorRunner>(c);
    case Stage::Evaluator: return std::make_unique<EvaluatorRunner>(c);
  }
  fail("", "stage", "unknown");
}

void save_all(Runner& r, Context& c, Stage stage, const std::string& tag, const Progress& p) {
  TensorMap t;
  r.save(t);
  t["rng.stage"] = rng_state(c.rng);
  at::Generator global = at::detail::getDefaultCPUGenerator();
  t["rng.global"] = rng_state(global);
  write_checkpoint(stage_dir(c.options, stage), tag, stage, p, t, c.config);
}

void restore_all(Runner& r, Context& c, const Checkpoint& ck, const std::string& source) {
  r.load(ck.tensors, source);
  const auto rs = ck.tensors.find("rng.stage"), rg = ck.tensors.find("rng.global");
  if (rs == ck.tensors.end() || rg == ck.tensors.end()) fail(source, "rng", "random generator states missing");
  set_rng_state(c.rng, rs->second);
  at::Generator global = at::detail::getDefaultCPUGenerator();
  set_rng_state(global, rg->second);
}

void log_line(std::FILE* log, const char* fmt, const std::string& a, double b, double c, const std::string& d) {
  if (log) std::fprintf(log, fmt, a.c_str(), b, c, d.c_str());
}

}  // namespace

StageResult train_stage(Stage stage, const TrainOptions& options) {
  std::unique_ptr<Context> ctx = make_context(stage, options);
  nets::set_num_threads(ctx->config.threads);  // <= 0: the hardware threads
  torch::manual_seed(mix_seed(ctx->config.seed, kRngStream, 0x100 + static_cast<std::uint64_t>(stage)));
  std::unique_ptr<Runner> runner = make_runner(stage, *ctx);
  const fs::path dir = stage_dir(options, stage);

  Progress p;
  if (options.resume && checkpoint_exists(dir, "latest")) {
    const std::string source = (dir / "latest.json").string();
    Checkpoint ck = read_checkpoint(dir, "latest", stage);
    if (ck.network != ctx->config.network)
      fail(source, "network", "the checkpoint was trained with other network sizes than the config");
    restore_all(*runner, *ctx, ck, source);
    p = ck.progress;
  } else if (!options.resume && checkpoint_exists(dir, "latest")) {
    fail(dir.string(), "", "already holds a checkpoint: pass --resume to continue it, or choose another --out");
  }
  runner->start(p);

  StageResult result;
  result.stage = stage;
  const auto t0 = std::chrono::steady_clock::now();
  const double seconds_before = p.seconds;
  auto elapsed = [&] {
    return seconds_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  std::int64_t run_steps = 0;
  std::int64_t first_step = p.step;
  auto finish = [&](bool finished) {
    result.epochs = p.epochs;
    result.steps = p.step;
    result.best_val = p.best_val;
    result.finished = finished;
    result.seconds = p.seconds;
    return result;
  };
  if (p.finished) return finish(true);

  while (!p.finished) {
    const int count = runner->batches(p);
    if (count == 0) {
      if (stage != Stage::Generator || p.epochs.empty())
        fail(options.data.string(), "train", "no full batch of training data for this stage");
      if (options.log)
        std::fprintf(options.log, "generator: fewer than %d training clips of >= %d frames; curriculum ends at %d codes\n",
                     runner->stage_config().batch_size, p.schedule_len * kUnitLength, p.schedule_len - 1);
      runner->out_of_data(p);
      p.seconds = elapsed();
      save_all(*runner, *ctx, stage, "latest", p);
      continue;
    }
    std::unique_ptr<ProgressBar> bar;
    if (options.progress) bar = std::make_unique<ProgressBar>(count, "batches");
    {
      BatchQueue queue(p.batch, count, runner->maker(p));
      while (auto batch = queue.next()) {
        const double loss = runner->step(*batch);
        if (!std::isfinite(loss))
          fail(stage_name(stage), "loss", "not finite at step " + std::to_string(p.step + 1) + " (lower the lr?)");
        ++p.step;
        ++p.batch;
        ++run_steps;
        p.loss_sum += loss;
        ++p.loss_count;
        result.step_losses.push_back(loss);
        if (bar) {
          char s[160];
          const double per_step = (elapsed() - seconds_before) / static_cast<double>(p.step - first_step);
          std::string left;
          if (stage != Stage::Generator) {
            const double steps_left =
                (count - p.batch) + static_cast<double>(runner->stage_config().epochs - p.epoch - 1) * count;
            left = "  stage " + format_duration(steps_left * per_step) + " left";
          }
          std::snprintf(s, sizeof s, "%s  loss %.4f%s", runner->status(p).c_str(), p.loss_sum / p.loss_count,
                        left.c_str());
          bar->update(p.batch, s);
        }
        if (options.stop_after_steps >= 0 && run_steps >= options.stop_after_steps) {
          p.seconds = elapsed();
          save_all(*runner, *ctx, stage, "latest", p);
          if (bar) bar->finish("interrupted");
          return finish(false);
        }
        if (p.step % ctx->config.checkpoint_every == 0 && p.batch < count) {
          p.seconds = elapsed();
          save_all(*runner, *ctx, stage, "latest", p);
        }
      }
    }
    const double train_loss = p.loss_count ? p.loss_sum / p.loss_count : 0.0;
    double val = runner->validate(p);
    if (!std::isfinite(val)) {
      // No validation batch (a tiny val split, or no val clip this long): judge by the training loss.
      if (options.log)
        std::fprintf(options.log, "%s: no validation batch this epoch; using the training loss\n", stage_name(stage));
      val = train_loss;
    }
    EpochRecord rec{p.epoch, stage == Stage::Generator && !p.bucketed ? p.schedule_len : 0, train_loss, val};
    p.epochs.push_back(rec);
    const std::string status = runner->status(p);
    p.loss_sum = 0;
    p.loss_count = 0;
    const bool best = runner->end_epoch(p, val);
    p.seconds = elapsed();
    if (bar) bar->finish(status);
    if (best) save_all(*runner, *ctx, stage, "best", p);
    save_all(*runner, *ctx, stage, "latest", p);
    log_line(options.log, "%s: train %.5f  val %.5f  %s\n", std::string(stage_name(stage)), train_loss, val,
             status + (best ? "  (best)" : ""));
  }
  return finish(true);
}

namespace {

TensorMap model_tensors(const Checkpoint& c) { return with_prefix(c.tensors, "model."); }

}  // namespace

fs::path write_trained_bundle(const TrainOptions& options) {
  const TrainConfig& cfg = options.config;
  const fs::path gen_dir = stage_dir(options, Stage::Generator);
  if (!checkpoint_exists(gen_dir, "latest"))
    fail(gen_dir.string(), "", "no generator checkpoint: a bundle needs the generator");
  bundle::BundleInfo info = cfg.dataset == "kit" ? bundle::BundleInfo::kit() : bundle::BundleInfo::t2m();
  info.network = cfg.network;
  info.feature_dim = static_cast<int>(cfg.network.dim_pose);
  info.weights_dtype = cfg.bundle_f16 ? safetensors::Dtype::F16 : safetensors::Dtype::F32;
  info.components = {bundle::Component::Generator};
  double seconds = 0;
  TensorMap weights;
  auto take = [&](Stage s, const std::string& tag) {
    Checkpoint c = read_checkpoint(stage_dir(options, s), tag, s);
    if (c.network != cfg.network)
      fail(stage_dir(options, s).string(), "network", "trained with other network sizes than the config");
    seconds += c.progress.seconds;
    for (auto& [k, v] : model_tensors(c)) weights[k] = v;
  };
  const fs::path ae_dir = stage_dir(options, Stage::Autoencoder);
  if (checkpoint_exists(ae_dir, "latest")) seconds += read_checkpoint(ae_dir, "latest", Stage::Autoencoder).progress.seconds;
  take(Stage::Generator, "latest");  // official: the generator's latest.tar
  if (checkpoint_exists(stage_dir(options, Stage::Length), "latest")) {
    take(Stage::Length, "latest");  // official: latest.tar
    info.components.push_back(bundle::Component::LengthEstimator);
  }
  const fs::path ev_dir = stage_dir(options, Stage::Evaluator);
  if (checkpoint_exists(ev_dir, "latest")) {
    take(Stage::Evaluator, checkpoint_exists(ev_dir, "best") ? "best" : "latest");  // official: finest.tar
    info.components.push_back(bundle::Component::Evaluator);
  }
  text::WordVectors vectors = load_vectors(options);
  bundle::BundleContents contents;
  contents.vocabulary.words = vectors.words;
  contents.vocabulary.vectors = vectors.data;
  contents.vocabulary.dim = static_cast<int>(vectors.dim);
  info.vocabulary_size = static_cast<int>(vectors.words.size());
  const Stats meta = feature_scaled(read_dataset_stats(options.data, static_cast<int>(cfg.network.dim_pose)),
                                    cfg.feat_bias, cfg.feat_bias_applications);
  contents.mean = meta.mean;
  contents.std = meta.std;
  info.provenance.source = "trained by t2m train";
  info.provenance.data = fs::absolute(options.data).lexically_normal().string();
  info.provenance.commands = options.command;
  info.provenance.code_version = "t2m-studio";
  // provenance.created is left empty: write_bundle stamps the time of writing.
  info.provenance.training_time_s = seconds;
  info.provenance.extra_json = json{{"train_config", json::parse(config_to_json(cfg))}}.dump();
  safetensors::Writer writer;
  for (const auto& [name, t] : weights) safetensors::add_tensor(writer, name, t, cfg.bundle_f16);
  contents.info = info;
  contents.weights = &writer;
  // The words the model was trained on, so the UI can mark the ones it never saw (caption_words.h).
  contents.caption_words = bundle::count_caption_words(options.data, "train");
  const fs::path dir = options.out / "bundle";
  bundle::write_bundle(dir, contents);
  return dir;
}

std::vector<StageResult> train_all(const TrainOptions& options) {
  std::vector<StageResult> out;
  for (Stage s : all_stages()) {
    TrainOptions o = options;
    // A stage not started yet starts fresh even under --resume; a finished one is skipped by train_stage.
    out.push_back(train_stage(s, o));
    if (!out.back().finished) return out;
    if (s == Stage::Generator || s == Stage::Evaluator) write_trained_bundle(options);
  }
  return out;
}

double time_training_step(Stage stage, const TrainConfig& config, int steps, int schedule_len) {
  config.validate("config");
  nets::set_num_threads(config.threads > 0 ? config.threads : 1);
  const nets::NetConfig& n = config.network;
  torch::manual_seed(0);
  at::Generator rng = at::make_generator<at::CPUGeneratorImpl>(1);
  const std::int64_t text_len = static_cast<std::int64_t>(text::kTextSequence);
  auto text_batch_of = [&](std::int64_t b, Tensors& t) {
    t.word = torch::randn({b, text_len, n.dim_word});
    t.pos = torch::zeros({b, text_len, n.dim_pos_ohot});
    t.cap_lens = torch::full({b}, 12, torch::kInt64);
    t.cap_lens[0] = text_len;
  };
  std::function<void()> one;
  std::vector<Trained> trained;
  Tensors t;
  if (stage == Stage::Autoencoder) {
    auto enc = std::make_shared<nets::MovementConvEncoder>(n.pose_enc_input(), n.dim_movement_enc_hidden,
                                                           n.dim_movement_latent);
    auto dec = std::make_shared<nets::MovementConvDecoder>(n.dim_movement_latent, n.dim_movement_dec_hidden, n.dim_pose);
    trained.push_back(make_trained("e", **enc, config.autoencoder.lr));
    trained.push_back(make_trained("d", **dec, config.autoencoder.lr));
    t.motion = torch::randn({config.autoencoder.batch_size, config.window, n.dim_pose});
    one = [&, enc, dec] {
      zero_grad(trained);
      const torch::Tensor codes = (*enc)(t.motion.narrow(-1, 0, n.dim_pose - 4));
      autoencoder_loss((*dec)(codes), t.motion, codes, 0.001, 0.001).backward();
      clip_and_step(trained, 0);
    };
  } else if (stage == Stage::Length) {
    auto est = std::make_shared<nets::MotionLenEstimatorBiGRU>(n.dim_word, n.dim_pos_ohot, n.dim_len_hidden,
                                                               n.num_classes);
    trained.push_back(make_trained("est", **est, config.length.lr));
    text_batch_of(config.length.batch_size, t);
    t.m_lens = torch::randint(0, n.num_classes, {config.length.batch_size}, torch::kInt64);
    one = [&, est] {
      zero_grad(trained);
      torch::cross_entropy_loss((*est)(t.word, t.pos, t.cap_lens), t.m_lens).backward();
      clip_and_step(trained, 0.5);
    };
  } else if (stage == Stage::Generator) {
    auto gen = std::make_shared<nets::T2MGenerator>(n);
    for (auto& p : (*gen)->mov_enc->parameters()) p.set_requires_grad(false);
    (*gen)->mov_enc->eval();
    for (auto* m : std::vector<torch::nn::Module*>{(*gen)->text_enc.get(), (*gen)->seq_pri.get(), (*gen)->seq_post.get(),
                                                   (*gen)->seq_dec.get(), (*gen)->att_layer.get(), (*gen)->mov_dec.get()})
      trained.push_back(make_trained("m", *m, config.generator.lr));
    const std::int64_t b = config.generator.batch_size;
    text_batch_of(b, t);
    t.motion = torch::randn({b, schedule_len * kUnitLength, n.dim_pose});
    t.m_lens = torch::full({b}, schedule_len * kUnitLength, torch::kInt64);
    one = [&, gen] {
      zero_grad(trained);
      generator_forward(**gen, t, false, config.lambda_kld, rng).total.backward();
      clip_and_step(trained, 0.5);
    };
  } else {
    auto ev = std::make_shared<nets::EvaluatorNets>(n);
    for (auto& p : (*ev)->movement_encoder->parameters()) p.set_requires_grad(false);
    (*ev)->movement_encoder->eval();
    trained.push_back(make_trained("t", *(*ev)->text_encoder, config.evaluator.lr));
    trained.push_back(make_trained("m", *(*ev)->motion_encoder, config.evaluator.lr));
    const std::int64_t b = config.evaluator.batch_size;
    text_batch_of(b, t);
    t.motion = torch::randn({b, kMaxMotionLength, n.dim_pose});
    t.m_lens = torch::full({b}, kMaxMotionLength, torch::kInt64);
    one = [&, ev] {
      zero_grad(trained);
      torch::Tensor movements;
      {
        torch::NoGradGuard no_grad;
        movements = (*ev)->movement_encoder(t.motion.narrow(-1, 0, n.dim_pose - 4));
      }
      const torch::Tensor me = (*ev)->motion_encoder(movements, torch::div(t.m_lens, kUnitLength, "floor"));
      const torch::Tensor te = (*ev)->text_encoder(t.word, t.pos, t.cap_lens);
      (contrastive_loss(te, me, 0, config.margin) + contrastive_loss(te, me.roll(1, 0), 1, config.margin)).backward();
      clip_and_step(trained, 0.5);
    };
  }
  one();  // warm-up
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < steps; ++i) one();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / std::max(steps, 1);
}

}  // namespace t2m::train
