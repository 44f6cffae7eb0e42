// One line of a HumanML3D texts/<id>.txt file: `caption#tokens#from#to` (docs/official_t2m.md §5.2), tokens
// being space-separated `word/UPOS`, from/to seconds (both 0: the caption describes the whole
// clip, which is what this builder writes: long takes become separate ids instead of timed
// sub-segments).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace t2m::dataset {

struct TextLine {
  std::string caption;
  std::string tokens;  // "a/DET man/NOUN walk/VERB forward/ADV"
  double from = 0.0, to = 0.0;
};

// Throws t2m::Error if the caption contains '#' or a newline, or a token is not `word/TAG`.
std::string format_text_line(const TextLine& line);
// Parses one line; NaN times become 0 as the official loader does. Throws naming path and line.
TextLine parse_text_line(const std::string& line, const std::filesystem::path& path, int line_no);
std::vector<TextLine> read_text_file(const std::filesystem::path& path);

}  // namespace t2m::dataset
