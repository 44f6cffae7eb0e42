#include "model/matching_encoders.h"

#include <vector>

#include "model/linear_rows.h"
#include "model/validated.h"
#include "skeleton/error.h"

namespace t2m::matching {
void TextParams::validate(const std::string& source) const {
  front.validate(source);
  head.validate(source, 2 * front.gru.hidden);
}

// The front validates itself, then the head is given the front's width: the same faults, in the
// same order, as validate().
TextEncoder::TextEncoder(const TextParams& params, const std::string& source)
    : front_(params.front, source), head_(params.head, 2 * params.front.gru.hidden, source) {}

void TextEncoder::run(const float* words, const float* pos, std::int64_t length, float* out,
                      const std::string& source) const {
  if (out == nullptr) fail(source, "out", "no data");
  std::vector<float> sentence(static_cast<std::size_t>(2 * front_.hidden()));
  front_.run(words, pos, length, nullptr, sentence.data(), source);
  head_.run(sentence.data(), out);
}

void MotionParams::validate(const std::string& source) const {
  movement.validate(source + " movement");
  input_emb.validate(source, "input_emb");
  if (input_emb.in != movement.conv2.out)
    fail(source, "input_emb", "takes " + std::to_string(input_emb.in) + " values, the movement encoder gives " +
                                  std::to_string(movement.conv2.out));
  gru.validate(source + " gru");
  if (gru.input != input_emb.out)
    fail(source, "gru", "takes " + std::to_string(gru.input) + " values, input_emb gives " +
                            std::to_string(input_emb.out));
  head.validate(source, 2 * gru.hidden);
}

MotionEncoder::MotionEncoder(const MotionParams& params, const std::string& source)
    : movement_(validated(params, source).movement, source + " movement"),
      input_emb_(gemv::pack(params.input_emb.weight, params.input_emb.bias, params.input_emb.out, params.input_emb.in,
                            gemv::WeightType::kF32, source + " input_emb")),
      gru_(params.gru, source + " gru"),
      head_(params.head, 2 * params.gru.hidden, source) {}

std::vector<float> MotionEncoder::gru_inputs(const float* features, std::int64_t frames, std::int64_t stride,
                                             std::int64_t padded, const float* out, const std::string& source) const {
  if (out == nullptr) fail(source, "out", "no data");
  const std::int64_t codes = frames / kFramesPerCode;
  if (codes < 1)
    fail(source, "frames", std::to_string(frames) + " frames: the evaluator needs at least " +
                               std::to_string(kFramesPerCode));
  std::vector<float> movements(static_cast<std::size_t>(codes * movement_.latent())),
      embedded(static_cast<std::size_t>(codes * input_emb_.rows));
  movement_.run(features, frames, stride, padded, codes, movements.data(), source);
  gemv::linear_rows(input_emb_, movements.data(), codes, embedded.data());
  return embedded;
}

void MotionEncoder::run(const float* features, std::int64_t frames, std::int64_t stride, std::int64_t padded,
                        float* out, const std::string& source) const {
  const std::vector<float> embedded = gru_inputs(features, frames, stride, padded, out, source);
  std::vector<float> last(static_cast<std::size_t>(2 * gru_.hidden()));
  gru_.run(embedded.data(), frames / kFramesPerCode, nullptr, last.data(), source);
  head_.run(last.data(), out);
}

void MotionEncoder::run_many(const Motion* motions, std::size_t count, std::int64_t stride, std::int64_t padded,
                             const std::string& source) const {
  if (count == 0 || motions == nullptr) fail(source, "motions", "none given");
  const std::int64_t hidden = gru_.hidden();
  std::vector<std::vector<float>> embedded(count);
  std::vector<float> last(count * static_cast<std::size_t>(2 * hidden));
  std::vector<bigru::BiGru::Sequence> sequences(count);
  for (std::size_t b = 0; b < count; ++b) {
    const Motion& m = motions[b];
    embedded[b] = gru_inputs(m.features, m.frames, stride, padded, m.out, source + " motion " + std::to_string(b));
    float* final_states = last.data() + b * static_cast<std::size_t>(2 * hidden);
    sequences[b] = {embedded[b].data(), m.frames / kFramesPerCode, final_states};
  }
  gru_.run_many(sequences.data(), count, source);
  for (std::size_t b = 0; b < count; ++b) head_.run(sequences[b].last, motions[b].out);
}

}  // namespace t2m::matching
