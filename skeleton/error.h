// The one exception type for bad input anywhere in T2M Studio.
// Messages name the file and the field at fault, so the CLI can print them as they are.
#pragma once

#include <stdexcept>
#include <string>

namespace t2m {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "path: field: problem" with the empty parts left out.
inline std::string error_message(const std::string& path, const std::string& field,
                                 const std::string& problem) {
  std::string out;
  if (!path.empty()) out += path + ": ";
  if (!field.empty()) out += field + ": ";
  return out + problem;
}

[[noreturn]] inline void fail(const std::string& path, const std::string& field,
                              const std::string& problem) {
  throw Error(error_message(path, field, problem));
}

}  // namespace t2m
