// bundle.json (the manifest of a downloaded model bundle) through info_from_json, the parser
// load_bundle runs first, and what it accepts written back with info_to_json and parsed again.
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz/fuzz_input.h"
#include "model/bundle.h"
#include "skeleton/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(t2m::fuzz::as_text(data, size));
  try {
    std::vector<std::string> errors;
    const t2m::bundle::BundleInfo info = t2m::bundle::info_from_json(text, "bundle.json", errors);
    if (errors.empty()) {
      std::vector<std::string> again;
      t2m::bundle::info_from_json(t2m::bundle::info_to_json(info), "bundle.json (rewritten)", again);
      if (!again.empty()) __builtin_trap();  // what was accepted must survive a round trip
    }
  } catch (const t2m::Error&) {
  }
  return 0;
}
