#include "model/text/wordnet_lexicon.h"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <utility>

#include "skeleton/error.h"

namespace t2m::text {
namespace {

constexpr std::array<const char*, kWordClassCount> kFileSuffix = {"noun", "verb", "adj", "adv"};
constexpr std::array<char, kWordClassCount> kIndexPos = {'n', 'v', 'a', 'r'};

using Rule = std::pair<std::string_view, std::string_view>;

// WordNet morphy's detachment rules, in the order spaCy 2.x applies them (lemma_rules of
// spacy-lookups-data, which are the same suffix pairs).
const std::vector<Rule>& rules(WordClass c) {
  static const std::vector<Rule> noun = {{"s", ""},    {"ses", "s"}, {"ves", "f"},
                                         {"xes", "x"}, {"zes", "z"}, {"ches", "ch"},
                                         {"shes", "sh"}, {"men", "man"}, {"ies", "y"}};
  static const std::vector<Rule> verb = {{"s", ""},  {"ies", "y"}, {"es", "e"},  {"es", ""},
                                         {"ed", "e"}, {"ed", ""},  {"ing", "e"}, {"ing", ""}};
  static const std::vector<Rule> adj = {{"er", ""}, {"est", ""}, {"er", "e"}, {"est", "e"}};
  static const std::vector<Rule> none;
  switch (c) {
    case WordClass::Noun: return noun;
    case WordClass::Verb: return verb;
    case WordClass::Adj: return adj;
    case WordClass::Adv: return none;
  }
  return none;
}

bool ends_with(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

// The whole file in one read; its lines are then taken as views. (A getline and an istringstream per
// line took 50 ms for the 190 k lines, a quarter of `t2m sample`'s start.)
std::string read_or_fail(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in)
    fail(path.string(), "", "cannot open the WordNet file (install Debian's wordnet-base or "
                            "point WordNetConfig::dir at a WordNet 3.0 dict folder)");
  const std::streamoff size = in.tellg();
  std::string text(size > 0 ? static_cast<std::size_t>(size) : 0, '\0');
  in.seekg(0);
  if (size < 0 || !in.read(text.data(), static_cast<std::streamsize>(text.size())))
    fail(path.string(), "", "cannot read the WordNet file");
  return text;
}

// Calls f(line, line number from 1) for each '\n'-separated line, without its '\n'.
template <typename F>
void for_each_line(std::string_view text, F&& f) {
  std::size_t line_no = 0;
  while (!text.empty()) {
    const std::size_t end = text.find('\n');
    f(text.substr(0, end), ++line_no);
    if (end == std::string_view::npos) break;
    text.remove_prefix(end + 1);
  }
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// The next whitespace-separated field of `rest` (as operator>> reads a string), empty at the end.
std::string_view next_field(std::string_view& rest) {
  std::size_t begin = 0;
  while (begin < rest.size() && is_space(rest[begin])) ++begin;
  std::size_t end = begin;
  while (end < rest.size() && !is_space(rest[end])) ++end;
  const std::string_view field = rest.substr(begin, end - begin);
  rest.remove_prefix(end);
  return field;
}

bool parse_long(std::string_view field, long& out) {
  const auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), out);
  return !field.empty() && ec == std::errc() && ptr == field.data() + field.size();
}

// Only single lower-case words matter to the tagger; multi-word lemmas (with '_') are skipped.
bool single_word(std::string_view lemma) {
  return lemma.find('_') == std::string_view::npos;
}

}  // namespace

WordNetLexicon WordNetLexicon::load(const WordNetConfig& config) {
  WordNetLexicon lex;
  lex.dir_ = config.dir;
  if (!std::filesystem::is_directory(config.dir))
    fail(config.dir.string(), "", "WordNet folder not found (install Debian's wordnet-base or set "
                                  "the WordNet path)");
  for (int ci = 0; ci < kWordClassCount; ++ci) {
    ClassTables& t = lex.tables_[ci];
    const auto index_path = config.dir / (std::string("index.") + kFileSuffix[ci]);
    for_each_line(read_or_fail(index_path), [&](std::string_view line, std::size_t line_no) {
      if (line.empty() || line[0] == ' ') return;  // the licence header lines start with spaces
      std::string_view rest = line;
      const std::string_view lemma = next_field(rest);
      const std::string_view pos = next_field(rest);
      if (pos.size() != 1 || pos[0] != kIndexPos[ci])
        fail(index_path.string(), "line " + std::to_string(line_no),
             "expected '<lemma> " + std::string(1, kIndexPos[ci]) + " ...', got '" + std::string(line) + "'");
      if (single_word(lemma)) t.lemmas.emplace(lemma);
    });
    if (t.lemmas.empty()) fail(index_path.string(), "", "no lemmas in the index file");

    const auto exc_path = config.dir / (std::string(kFileSuffix[ci]) + ".exc");
    for_each_line(read_or_fail(exc_path), [&](std::string_view line, std::size_t line_no) {
      std::string_view rest = line;
      const std::string_view form = next_field(rest);
      if (form.empty()) return;
      std::string_view base = next_field(rest);
      if (base.empty())
        fail(exc_path.string(), "line " + std::to_string(line_no),
             "expected '<inflected form> <base form>...', got '" + std::string(line) + "'");
      for (; !base.empty(); base = next_field(rest))
        if (single_word(base)) t.exceptions[std::string(form)].emplace_back(base);
    });
  }

  const auto cnt_path = config.dir / "cntlist.rev";
  for_each_line(read_or_fail(cnt_path), [&](std::string_view line, std::size_t line_no) {
    // "<lemma>%<ss_type>:<lex_filenum>:<lex_id>:<head>:<head_id> <sense_number> <tag_cnt>"
    std::string_view rest = line;
    const std::string_view key = next_field(rest);
    if (key.empty()) return;
    long sense = 0, count = 0;
    const auto pct = key.find('%');
    if (!parse_long(next_field(rest), sense) || !parse_long(next_field(rest), count) ||
        pct == std::string_view::npos || pct + 1 >= key.size())
      fail(cnt_path.string(), "line " + std::to_string(line_no),
           "expected '<sense key> <sense number> <count>', got '" + std::string(line) + "'");
    const std::string_view lemma = key.substr(0, pct);
    if (!single_word(lemma)) return;
    int ci = -1;
    switch (key[pct + 1]) {
      case '1': ci = 0; break;
      case '2': ci = 1; break;
      case '3': case '5': ci = 2; break;  // 5 = adjective satellite
      case '4': ci = 3; break;
      default:
        fail(cnt_path.string(), "line " + std::to_string(line_no),
             "unknown synset type in sense key '" + std::string(key) + "'");
    }
    lex.tables_[ci].frequency[std::string(lemma)] += static_cast<int>(count);
  });
  return lex;
}

bool WordNetLexicon::is_lemma(std::string_view lemma, WordClass c) const {
  return tables_[static_cast<int>(c)].lemmas.count(std::string(lemma)) > 0;
}

const std::vector<std::string>& WordNetLexicon::exceptions(std::string_view word, WordClass c) const {
  static const std::vector<std::string> none;
  const auto& exc = tables_[static_cast<int>(c)].exceptions;
  const auto it = exc.find(std::string(word));
  return it == exc.end() ? none : it->second;
}

std::vector<std::string> WordNetLexicon::inflection_bases(std::string_view word, WordClass c) const {
  std::vector<std::string> out;
  auto add = [&](const std::string& form) {
    if (form != word && std::find(out.begin(), out.end(), form) == out.end()) out.push_back(form);
  };
  for (const auto& base : exceptions(word, c)) add(base);
  for (const auto& [old_suffix, new_suffix] : rules(c)) {
    if (word.size() <= old_suffix.size() || !ends_with(word, old_suffix)) continue;
    std::string form(word.substr(0, word.size() - old_suffix.size()));
    form += new_suffix;
    if (is_lemma(form, c)) add(form);
  }
  return out;
}

int WordNetLexicon::frequency(std::string_view lemma, WordClass c) const {
  const auto& freq = tables_[static_cast<int>(c)].frequency;
  const auto it = freq.find(std::string(lemma));
  return it == freq.end() ? 0 : it->second;
}

std::vector<std::string> WordNetLexicon::lemma_candidates(std::string_view word, WordClass c) const {
  std::vector<std::string> forms, oov_forms;
  for (const auto& [old_suffix, new_suffix] : rules(c)) {
    if (!ends_with(word, old_suffix)) continue;
    std::string form(word.substr(0, word.size() - old_suffix.size()));
    if (form.empty()) continue;  // spaCy skips rules that would eat the whole word
    form += new_suffix;
    auto& target = is_lemma(form, c) ? forms : oov_forms;
    if (std::find(target.begin(), target.end(), form) == target.end()) target.push_back(form);
  }
  for (const auto& base : exceptions(word, c))
    if (std::find(forms.begin(), forms.end(), base) == forms.end()) forms.insert(forms.begin(), base);
  // spaCy uses the out-of-index rule results only when no form is in the index.
  forms.insert(forms.end(), oov_forms.begin(), oov_forms.end());
  if (forms.empty()) forms.emplace_back(word);
  return forms;
}

std::string WordNetLexicon::lemmatize(std::string_view word, WordClass c) const {
  return lemma_candidates(word, c).front();
}

}  // namespace t2m::text
