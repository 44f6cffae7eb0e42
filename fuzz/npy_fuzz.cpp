// .npy header and data through the readers the program uses: read_npy (statistics, word vectors),
// read_features_npy / read_joints_npy (motions) and load_motion (the CLI's and viewer's entry
// point, which also sniffs the form from the header and recovers joints from features).
#include <cstdint>

#include "fuzz/fuzz_input.h"
#include "skeleton/error.h"
#include "skeleton/motion_file.h"
#include "skeleton/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = t2m::fuzz::write_input("input.npy", t2m::fuzz::as_text(data, size));
  try {
    t2m::NpyArray a = t2m::read_npy(path);
    std::size_t n = 1;
    for (std::size_t d : a.shape) n *= d;
    if (n != a.size()) __builtin_trap();  // the element count must agree with the shape
  } catch (const t2m::Error&) {
  }
  try {
    t2m::read_features_npy(path);
  } catch (const t2m::Error&) {
  }
  try {
    t2m::read_joints_npy(path);
  } catch (const t2m::Error&) {
  }
  try {
    t2m::load_motion(path);
  } catch (const t2m::Error&) {
  }
  return 0;
}
