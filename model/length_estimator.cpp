#include "model/length_estimator.h"

#include "skeleton/error.h"

namespace t2m::lengthest {

void Params::validate(const std::string& source) const {
  front.validate(source);
  mlp.validate(source, 2 * front.gru.hidden);
}

// The front validates itself; the head is given the front's width, so a Params that validates
// builds, and one that does not fails naming the same field as validate().
Estimator::Estimator(const Params& params, const std::string& source)
    : front_(params.front, source), head_(params.mlp, 2 * params.front.gru.hidden, source) {}

std::vector<float> Estimator::logits(const float* words, const float* pos, std::int64_t length,
                                     const std::string& source) const {
  std::vector<float> x(static_cast<std::size_t>(2 * front_.hidden()));
  front_.run(words, pos, length, nullptr, x.data(), source);
  std::vector<float> out(static_cast<std::size_t>(head_.outputs()));
  head_.run(x.data(), out.data());
  return out;
}

}  // namespace t2m::lengthest
