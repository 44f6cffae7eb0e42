#include "model/bigru.h"

#include <algorithm>
#include <cmath>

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
    const float* g = gi.data() + t * h3;
    // vmath's exp inline (tanh through it too) rather than a libm call a gate: the loop vectorises.
    for (std::int64_t j = 0; j < hidden_; ++j) {
      const float r = vmath::sigmoid(g[j] + gh[j]);
      const float z = vmath::sigmoid(g[hidden_ + j] + gh[hidden_ + j]);
      const float n = vmath::tanh(g[2 * hidden_ + j] + r * gh[2 * hidden_ + j]);
      h[j] = (1.0f - z) * n + z * h[j];
    }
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

}  // namespace t2m::bigru
