// For constructors that pack their parameters in member initialisers: the parameters, once their
// validate(source) has passed (it throws t2m::Error naming the field), so no member is built from
// parameters that do not hold together.
#pragma once

#include <string>

namespace t2m {

template <class Params>
const Params& validated(const Params& params, const std::string& source) {
  params.validate(source);
  return params;
}

}  // namespace t2m
