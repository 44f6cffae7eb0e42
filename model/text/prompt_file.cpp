#include "model/text/prompt_file.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <exception>
#include <fstream>

#include "skeleton/error.h"

namespace t2m::text {

PromptLength parse_prompt_length(const std::string& text, const std::string& source) {
  std::string s = text;
  s.erase(std::remove_if(s.begin(), s.end(), [](unsigned char c) { return std::isspace(c); }), s.end());
  PromptLength spec;
  if (!s.empty() && (s.back() == 's' || s.back() == 'S')) {
    spec.seconds = true;
    s.pop_back();
  }
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {  // invalid_argument, or out_of_range for 1e999
    used = 0;
  }
  if (s.empty() || used != s.size() || !std::isfinite(v))
    fail(source, "", "\"" + text + "\" is not a length: give frames (\"64\") or seconds (\"3.2s\")");
  if (!spec.seconds && v != std::floor(v))
    fail(source, "", "\"" + text + "\": a length in frames must be a whole number (or add 's' for seconds)");
  spec.value = v;
  return spec;
}

namespace {

// One reader for prompt files and timelines; `what` names the file's kind and its lines in messages.
std::vector<Prompt> read_lines(const std::filesystem::path& path, const char* file_kind, const char* line_kind,
                               const char* empty) {
  std::ifstream in(path);
  if (!in) fail(path.string(), "", std::string("cannot open the ") + file_kind);
  std::vector<Prompt> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    Prompt p;
    p.where = path.string() + ": line " + std::to_string(n);
    // The last '#' splits: captions may contain '#' themselves, lengths never do.
    const auto hash = line.rfind('#');
    p.text = line.substr(0, hash);
    if (hash != std::string::npos) {
      std::string len = line.substr(hash + 1);
      len.erase(0, len.find_first_not_of(" \t"));
      len.erase(len.find_last_not_of(" \t") + 1);
      if (!len.empty() && len != "NA" && len != "na") p.length = parse_prompt_length(len, p.where);
    }
    if (p.text.find_first_not_of(" \t") == std::string::npos)
      fail(p.where, "", std::string("the ") + line_kind + " has no text");
    out.push_back(std::move(p));
  }
  if (out.empty()) fail(path.string(), "", empty);
  return out;
}

}  // namespace

std::vector<Prompt> read_prompt_file(const std::filesystem::path& path) {
  return read_lines(path, "prompt file", "prompt", "no prompts in the file");
}

std::vector<Prompt> read_timeline_file(const std::filesystem::path& path) {
  return read_lines(path, "timeline file", "segment", "the timeline has no segment (one 'text#length' a line)");
}

}  // namespace t2m::text
