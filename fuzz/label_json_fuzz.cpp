// A Bandai-Namco clip label ({"content": i, "style": j}) against the real cfg lists of dataset-1
// (a small copy of their shape when the shared data is absent), and the file-name parse.
#include <cstdint>
#include <filesystem>
#include <string>

#include "fuzz/fuzz_input.h"
#include "model/dataset/labels.h"
#include "skeleton/error.h"

namespace {

const t2m::dataset::LabelNames& names() {
  static const t2m::dataset::LabelNames n = [] {
    const std::filesystem::path real = std::filesystem::path(T2M_SHARED_DIR) / "data/bandai-namco/dataset-1";
    if (std::filesystem::is_directory(real / "cfg")) return t2m::dataset::read_label_names(real);
    t2m::dataset::LabelNames small;
    small.dataset = "dataset-1";
    small.content = {"walk", "run", "walk-left"};
    small.style = {"normal", "happy"};
    return small;
  }();
  return n;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(t2m::fuzz::as_text(data, size));
  try {
    const auto label = t2m::dataset::read_clip_label_json(t2m::fuzz::write_input("label.json", text), names());
    if (label.content.empty() || label.style.empty()) __builtin_trap();
  } catch (const t2m::Error&) {
  }
  try {
    t2m::dataset::parse_clip_name(text, names());
  } catch (const t2m::Error&) {
  }
  return 0;
}
