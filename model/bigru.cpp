#include "model/bigru.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "model/linear_rows.h"
#include "model/runtime/thread_pool.h"
#include "model/vector_math.h"
#include "skeleton/error.h"

namespace t2m::bigru {
namespace {

constexpr std::int64_t kGates = 3;  // r, z, n

void check_direction(const DirectionParams& p, const std::string& source, const std::string& name) {
  if (p.w_ih == nullptr) fail(source, name + ".w_ih", "no data");
  if (p.w_hh == nullptr) fail(source, name + ".w_hh", "no data");
  if (p.b_ih == nullptr) fail(source, name + ".b_ih", "no data");
  if (p.b_hh == nullptr) fail(source, name + ".b_hh", "no data");
  if (p.h0 == nullptr) fail(source, name + ".h0", "no data");
}

// One GRU step of one sequence: h from the step's input products g and recurrent products gh (both
// with their biases). The one update of run and run_many, so that both give the same bits.
// vmath's exp inline (tanh through it too) rather than a libm call a gate: the loop vectorises.
void gru_step(const float* g, const float* gh, std::int64_t hidden, float* h) {
  for (std::int64_t j = 0; j < hidden; ++j) {
    const float r = vmath::sigmoid(g[j] + gh[j]);
    const float z = vmath::sigmoid(g[hidden + j] + gh[hidden + j]);
    const float n = vmath::tanh(g[2 * hidden + j] + r * gh[2 * hidden + j]);
    h[j] = (1.0f - z) * n + z * h[j];
  }
}

// Rows of W_hh a recurrent product takes at a time in run_many: 128 rows of a 1024-wide float32
// layer are 512 KB, read from memory once and from the L2 cache by each further group of 4.
constexpr std::int64_t kRecurrentBlock = 128;

}  // namespace

void Params::validate(const std::string& source) const {
  if (input < 1) fail(source, "input", "needs at least one input value");
  if (hidden < 1) fail(source, "hidden", "needs at least one hidden unit");
  check_direction(forward, source, "forward");
  check_direction(backward, source, "backward");
}

BiGru::Direction BiGru::pack_direction(const DirectionParams& p, std::int64_t input, std::int64_t hidden,
                                       const std::string& source) {
  Direction d;
  d.ih = gemv::pack(p.w_ih, p.b_ih, kGates * hidden, input, gemv::WeightType::kF32, source + " w_ih");
  d.hh = gemv::pack(p.w_hh, p.b_hh, kGates * hidden, hidden, gemv::WeightType::kF32, source + " w_hh");
  d.h0.assign(p.h0, p.h0 + hidden);
  for (float v : d.h0)
    if (!std::isfinite(v)) fail(source, "h0", "a non-finite initial state");
  return d;
}

BiGru::BiGru(const Params& params, const std::string& source) {
  params.validate(source);
  input_ = params.input;
  hidden_ = params.hidden;
  fwd_ = pack_direction(params.forward, input_, hidden_, source + " forward");
  bwd_ = pack_direction(params.backward, input_, hidden_, source + " backward");
}

void BiGru::run_direction(const Direction& d, const float* x, std::int64_t steps, bool backward, float* sequence,
                          std::int64_t offset, float* final_state) const {
  const std::int64_t h3 = kGates * hidden_;
  std::vector<float> gi(static_cast<std::size_t>(steps * h3)), gh(static_cast<std::size_t>(h3));
  gemv::linear_rows(d.ih, x, steps, gi.data());  // the input products of all steps first
  std::vector<float> h = d.h0;
  gemv::Job rec;
  rec.weights = d.hh.view();
  rec.row_begin = 0;
  rec.row_end = h3;
  rec.batch = 1;
  rec.x = h.data();
  rec.x_stride = hidden_;
  rec.y = gh.data();
  rec.y_stride = h3;
  for (std::int64_t i = 0; i < steps; ++i) {
    const std::int64_t t = backward ? steps - 1 - i : i;
    rec.run();  // gh = W_hh h + b_hh
    gru_step(gi.data() + t * h3, gh.data(), hidden_, h.data());
    if (sequence != nullptr) std::copy(h.begin(), h.end(), sequence + t * 2 * hidden_ + offset);
  }
  if (final_state != nullptr) std::copy(h.begin(), h.end(), final_state);
}

void BiGru::run(const float* x, std::int64_t steps, float* sequence, float* last, const std::string& source) const {
  if (steps < 1) fail(source, "steps", "needs at least one step");
  if (x == nullptr) fail(source, "inputs", "no data");
  // The directions are independent: one a thread (the official sizes' text encoder, 12 words: the
  // step loop's other core sat idle for the ~3 ms the two took one after the other). Each writes
  // its own half of `sequence` and `last`, so the numbers do not depend on who runs which. Inside
  // a chunk of the pool (the evaluation's per-motion encoders) both run on the calling thread.
  runtime::pool().run(2, [&](std::int64_t direction, int) {
    if (direction == 0)
      run_direction(fwd_, x, steps, false, sequence, 0, last);
    else
      run_direction(bwd_, x, steps, true, sequence, hidden_, last != nullptr ? last + hidden_ : nullptr);
  });
}

void BiGru::run_many(const Sequence* sequences, std::size_t count, const std::string& source) const {
  if (count == 0 || sequences == nullptr) fail(source, "sequences", "none given");
  for (std::size_t b = 0; b < count; ++b) {
    const std::string which = "sequence " + std::to_string(b);
    if (sequences[b].steps < 1) fail(source, which + " steps", "needs at least one step");
    if (sequences[b].x == nullptr) fail(source, which + " inputs", "no data");
    if (sequences[b].last == nullptr) fail(source, which + " last", "no room for the final states");
  }
  // Every sequence's steps as the rows of one matrix, for each direction's input products in one
  // call (W_ih read once for all): sequence b's rows start at first[b].
  std::vector<std::int64_t> first(count + 1, 0);
  for (std::size_t b = 0; b < count; ++b) first[b + 1] = first[b] + sequences[b].steps;
  std::vector<float> x(static_cast<std::size_t>(first[count] * input_));
  for (std::size_t b = 0; b < count; ++b)
    std::copy(sequences[b].x, sequences[b].x + sequences[b].steps * input_, x.begin() + first[b] * input_);
  runtime::pool().run(2, [&](std::int64_t direction, int) {
    run_direction_many(direction == 0 ? fwd_ : bwd_, sequences, count, x.data(), first.data(), direction == 1,
                       direction == 0 ? 0 : hidden_);
  });
}

void BiGru::run_direction_many(const Direction& d, const Sequence* sequences, std::size_t count, const float* x,
                               const std::int64_t* first, bool backward, std::int64_t offset) const {
  const std::int64_t h3 = kGates * hidden_;
  // Longest first: the sequences still running at step i are then the rows [0, active) of h and gh.
  std::vector<std::size_t> order(count);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return sequences[a].steps > sequences[b].steps; });
  std::vector<float> gi(static_cast<std::size_t>(first[count] * h3));
  gemv::linear_rows(d.ih, x, first[count], gi.data());
  const auto rows = static_cast<std::int64_t>(count);
  std::vector<float> h(static_cast<std::size_t>(rows * hidden_)), gh(static_cast<std::size_t>(rows * h3));
  for (std::int64_t s = 0; s < rows; ++s) std::copy(d.h0.begin(), d.h0.end(), h.begin() + s * hidden_);
  const std::int64_t longest = sequences[order[0]].steps;
  for (std::int64_t i = 0, active = rows; i < longest; ++i) {
    while (sequences[order[static_cast<std::size_t>(active - 1)]].steps <= i) --active;
    for (std::int64_t r0 = 0; r0 < h3; r0 += kRecurrentBlock) {
      gemv::Job rec;  // gh = W_hh h + b_hh for the running sequences
      rec.weights = d.hh.view();
      rec.row_begin = r0;
      rec.row_end = std::min(h3, r0 + kRecurrentBlock);
      rec.batch = active;
      rec.x = h.data();
      rec.x_stride = hidden_;
      rec.y = gh.data();
      rec.y_stride = h3;
      rec.run();
    }
    for (std::int64_t s = 0; s < active; ++s) {
      const Sequence& q = sequences[order[static_cast<std::size_t>(s)]];
      const std::int64_t t = backward ? q.steps - 1 - i : i;
      gru_step(gi.data() + (first[order[static_cast<std::size_t>(s)]] + t) * h3, gh.data() + s * h3, hidden_,
               h.data() + s * hidden_);
    }
  }
  for (std::int64_t s = 0; s < rows; ++s) {
    float* last = sequences[order[static_cast<std::size_t>(s)]].last + offset;
    std::copy(h.begin() + s * hidden_, h.begin() + (s + 1) * hidden_, last);
  }
}

}  // namespace t2m::bigru
