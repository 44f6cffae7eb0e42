// The text-to-motion generator for inference, torch-free: the text encoder, the attention's keys
// and values, the initial states, the prior / generator step loop and the snippet decoder, on the
// runtime's kernels (model/batched_gemv.h) and thread pool. Built once from the official tensors by
// name (model/named_params.h): a bundle's mapped weights, or the torch modules of model/t2m_nets.h,
// which are the reference it is tested against and wrap it for their own inference calls.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "model/named_params.h"
#include "model/net_config.h"

namespace t2m::infer {

// The step loop's weights: float32, or packed at a reduced precision (model/batched_gemv.h).
enum class StepPrecision { kFp32, kFp16, kInt8, kBf16 };
const char* precision_name(StepPrecision precision);  // "fp32", "fp16", "int8", "bf16"

// Row-major float32 matrices below; B = samples, T = steps (codes), W = words.
struct StepState {
  std::vector<std::vector<float>> h_pri, h_dec;  // per GRU layer, (B, hidden)
  std::vector<float> mov_in;                     // (B, latent): the code the next step reads
};

// What the steps start from (the prologue's results, or a state to continue).
struct StepsInput {
  std::int64_t batch = 0;
  std::vector<std::int64_t> codes;    // per sample: tta = codes - i counts down to 1
  std::vector<std::int64_t> text_of;  // per sample: its text's index in keys / values
  std::vector<std::vector<float>> keys, values;  // per text: (W_text, att dims)
  StepState start;                    // (B, ...) rows in the samples' order
  bool snapshot = false;              // fill StepsOutput::end
  // Samples leave the batch after their last code: their steps past it are not computed (the
  // codes, attention weights, mus and logvars there stay 0).
  bool drop_finished = false;
};

struct StepsOutput {
  std::int64_t batch = 0, steps = 0, words = 0;
  std::vector<float> codes;        // (B, T, latent)
  std::vector<float> att_weights;  // (B, W, T), W = the most words of any text; 0 past a text's own
  std::vector<float> mus, logvars; // (T * B, dim_z), steps stacked (official order)
  StepState end;                   // with snapshot: each sample's state after its last code
};

// The noise of step `step`: (B, dim_z) values into eps.
using Noise = std::function<void(std::int64_t step, float* eps)>;

// One caption: `length` rows of dim_word word vectors and of dim_pos_ohot parts of speech.
struct TextRows {
  const float* words = nullptr;
  const float* pos = nullptr;
  std::int64_t length = 0;
};

// A call of several samples over several texts (generate below).
struct Conditions {
  std::vector<TextRows> texts;
  std::vector<std::int64_t> text_of;  // per sample: its text
  std::vector<std::int64_t> codes;    // per sample, >= 1
  // Continue from a state (rows per sample) instead of c0 and the texts' initial states; with
  // start_code_only, only its code (the states are the texts' own).
  const StepState* start = nullptr;
  bool start_code_only = false;
};

class GeneratorRuntime {
 public:
  // The generator's tensors (text_enc, seq_pri, seq_dec, att_layer, mov_enc, mov_dec) from `tensors`,
  // checked against `config`; the step weights packed at `precision`. Errors name the source.
  GeneratorRuntime(const nets::NetConfig& config, const params::TensorSource& tensors, StepPrecision precision);
  ~GeneratorRuntime();
  GeneratorRuntime(const GeneratorRuntime&) = delete;
  GeneratorRuntime& operator=(const GeneratorRuntime&) = delete;

  const nets::NetConfig& config() const { return config_; }
  StepPrecision precision() const { return precision_; }
  // Whether every step weight and bias of `tensors` is exactly a float16 value (then fp16 equals
  // fp32: what `auto` takes).
  static bool step_weights_fit_half(const nets::NetConfig& config, const params::TensorSource& tensors);

  // c0: the snippet encoder's code of unit_length all-zero frames, (latent).
  const std::vector<float>& initial_code() const;

  // One caption of `length` words (words (length, dim_word), pos (length, dim_pos_ohot)):
  // word_hids (length, 2 * text hidden) with the official quirk (word t carries the backward state
  // of word length - 1 - t) and the sentence state (2 * text hidden).
  void encode_text(const float* words, const float* pos, std::int64_t length, float* word_hids,
                   float* sentence) const;
  // keys and values (rows, att dims) of `rows` word states.
  void project_keys(const float* word_hids, std::int64_t rows, float* keys, float* values) const;
  std::int64_t key_dim() const;
  // The initial states of the prior (pri) or the generator for `rows` sentence states: per layer
  // (rows, hidden).
  std::vector<std::vector<float>> init_hidden(const float* sentence, std::int64_t rows, bool pri) const;

  // The step loop: `steps` steps (-1: the most codes of any sample).
  StepsOutput run_steps(const StepsInput& in, const Noise& noise, std::int64_t steps = -1) const;

  // Each text encoded alone (its keys, values and initial states those of a caption generated by
  // itself, whatever else shares the call), then the steps with each sample leaving after its own
  // codes and its end state kept (StepsOutput::end).
  StepsOutput generate(const Conditions& c, const Noise& noise, std::int64_t steps = -1) const;

  // Each sample's codes (codes + k * stride, lengths[k] rows of latent) decoded into
  // lengths[k] * unit_length frames of normalised features, written to out[k].
  void decode_each(const float* codes, std::int64_t stride, const std::vector<std::int64_t>& lengths,
                   const std::vector<float*>& out) const;
  std::int64_t pose() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  nets::NetConfig config_;
  StepPrecision precision_;
};

}  // namespace t2m::infer
