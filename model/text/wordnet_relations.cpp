#include "model/text/wordnet_relations.h"

#include <algorithm>
#include <sstream>

#include "skeleton/error.h"

namespace t2m::text {
namespace {

constexpr const char* kSuffix[] = {"noun", "verb", "adj", "adv"};

int class_of(const std::string& pos) {
  if (pos == "n") return 0;
  if (pos == "v") return 1;
  if (pos == "a" || pos == "s") return 2;
  if (pos == "r") return 3;
  return -1;
}

// Pointers that stay close to the meaning: hypernym, similar-to (adjective satellites), an adverb's
// adjective ("quickly" -> "quick"), verb groups, derivations ("greeting" -> "greet"). Antonyms, meronyms, domains and the like do not.
bool close_pointer(const std::string& symbol) {
  return symbol == "@" || symbol == "&" || symbol == "\\" || symbol == "$" || symbol == "+";
}

}  // namespace

WordNetRelations WordNetRelations::load(const WordNetRelationsConfig& config) {
  if (config.max_senses < 1) fail("", "max_senses", "must be >= 1");
  WordNetRelations r;
  r.config_ = config;
  const auto& dir = config.wordnet.dir;
  if (!std::filesystem::is_directory(dir))
    fail(dir.string(), "", "WordNet folder not found (install Debian's wordnet-base)");
  for (int c = 0; c < 4; ++c) {
    ClassFiles f;
    f.index = dir / (std::string("index.") + kSuffix[c]);
    f.data = dir / (std::string("data.") + kSuffix[c]);
    std::ifstream in(f.index);
    if (!in) fail(f.index.string(), "", "cannot open the WordNet index");
    std::string line;
    int line_no = 0;
    while (std::getline(in, line)) {
      ++line_no;
      if (line.empty() || line[0] == ' ') continue;  // licence header
      // lemma pos synset_cnt p_cnt [ptr_symbol...] sense_cnt tagsense_cnt synset_offset...
      std::istringstream s(line);
      std::string lemma, pos;
      int synset_cnt = 0, p_cnt = 0;
      if (!(s >> lemma >> pos >> synset_cnt >> p_cnt) || synset_cnt < 1 || p_cnt < 0)
        fail(f.index.string(), "line " + std::to_string(line_no), "malformed index line");
      std::string skip;
      for (int i = 0; i < p_cnt + 2; ++i) s >> skip;
      std::vector<long> offsets;
      for (long o; offsets.size() < static_cast<std::size_t>(synset_cnt) && s >> o;) offsets.push_back(o);
      if (static_cast<int>(offsets.size()) != synset_cnt)
        fail(f.index.string(), "line " + std::to_string(line_no), "fewer synset offsets than synset_cnt");
      f.senses.emplace_back(std::move(lemma), std::move(offsets));
    }
    std::sort(f.senses.begin(), f.senses.end());
    r.data_.emplace_back(f.data);
    if (!r.data_.back()) fail(f.data.string(), "", "cannot open the WordNet data file");
    r.classes_.push_back(std::move(f));
  }
  return r;
}

WordNetRelations::Synset WordNetRelations::read_synset(int cls, long offset) const {
  const auto bad = [&](const char* what) { fail(classes_[cls].data.string(), "offset " + std::to_string(offset), what); };
  std::ifstream& in = data_[cls];
  in.clear();
  in.seekg(offset);
  std::string line;
  if (!std::getline(in, line)) bad("no synset there");
  // synset_offset lex_filenum ss_type w_cnt(hex) word lex_id ... p_cnt ptr(symbol offset pos src/tgt)... | gloss
  std::istringstream s(line);
  long own = -1;
  std::string lex, type, wcnt_hex;
  if (!(s >> own >> lex >> type >> wcnt_hex) || own != offset) bad("malformed synset line");
  Synset out;
  const int w_cnt = static_cast<int>(std::stol(wcnt_hex, nullptr, 16));
  for (int i = 0; i < w_cnt; ++i) {
    std::string word, lex_id;
    if (!(s >> word >> lex_id)) bad("fewer words than w_cnt");
    if (const auto paren = word.find('('); paren != std::string::npos) word.resize(paren);  // "big(a)"
    std::transform(word.begin(), word.end(), word.begin(), [](unsigned char ch) { return std::tolower(ch); });
    out.words.push_back(word);
  }
  int p_cnt = 0;
  if (!(s >> p_cnt)) bad("no pointer count");
  for (int i = 0; i < p_cnt; ++i) {
    Pointer p;
    std::string pos, src_tgt;
    if (!(s >> p.symbol >> p.offset >> pos >> src_tgt) || src_tgt.size() != 4) bad("malformed pointer list");
    p.cls = class_of(pos);
    p.source_word = static_cast<int>(std::stol(src_tgt.substr(0, 2), nullptr, 16));
    p.target_word = static_cast<int>(std::stol(src_tgt.substr(2, 2), nullptr, 16));
    if (p.cls >= 0) out.pointers.push_back(std::move(p));
  }
  return out;
}

std::vector<std::string> WordNetRelations::related(std::string_view lemma) const {
  std::vector<std::string> out;
  const auto add = [&](const std::string& w) {
    if (w == lemma || w.find('_') != std::string::npos || w.find('-') != std::string::npos) return;
    if (std::find(out.begin(), out.end(), w) == out.end()) out.push_back(w);
  };
  const std::string key(lemma);
  for (int c = 0; c < 4; ++c) {
    const auto& senses = classes_[c].senses;
    const auto it = std::lower_bound(senses.begin(), senses.end(), key,
                                     [](const auto& e, const std::string& k) { return e.first < k; });
    if (it == senses.end() || it->first != key) continue;
    const std::size_t n = std::min<std::size_t>(it->second.size(), static_cast<std::size_t>(config_.max_senses));
    for (std::size_t i = 0; i < n; ++i) {
      const Synset sense = read_synset(c, it->second[i]);
      for (const auto& w : sense.words) add(w);
      for (const auto& p : sense.pointers) {
        if (!close_pointer(p.symbol)) continue;
        // A word-to-word pointer counts only when it leaves `lemma` itself, and reaches one word.
        const bool from_lemma = p.source_word == 0 || (p.source_word <= static_cast<int>(sense.words.size()) &&
                                                       sense.words[p.source_word - 1] == key);
        if (!from_lemma) continue;
        const Synset target = read_synset(p.cls, p.offset);
        if (p.target_word == 0) {
          for (const auto& w : target.words) add(w);
        } else if (p.target_word <= static_cast<int>(target.words.size())) {
          add(target.words[p.target_word - 1]);
        }
      }
    }
  }
  return out;
}

}  // namespace t2m::text
