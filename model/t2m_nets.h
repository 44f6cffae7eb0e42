// The T2M networks assembled as in the official checkpoints: the text-to-motion generator
// (CompTrainerV6's modules and its generate() step loop), the length estimator and the evaluator,
// with checkpoint-key prefixes (`text_enc.`, ..., `movement_encoder.`) and one weight loader.
//
// This header includes <torch/torch.h> (via nets.h): only model/*.cpp files and model tests include it.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "model/generator_runtime.h"
#include "model/nets.h"
#include "model/runtime/thread_pool.h"
#include "model/snippet_decoder.h"
#include "model/text_gru_encoder.h"

namespace t2m::nets {

// Reparameterisation noise for prior step `step`, of `shape` = (B, dim_z), float32.
using NoiseFn = std::function<torch::Tensor(std::int64_t step, torch::IntArrayRef shape)>;
// N(0, I) drawn from `generator` (deterministic for a seed).
NoiseFn seeded_noise(at::Generator generator);
// Given noise eps (steps, B, dim_z): eps[step] (the fixtures' way to pin the sampling).
NoiseFn given_noise(torch::Tensor eps);

// The arithmetic of generate()'s per-step linear layers (inference, NoGradGuard). All run
// model/batched_gemv.h on the kernel path gemv::chosen_isa() (the same bits on every path): each weight row is read once for the whole batch, and every sample's sums
// are taken in one fixed order, so sample k does not depend on the batch.
//   kFp32: the modules' own float32 weights (always current).
//   kFp16: an IEEE-half copy of the per-step weights (half the bytes to read per step), float32
//          sums. Exact for weights a float16 bundle stored (step_weights_fit_half()).
//   kInt8: int8 weights with one float scale per row (a quarter of the bytes); each layer's input
//          rounded to int16 against each sample's own peak, the products summed exactly in integers.
//   kBf16: a bfloat16 copy (half the bytes); the layers' inputs are rounded to bfloat16, so each
//          product is exact in float32, and they are summed in float32 in the fixed order of the
//          other precisions (model/batched_gemv.h); everything between the layers stays float32.
// The copies belong to the module's runtime, rebuilt when a parameter changes (T2MGeneratorImpl::runtime).
using StepPrecision = infer::StepPrecision;  // model/generator_runtime.h
using infer::precision_name;

// The one setter of every thread count: the runtime's pool (model/runtime/thread_pool.h: the step
// loop, the attention, decode_each), libtorch's intra-op threads (training, the metrics' linear algebra) and
// the BLAS library torch calls (OpenBLAS keeps its own pool, which torch::set_num_threads does not
// reach in this build). threads <= 0: the hardware threads. blas_threads and torch_threads <= 0:
// the same count. Generation gives both 1: its products are small and the runtime's threads share
// the work out, while OpenBLAS's helper and libtorch's OpenMP team, once woken by any op above
// ATen's grain size (a copy of 32k floats is enough), spin for a while on a core the step loop needs.
void set_num_threads(int threads, int blas_threads = 0, int torch_threads = 0);
int num_threads();  // the runtime's count

// Held by whatever runs the networks for a while (generation::Pipeline). When the last one ends,
// the threads started for them are let go: the runtime's pool is parked (its workers joined; the
// next stage starts them again) and libtorch's intra-op count drops to 1, which ends its
// pthreadpool's workers (set_num_threads, called before any work, raises it again). So a process
// that destroys its last pipeline, such as the viewer's worker, keeps no idle thread of theirs
// (tests/generation_soak_test). OpenBLAS's own pool, started when the library loads, stays.
using ThreadsLease = runtime::ThreadsLease;  // model/runtime/thread_pool.h

// What a generation carries from one call into the next (a timeline's segment boundary): the
// prior's and the generator's GRU states and the last snippet code, per sample.
struct GenerationState {
  std::vector<torch::Tensor> h_pri, h_dec;  // per GRU layer, (B, hidden)
  torch::Tensor mov_in;                     // (B, latent): the code the next step reads
};

// The inputs of generate(const Conditions&): several texts, each encoded alone (batch 1: its words,
// keys, values and initial states never depend on the other texts of the call), and per sample
// its text, its codes and optionally the state it continues from.
struct Conditions {
  torch::Tensor word_embs, pos_ohot, cap_lens;  // (T, L, 300), (T, L, 15), (T,): one row per text
  std::vector<std::int64_t> text_of;            // per sample: its text's row
  std::vector<std::int64_t> codes;              // per sample, >= 1: tta = codes - i counts down to 1
  // Per-sample start (B rows): the state after an earlier call. Null: c0 and the text's own initial
  // states (z2init of its sentence), as in the official generation.
  const GenerationState* start = nullptr;
  // With `start`: take only its code, and the GRU states from each sample's text (z2init of its
  // sentence), as if the text had just begun from that pose.
  bool start_code_only = false;
};

struct Generation {
  torch::Tensor mov_in0;      // (B, latent) the code of four all-zero frames, c0 (or the start's code)
  torch::Tensor codes;        // (B, T, latent)
  torch::Tensor motions;      // (B, unit_length*T, dim_pose), normalised features
  torch::Tensor mus_pri;      // (T*B, dim_z), steps stacked (official order)
  torch::Tensor logvars_pri;  // (T*B, dim_z)
  torch::Tensor att_weights;  // (B, max cap_len, T); zero past a sample's own words
  // generate(const Conditions&) only: each sample's state after its own codes[s] steps.
  GenerationState end;
};

// CompTrainerV6's generator modules under their checkpoint names.
class T2MGeneratorImpl : public torch::nn::Module {
 public:
  explicit T2MGeneratorImpl(const NetConfig& config);

  // c0 = mov_enc(zeros(B, unit_length, dim_pose - 4)).squeeze(1): constant given the weights.
  torch::Tensor initial_code(std::int64_t batch);

  // The whole step loop of CompTrainerV6.generate (docs/official_t2m.md §3.4), batched. word_embs (B, L, 300),
  // pos_ohot (B, L, 15), cap_lens (B,), m_lens (B,) in frames. Runs `steps` codes (default
  // max(m_lens) / unit_length). tta = m_len/unit_length - i counts down per sample; for a sample
  // shorter than `steps` it is held at 0 past its end (those codes are not meaningful: crop them).
  // Call under eval() + NoGradGuard for inference: the step loop then runs on preallocated buffers,
  // with the text's keys/values, initial states and c0 computed once, and the per-step linears in
  // step_precision(). With gradients enabled it is generate_modules(). The text tensors may have
  // batch 1 for B = m_lens.size(0) samples of one text (encoded once). decode = false leaves
  // `motions` undefined (for callers that decode each sample's own codes).
  Generation generate(const torch::Tensor& word_embs, const torch::Tensor& pos_ohot,
                      const torch::Tensor& cap_lens, const torch::Tensor& m_lens, const NoiseFn& noise,
                      std::int64_t steps = -1, bool decode = true);
  // The same step loop for several texts in one call (inference; runs under its own NoGradGuard).
  // Each text is encoded alone and each sample attends over its own text's cap_len words only (as a
  // caption generated alone), so with the fixed-order sums of the step loop a sample's numbers do
  // not depend on the other samples or texts of the call. Runs max(codes) steps unless `steps` is
  // larger; past its codes a sample's tta is held at 0 (crop those codes). `end` holds each sample's
  // state after its own steps, for a later call's `start`.
  Generation generate(const Conditions& conditions, const NoiseFn& noise, std::int64_t steps = -1);
  // mov_dec of each sample's first lengths[k] codes of `codes` (B, T, latent): (lengths[k] *
  // unit_length, dim_pose) each. Each sample is decoded on one thread, the samples shared out over
  // the threads: its numbers then do not depend on the batch or the thread count (libtorch splits a
  // convolution over threads differently for different shapes), and no BLAS pool is woken whose
  // idle workers would spin into the next call's step loop. Inference only (no gradients).
  // The decoding itself is the runtime's torch-free snippet decoder (model/snippet_decoder.h, equal
  // to mov_dec within 1e-5), on a snapshot of mov_dec's weights taken by set_step_precision or the
  // first call: take it again (set_step_precision) after changing the weights.
  std::vector<torch::Tensor> decode_each(const torch::Tensor& codes, const std::vector<std::int64_t>& lengths);
  // The same loop module by module (the official code's calls, autograd-capable): the reference
  // the fast loop is tested against.
  Generation generate_modules(const torch::Tensor& word_embs, const torch::Tensor& pos_ohot,
                              const torch::Tensor& cap_lens, const torch::Tensor& m_lens,
                              const NoiseFn& noise, std::int64_t steps = -1);

  void set_step_precision(StepPrecision precision);
  StepPrecision step_precision() const { return precision_; }
  // True when every per-step weight and bias is a float16 value (as loaded from an F16 bundle):
  // then kFp16 computes exactly what kFp32 does, reading half the bytes.
  bool step_weights_fit_half();

  NetConfig config;
  TextEncoderBiGRU text_enc{nullptr};
  TextDecoder seq_pri{nullptr}, seq_post{nullptr};
  TextVAEDecoder seq_dec{nullptr};
  AttLayer att_layer{nullptr};
  MovementConvEncoder mov_enc{nullptr};
  MovementConvDecoder mov_dec{nullptr};

 private:
  StepPrecision precision_ = StepPrecision::kFp32;
  // The inference runtime built from this module's parameters (the same code a bundle's pipeline
  // runs), taken again when a parameter changed (its version or storage) since it was built.
  std::shared_ptr<const infer::GeneratorRuntime> runtime_;
  // Each parameter's and buffer's (version, data address) when runtime_ was built: compared whole,
  // so no hash can collide.
  std::vector<std::pair<std::int64_t, std::uintptr_t>> runtime_signature_;
  std::vector<std::pair<std::int64_t, std::uintptr_t>> parameter_signature();
  const infer::GeneratorRuntime& runtime();
  void snapshot_runtime();
  Generation from_steps(infer::StepsOutput&& steps, const torch::Tensor& mov_in0, bool snapshot) const;
};
TORCH_MODULE(T2MGenerator);

// The text-motion matching evaluator (text_mot_match/model/finest.tar).
class EvaluatorNetsImpl : public torch::nn::Module {
 public:
  explicit EvaluatorNetsImpl(const NetConfig& config);

  TextEncoderBiGRUCo text_encoder{nullptr};
  MotionEncoderBiGRUCo motion_encoder{nullptr};
  MovementConvEncoder movement_encoder{nullptr};
};
TORCH_MODULE(EvaluatorNets);

enum Parts : unsigned { kGenerator = 1, kEstimator = 2, kEvaluator = 4, kAllParts = 7 };

// Every network of a model, built from one config. estimator's keys are prefixed `estimator.`;
// the generator's and evaluator's children carry their own checkpoint names.
struct T2MNets {
  // Builds the selected parts only (the others stay empty holders, skipped by every method below).
  explicit T2MNets(const NetConfig& config, unsigned parts = kAllParts);

  // Checkpoint-key entries of the selected parts.
  std::vector<StateEntry> entries(unsigned parts = kAllParts);
  // Loads the selected parts from `tensors`, which must hold exactly their keys; otherwise throws
  // one t2m::Error naming `source` and listing every missing, extra and mismatched key.
  void load(const TensorMap& tensors, const std::string& source, unsigned parts = kAllParts);
  TensorMap state(unsigned parts = kAllParts);
  // The official init of every part, from a seeded generator.
  void init(std::uint64_t seed);
  void eval();

  NetConfig config;
  unsigned built = kAllParts;
  T2MGenerator generator{nullptr};
  MotionLenEstimatorBiGRU estimator{nullptr};
  EvaluatorNets evaluator{nullptr};
};

}  // namespace t2m::nets
