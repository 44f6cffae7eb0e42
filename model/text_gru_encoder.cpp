#include "model/text_gru_encoder.h"

#include <algorithm>
#include <vector>

#include "model/linear_rows.h"
#include "model/validated.h"
#include "skeleton/error.h"

namespace t2m::textenc {
void LinearParams::validate(const std::string& source, const std::string& name) const {
  if (in < 1 || out < 1) fail(source, name, "needs at least one input and one output");
  if (weight == nullptr) fail(source, name + ".weight", "no data");
  if (bias == nullptr) fail(source, name + ".bias", "no data");
}

void Params::validate(const std::string& source) const {
  pos_emb.validate(source, "pos_emb");
  input_emb.validate(source, "input_emb");
  if (input_emb.in != pos_emb.out)
    fail(source, "input_emb", "takes " + std::to_string(input_emb.in) + " values, pos_emb gives " +
                                  std::to_string(pos_emb.out));
  gru.validate(source + " gru");
  if (gru.input != input_emb.out)
    fail(source, "gru", "takes " + std::to_string(gru.input) + " values, input_emb gives " +
                            std::to_string(input_emb.out));
}


Encoder::Encoder(const Params& params, const std::string& source)
    : pos_emb_(gemv::pack(validated(params, source).pos_emb.weight, params.pos_emb.bias, params.pos_emb.out,
                          params.pos_emb.in, gemv::WeightType::kF32, source + " pos_emb")),
      input_emb_(gemv::pack(params.input_emb.weight, params.input_emb.bias, params.input_emb.out, params.input_emb.in,
                            gemv::WeightType::kF32, source + " input_emb")),
      gru_(params.gru, source + " gru"),
      word_(params.pos_emb.out),
      pos_(params.pos_emb.in) {}

void Encoder::run(const float* words, const float* pos, std::int64_t length, float* sequence, float* last,
                  const std::string& source) const {
  if (length < 1) fail(source, "length", "needs at least one word");
  if (words == nullptr || pos == nullptr) fail(source, "words", "no data");
  std::vector<float> x(static_cast<std::size_t>(length * word_)),
      h(static_cast<std::size_t>(length * input_emb_.rows));
  gemv::linear_rows(pos_emb_, pos, length, x.data());
  for (std::size_t i = 0; i < x.size(); ++i) x[i] += words[i];  // word + pos_emb(pos), as torch adds them
  gemv::linear_rows(input_emb_, x.data(), length, h.data());
  gru_.run(h.data(), length, sequence, last, source);
}

}  // namespace t2m::textenc
