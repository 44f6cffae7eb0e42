// The cfg label lists of a Bandai-Namco dataset (content_label.txt, style_label.txt: one
// "dataset-N_label" per line), the input holding both split at a "--8<--" line, then a label
// and a clip name read against whatever lists were accepted.
#include <cstdint>
#include <filesystem>

#include "fuzz/fuzz_input.h"
#include "model/dataset/labels.h"
#include "skeleton/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto parts = t2m::fuzz::split_parts(t2m::fuzz::as_text(data, size), 2);
  const std::filesystem::path dir = t2m::fuzz::scratch_dir() / "dataset";
  std::filesystem::create_directories(dir / "cfg");
  t2m::fuzz::write_input("dataset/cfg/content_label.txt", parts[0]);
  t2m::fuzz::write_input("dataset/cfg/style_label.txt", parts[1]);
  try {
    const t2m::dataset::LabelNames n = t2m::dataset::read_label_names(dir);
    if (n.content.empty() || n.style.empty()) return 0;
    try {
      t2m::dataset::parse_clip_label_json("{\"content\": 0, \"style\": " + std::to_string(n.style.size() - 1) + "}", n,
                                          "label.json");
    } catch (const t2m::Error&) {
    }
    t2m::dataset::parse_clip_name(n.dataset + "_" + n.content.front() + "_" + n.style.back() + "_001", n);
  } catch (const t2m::Error&) {
  }
  return 0;
}
