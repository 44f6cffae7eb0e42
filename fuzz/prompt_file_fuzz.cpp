// The prompt file of `t2m sample --prompts` (`text#frames` / `text#NA` per line) through
// read_prompt_file, checking what it promises of every prompt it returns.
#include <cmath>
#include <cstdint>
#include <string>

#include "fuzz/fuzz_input.h"
#include "model/text/prompt_file.h"
#include "skeleton/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = t2m::fuzz::write_input("prompts.txt", t2m::fuzz::as_text(data, size));
  try {
    const auto prompts = t2m::text::read_prompt_file(path);
    if (prompts.empty()) __builtin_trap();  // an empty file is an error, never an empty list
    for (const auto& p : prompts) {
      if (p.text.find_first_not_of(" \t") == std::string::npos) __builtin_trap();
      if (p.text.find('\n') != std::string::npos) __builtin_trap();
      if (p.where.rfind(path.string() + ": line ", 0) != 0) __builtin_trap();
      if (p.length && (!std::isfinite(p.length->value) ||
                       (!p.length->seconds && p.length->value != std::floor(p.length->value))))
        __builtin_trap();
    }
  } catch (const t2m::Error&) {
  }
  return 0;
}
