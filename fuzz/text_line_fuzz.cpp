// HumanML3D texts/<id>.txt (`caption#tokens#from#to` per line) through read_text_file, and every
// parsed line written back with format_text_line: what parses must format, or fail cleanly.
#include <cstdint>

#include "fuzz/fuzz_input.h"
#include "model/dataset/text_lines.h"
#include "skeleton/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = t2m::fuzz::write_input("input.txt", t2m::fuzz::as_text(data, size));
  try {
    for (const auto& line : t2m::dataset::read_text_file(path)) {
      try {
        const std::string text = t2m::dataset::format_text_line(line);
        t2m::dataset::parse_text_line(text, path, 1);
      } catch (const t2m::Error&) {
      }
    }
  } catch (const t2m::Error&) {
  }
  return 0;
}
