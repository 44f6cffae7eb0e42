// bundle.json (the manifest of a downloaded model bundle) through info_from_json, the parser
// load_bundle runs first, and what it accepts written back with info_to_json and parsed again.
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz/fuzz_input.h"
#include "model/bundle.h"
#include "skeleton/error.h"

// bundle.cpp's check_bundle also compares the weights against the torch modules
// (bundle_weights.cpp, libtorch). The fuzz build stays torch-free and never calls check_bundle,
// so the symbol is satisfied here by a definition that refuses. (The regression test links the
// real model library instead.)
#ifdef T2M_FUZZ_BUNDLE_SHIM
namespace t2m::bundle {
std::vector<ExpectedTensor> expected_weights(const nets::NetConfig&, const std::vector<Component>&) {
  fail("", "expected_weights", "not available in the torch-free fuzz build");
}
}  // namespace t2m::bundle
#endif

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
