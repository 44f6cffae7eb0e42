#include "model/dataset/text_lines.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "skeleton/error.h"

namespace t2m::dataset {
namespace {

std::string seconds(double s) {
  char buf[32];
  // "0.0" like the official files; other times with the precision they need.
  if (s == std::floor(s)) std::snprintf(buf, sizeof buf, "%.1f", s);
  else std::snprintf(buf, sizeof buf, "%g", s);
  return buf;
}

void check_tokens(const std::string& tokens, const std::string& path, const std::string& where) {
  std::istringstream ss(tokens);
  std::string tok;
  while (ss >> tok) {
    const auto slash = tok.find('/');
    if (slash == std::string::npos || slash == 0 || slash + 1 == tok.size())
      fail(path, where, "token '" + tok + "' is not word/TAG");
  }
}

}  // namespace

std::string format_text_line(const TextLine& line) {
  if (line.caption.empty()) fail("", "caption", "empty");
  if (line.caption.find_first_of("#\n\r") != std::string::npos)
    fail("", "caption", "contains '#' or a line break: '" + line.caption + "'");
  if (line.tokens.find_first_of("#\n\r") != std::string::npos) fail("", "tokens", "contains '#' or a line break");
  check_tokens(line.tokens, "", "tokens");
  return line.caption + "#" + line.tokens + "#" + seconds(line.from) + "#" + seconds(line.to);
}

TextLine parse_text_line(const std::string& raw, const std::filesystem::path& path, int line_no) {
  const std::string where = "line " + std::to_string(line_no);
  std::vector<std::string> parts(1);
  for (char c : raw) {
    if (c == '#') parts.emplace_back();
    else if (c != '\r' && c != '\n') parts.back() += c;
  }
  if (parts.size() != 4)
    fail(path.string(), where, "expected caption#tokens#from#to, got " + std::to_string(parts.size()) + " fields");
  TextLine t;
  t.caption = parts[0];
  t.tokens = parts[1];
  if (t.caption.empty()) fail(path.string(), where + ": caption", "empty");
  check_tokens(t.tokens, path.string(), where + ": tokens");
  const auto number = [&](const std::string& s, const char* field) {
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size()) fail(path.string(), where + ": " + field, "not a number: '" + s + "'");
    return std::isnan(v) ? 0.0 : v;
  };
  t.from = number(parts[2], "from");
  t.to = number(parts[3], "to");
  return t;
}

std::vector<TextLine> read_text_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) fail(path.string(), "", "cannot open");
  std::vector<TextLine> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line == "\r") continue;
    out.push_back(parse_text_line(line, path, n));
  }
  return out;
}

}  // namespace t2m::dataset
