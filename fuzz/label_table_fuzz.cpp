// The generic CSV label table (file,caption[,start,end]) through read_label_table and the
// builder's scan of it (rows grouped into takes; missing files skipped with a reason).
#include <cstdint>

#include "fuzz/fuzz_input.h"
#include "model/dataset/labels.h"
#include "model/dataset/sources.h"
#include "skeleton/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = t2m::fuzz::write_input("labels.csv", t2m::fuzz::as_text(data, size));
  try {
    for (const auto& row : t2m::dataset::read_label_table(path))
      if (row.line <= 0) __builtin_trap();
  } catch (const t2m::Error&) {
  }
  try {
    t2m::dataset::scan_label_table(path);
  } catch (const t2m::Error&) {
  }
  return 0;
}
