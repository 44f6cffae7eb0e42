// Prompt files for `t2m sample --prompts FILE`: one `text#frames` or `text#NA` per line (MoMask's
// format), and timelines in the same grammar. Torch-free so the fuzzer and the tests read them
// through the same code as the program.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace t2m::text {

// A length as the user wrote it: "64" (frames), "3.2s" or "3.2 s" (seconds); spaces anywhere are
// ignored. The same grammar and messages as `t2m sample --length` (sampler::parse_length), kept
// free of the sampler so it needs no libtorch; the range check needs the bundle's fps and stays
// in the sampler (resolve_length_frames).
struct PromptLength {
  double value = 0.0;
  bool seconds = false;
};
// Throws t2m::Error naming `source` for anything else (not a number, infinite, fractional frames).
PromptLength parse_prompt_length(const std::string& text, const std::string& source);

struct Prompt {
  std::string text;                    // everything before the line's last '#' (the whole line without one)
  std::optional<PromptLength> length;  // unset: no '#', an empty length or NA/na (the sampler draws one)
  std::string where;                   // "FILE: line N", for messages about this prompt
};

// Reads every prompt of `path`. Lines holding only spaces and tabs are skipped; a '\r' before the
// newline is dropped. Throws t2m::Error naming the file (and the line) when the file cannot be
// opened, a line has no text before its '#', a length does not parse, or there is no prompt.
std::vector<Prompt> read_prompt_file(const std::filesystem::path& path);

// Timelines for `t2m sample|render --timeline FILE`: the same grammar, one segment a line, in order
// (`text#3.2s`, `text#64`, `text#NA`). Throws as read_prompt_file does, naming the file and line;
// a file without a segment is an error of its own.
std::vector<Prompt> read_timeline_file(const std::filesystem::path& path);

}  // namespace t2m::text
