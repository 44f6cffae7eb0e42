#include "model/text/word_splitter.h"

#include <algorithm>
#include <array>
#include <unordered_map>

#include "skeleton/error.h"

namespace t2m::text {
namespace {

// Decodes the code point at s[i] (valid UTF-8 assumed), advancing i.
char32_t next_code_point(std::string_view s, std::size_t& i) {
  const auto b0 = static_cast<unsigned char>(s[i]);
  if (b0 < 0x80) { ++i; return b0; }
  const int len = b0 >= 0xF0 ? 4 : b0 >= 0xE0 ? 3 : 2;
  char32_t cp = b0 & (0x3F >> (len - 1));
  for (int k = 1; k < len; ++k) cp = (cp << 6) | (static_cast<unsigned char>(s[i + k]) & 0x3F);
  i += len;
  return cp;
}

bool is_letter(char32_t c) {
  if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z')) return true;
  if (c == 0xAA || c == 0xB5 || c == 0xBA) return true;
  if (c >= 0xC0 && c <= 0x2C1) return c != 0xD7 && c != 0xF7;
  if (c >= 0x370 && c <= 0x3FF) return c != 0x37E && c != 0x387 && c != 0x375;
  if (c >= 0x400 && c <= 0x52F) return !(c >= 0x482 && c <= 0x489);
  return false;
}

bool is_digit(char32_t c) { return c >= '0' && c <= '9'; }

// Punctuation and quotes spaCy peels off either end of a token (LIST_PUNCT + LIST_QUOTES +
// dashes), as code points.
bool is_edge_punct(char32_t c) {
  static const std::u32string set =
      U"\u2026,:;!?\u00BF\u061F\u00A1()[]{}<>_#*&\u3002\uFF1F\uFF01\uFF0C\u3001\uFF1B\uFF1A\uFF5E"
      U"\u00B7\u0964\u060C\u06D4\u061B\u066A'\"\u201D\u201C`\u2018\u00B4\u2019\u201A\u201E\u00BB"
      U"\u00AB\u300C\u300D\u300E\u300F\uFF08\uFF09\u3014\u3015\u3010\u3011\u300A\u300B\u3008\u3009"
      U"\u2014\u2013~";
  return set.find(c) != std::u32string::npos;
}

bool is_prefix_only(char32_t c) {  // also allowed in front: § % = + $ (currency)
  return c == U'\u00A7' || c == '%' || c == '=' || c == '+' || c == '$' || c == U'\u00A3' ||
         c == U'\u20AC' || c == U'\u00A5';
}

struct Cp {
  char32_t c;
  std::size_t begin, end;  // byte range
};

std::vector<Cp> code_points(std::string_view s) {
  std::vector<Cp> out;
  for (std::size_t i = 0; i < s.size();) {
    const std::size_t b = i;
    const char32_t c = next_code_point(s, i);
    out.push_back({c, b, i});
  }
  return out;
}

bool is_apostrophe(char32_t c) { return c == '\'' || c == U'\u2019'; }

// Contractions written without the apostrophe that spaCy's exceptions split.
const std::unordered_map<std::string, std::pair<std::size_t, std::size_t>>& bare_contractions() {
  // value: (length of the first piece, unused)
  static const std::unordered_map<std::string, std::pair<std::size_t, std::size_t>> table = {
      {"dont", {2, 0}},   {"doesnt", {4, 0}},  {"didnt", {3, 0}},    {"isnt", {2, 0}},
      {"arent", {3, 0}},  {"wasnt", {3, 0}},   {"werent", {4, 0}},   {"cant", {2, 0}},
      {"couldnt", {5, 0}}, {"shouldnt", {6, 0}}, {"wouldnt", {5, 0}}, {"hasnt", {3, 0}},
      {"havent", {4, 0}}, {"hadnt", {3, 0}},   {"cannot", {3, 0}},   {"gonna", {3, 0}},
      {"gotta", {3, 0}},  {"wanna", {3, 0}}};
  return table;
}

bool is_unit(std::string_view s) {
  static const std::array<std::string_view, 22> units = {
      "km", "m", "dm", "cm", "mm", "ha", "nm", "yd", "in", "ft", "kg", "g",
      "mg", "t", "lb", "oz", "mph", "kmh", "mb", "kb", "gb", "s"};
  return std::find(units.begin(), units.end(), s) != units.end();
}

class Splitter {
 public:
  Splitter(std::string_view text, std::vector<TextPiece>& out) : text_(text), out_(out) {}

  void chunk(std::size_t begin, std::size_t end) {
    std::vector<Cp> cps = code_points(text_.substr(begin, end - begin));
    for (auto& cp : cps) { cp.begin += begin; cp.end += begin; }
    std::size_t lo = 0, hi = cps.size();
    std::vector<std::pair<std::size_t, std::size_t>> suffixes;  // byte ranges, outermost first
    while (lo < hi) {
      if (hi - lo == 1 || is_clitic(cps, lo, hi)) break;
      const char32_t first = cps[lo].c;
      if (first == '.' && cps[lo + 1].c == '.') {  // an ellipsis in front comes off whole
        std::size_t k = lo;
        while (k < hi && cps[k].c == '.') ++k;
        if (k == hi) break;
        emit(cps[lo].begin, cps[k - 1].end);
        lo = k;
        continue;
      }
      if (is_edge_punct(first) || (is_prefix_only(first) && !(first == '+' && is_digit(cps[lo + 1].c)))) {
        emit(cps[lo].begin, cps[lo].end);
        ++lo;
        continue;
      }
      // "'s" possessive / clitic at the end.
      if (hi - lo > 2 && is_apostrophe(cps[hi - 2].c) && (cps[hi - 1].c == 's' || cps[hi - 1].c == 'S')) {
        suffixes.push_back({cps[hi - 2].begin, cps[hi - 1].end});
        hi -= 2;
        continue;
      }
      const char32_t last = cps[hi - 1].c;
      if (is_edge_punct(last) || last == '%') {
        suffixes.push_back({cps[hi - 1].begin, cps[hi - 1].end});
        --hi;
        continue;
      }
      if (last == '.') {
        const char32_t before = cps[hi - 2].c;
        if (is_digit(before) || (before >= 'a' && before <= 'z') || before >= 0x80 ||
            is_edge_punct(before) || before == '.') {
          // "..." comes off as one piece.
          std::size_t k = hi - 1;
          while (k > lo && cps[k - 1].c == '.') --k;
          if (k == lo) break;
          suffixes.push_back({cps[k].begin, cps[hi - 1].end});
          hi = k;
          continue;
        }
      }
      break;
    }
    if (lo < hi) middle(std::vector<Cp>(cps.begin() + lo, cps.begin() + hi));
    for (auto it = suffixes.rbegin(); it != suffixes.rend(); ++it) emit(it->first, it->second);
  }

 private:
  void emit(std::size_t begin, std::size_t end) {
    if (end > begin) out_.push_back({std::string(text_.substr(begin, end - begin)), begin});
  }

  // "'s", "n't", "'ll" ... standing alone stay one token (spaCy's exceptions).
  bool is_clitic(const std::vector<Cp>& cps, std::size_t lo, std::size_t hi) const {
    const std::string s = lower_case(text_.substr(cps[lo].begin, cps[hi - 1].end - cps[lo].begin));
    for (const char* a : {"'", "\xE2\x80\x99"})
      for (const char* tail : {"s", "m", "d", "ll", "re", "ve"})
        if (s == std::string(a) + tail) return true;
    return s == "n't" || s == "n\xE2\x80\x99t";
  }

  // The core of a chunk: contractions, then infixes.
  void middle(const std::vector<Cp>& cps) {
    const std::size_t n = cps.size();
    const std::size_t begin = cps.front().begin, end = cps.back().end;
    if (std::all_of(cps.begin(), cps.end(), [](const Cp& c) { return c.c == '.'; })) {
      emit(begin, end);
      return;
    }
    const std::string word = lower_case(text_.substr(begin, end - begin));
    auto all_letters = [&](std::size_t a, std::size_t b) {
      for (std::size_t k = a; k < b; ++k)
        if (!is_letter(cps[k].c)) return false;
      return b > a;
    };
    // Xn't
    if (n > 3 && (cps[n - 1].c == 't' || cps[n - 1].c == 'T') && is_apostrophe(cps[n - 2].c) &&
        (cps[n - 3].c == 'n' || cps[n - 3].c == 'N') && all_letters(0, n - 3)) {
      emit(begin, cps[n - 3].begin);
      emit(cps[n - 3].begin, end);
      return;
    }
    // X'll X're X've X'm X'd
    for (std::size_t k = 1; k + 1 < n; ++k) {
      if (!is_apostrophe(cps[k].c)) continue;
      const std::string tail = lower_case(text_.substr(cps[k + 1].begin, end - cps[k + 1].begin));
      if ((tail == "ll" || tail == "re" || tail == "ve" || tail == "m" || tail == "d") && all_letters(0, k)) {
        emit(begin, cps[k].begin);
        emit(cps[k].begin, end);
        return;
      }
    }
    if (const auto it = bare_contractions().find(word); it != bare_contractions().end()) {
      const std::size_t cut = cps[it->second.first].begin;
      emit(begin, cut);
      emit(cut, end);
      return;
    }
    // 10m, 2.5kg: a number followed by a unit.
    std::size_t d = 0;
    while (d < n && (is_digit(cps[d].c) || (d > 0 && cps[d].c == '.'))) ++d;
    if (d > 0 && d < n && is_unit(lower_case(text_.substr(cps[d].begin, end - cps[d].begin)))) {
      emit(begin, cps[d].begin);
      emit(cps[d].begin, end);
      return;
    }
    // Infixes.
    std::size_t start = 0;
    for (std::size_t k = 1; k + 1 < n; ++k) {
      const char32_t c = cps[k].c;
      const bool letter_before = is_letter(cps[k - 1].c);
      const bool letter_after = is_letter(cps[k + 1].c);
      std::size_t width = 0;
      if (c == '.' && cps[k + 1].c == '.') {
        width = 1;
        while (k + width < n && cps[k + width].c == '.') ++width;
      } else if (c == U'\u2026') {
        width = 1;
      } else if ((c == ',' || c == U'\u2013' || c == U'\u2014' || c == '~') && letter_before && letter_after) {
        width = 1;
      } else if ((c == ':' || c == '<' || c == '>' || c == '=' || c == '/') &&
                 (letter_before || is_digit(cps[k - 1].c)) && letter_after) {
        width = 1;
      }
      if (width == 0) continue;
      if (k > start) emit(cps[start].begin, cps[k].begin);
      emit(cps[k].begin, cps[k + width - 1].end);
      start = k + width;
      k = start - 1;
    }
    if (start < n) emit(cps[start].begin, end);
  }

  std::string_view text_;
  std::vector<TextPiece>& out_;
};

bool is_space(unsigned char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
}

}  // namespace

void require_utf8(std::string_view s, const std::string& source) {
  for (std::size_t i = 0; i < s.size();) {
    const auto b0 = static_cast<unsigned char>(s[i]);
    int len = 0;
    char32_t min = 0;
    if (b0 < 0x80) { ++i; continue; }
    if ((b0 & 0xE0) == 0xC0) { len = 2; min = 0x80; }
    else if ((b0 & 0xF0) == 0xE0) { len = 3; min = 0x800; }
    else if ((b0 & 0xF8) == 0xF0) { len = 4; min = 0x10000; }
    bool ok = len > 0 && i + len <= s.size();
    char32_t cp = ok ? (b0 & (0x3F >> (len - 1))) : 0;
    for (int k = 1; ok && k < len; ++k) {
      const auto b = static_cast<unsigned char>(s[i + k]);
      ok = (b & 0xC0) == 0x80;
      cp = (cp << 6) | (b & 0x3F);
    }
    ok = ok && cp >= min && cp <= 0x10FFFF && !(cp >= 0xD800 && cp <= 0xDFFF);
    if (!ok)
      fail(source, "byte " + std::to_string(i),
           "invalid UTF-8 sequence (the caption must be UTF-8 text)");
    i += len;
  }
}

std::vector<TextPiece> split_words(std::string_view text) {
  std::vector<TextPiece> out;
  Splitter splitter(text, out);
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && is_space(static_cast<unsigned char>(text[i]))) ++i;
    const std::size_t b = i;
    while (i < text.size() && !is_space(static_cast<unsigned char>(text[i]))) ++i;
    if (i > b) splitter.chunk(b, i);
  }
  return out;
}

bool is_alphabetic(std::string_view token) {
  if (token.empty()) return false;
  for (std::size_t i = 0; i < token.size();)
    if (!is_letter(next_code_point(token, i))) return false;
  return true;
}

std::string lower_case(std::string_view text) {
  std::string out(text);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto c = static_cast<unsigned char>(out[i]);
    if (c >= 'A' && c <= 'Z') {
      out[i] = static_cast<char>(c + 32);
    } else if (c == 0xC3 && i + 1 < out.size()) {
      // U+00C0..U+00DE (not U+00D7) are C3 80..C3 9E; lower case is +0x20 on the second byte.
      const auto c2 = static_cast<unsigned char>(out[i + 1]);
      if (c2 >= 0x80 && c2 <= 0x9E && c2 != 0x97) out[i + 1] = static_cast<char>(c2 + 0x20);
      ++i;
    }
  }
  return out;
}

}  // namespace t2m::text
