#include "model/text/wordnet_lexicon.h"

#include <algorithm>
#include <fstream>
#include <sstream>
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

std::ifstream open_or_fail(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in)
    fail(path.string(), "", "cannot open the WordNet file (install Debian's wordnet-base or "
                            "point WordNetConfig::dir at a WordNet 3.0 dict folder)");
  return in;
}

// Only single lower-case words matter to the tagger; multi-word lemmas (with '_') are skipped.
bool single_word(const std::string& lemma) {
  return lemma.find('_') == std::string::npos;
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
    std::ifstream index = open_or_fail(index_path);
    std::string line;
    std::size_t line_no = 0;
    while (std::getline(index, line)) {
      ++line_no;
      if (line.empty() || line[0] == ' ') continue;  // the licence header lines start with spaces
      std::istringstream fields(line);
      std::string lemma, pos;
      fields >> lemma >> pos;
      if (pos.size() != 1 || pos[0] != kIndexPos[ci])
        fail(index_path.string(), "line " + std::to_string(line_no),
             "expected '<lemma> " + std::string(1, kIndexPos[ci]) + " ...', got '" + line + "'");
      if (single_word(lemma)) t.lemmas.insert(std::move(lemma));
    }
    if (t.lemmas.empty()) fail(index_path.string(), "", "no lemmas in the index file");

    const auto exc_path = config.dir / (std::string(kFileSuffix[ci]) + ".exc");
    std::ifstream exc = open_or_fail(exc_path);
    line_no = 0;
    while (std::getline(exc, line)) {
      ++line_no;
      std::istringstream fields(line);
      std::string form, base;
      if (!(fields >> form)) continue;
      if (!(fields >> base))
        fail(exc_path.string(), "line " + std::to_string(line_no),
             "expected '<inflected form> <base form>...', got '" + line + "'");
      do {
        if (single_word(base)) t.exceptions[form].push_back(base);
      } while (fields >> base);
    }
  }

  const auto cnt_path = config.dir / "cntlist.rev";
  std::ifstream cnt = open_or_fail(cnt_path);
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(cnt, line)) {
    ++line_no;
    // "<lemma>%<ss_type>:<lex_filenum>:<lex_id>:<head>:<head_id> <sense_number> <tag_cnt>"
    std::istringstream fields(line);
    std::string key;
    long sense = 0, count = 0;
    if (!(fields >> key)) continue;
    const auto pct = key.find('%');
    if (!(fields >> sense >> count) || pct == std::string::npos || pct + 1 >= key.size())
      fail(cnt_path.string(), "line " + std::to_string(line_no),
           "expected '<sense key> <sense number> <count>', got '" + line + "'");
    const std::string lemma = key.substr(0, pct);
    if (!single_word(lemma)) continue;
    int ci = -1;
    switch (key[pct + 1]) {
      case '1': ci = 0; break;
      case '2': ci = 1; break;
      case '3': case '5': ci = 2; break;  // 5 = adjective satellite
      case '4': ci = 3; break;
      default:
        fail(cnt_path.string(), "line " + std::to_string(line_no),
             "unknown synset type in sense key '" + key + "'");
    }
    lex.tables_[ci].frequency[lemma] += static_cast<int>(count);
  }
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
