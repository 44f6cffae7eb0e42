// The open-class English lexicon of the text front end, read at run time from WordNet 3.0
// (Debian wordnet-base: index.noun/verb/adj/adv, noun/verb/adj/adv.exc, cntlist.rev).
// It answers three questions the tagger and the lemmatizer need, with no hand-written word list:
// can this word be a noun/verb/adjective/adverb (directly or through an inflection), which base
// form does an inflected word have, and how often was each reading seen in the sense-tagged
// SemCor corpus (cntlist.rev), a frequency prior for ambiguous words such as "step" or "wave".
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <string_view>
#include <unordered_map>
#include <unordered_set>
#include <vector>

namespace t2m::text {

enum class WordClass { Noun = 0, Verb = 1, Adj = 2, Adv = 3 };
inline constexpr int kWordClassCount = 4;

struct WordNetConfig {
  // Where the WordNet database files are; the Debian package installs them here.
  std::filesystem::path dir = "/usr/share/wordnet";
};

class WordNetLexicon {
 public:
  // Reads the index, exception and count files; throws t2m::Error naming the missing or malformed
  // file (and line) when the folder is absent or damaged.
  static WordNetLexicon load(const WordNetConfig& config);

  // `lemma` is a WordNet base form of this class (single words only, lower case).
  bool is_lemma(std::string_view lemma, WordClass c) const;
  // Irregular forms listed for this class (feet -> foot, ran -> run); empty when none.
  const std::vector<std::string>& exceptions(std::string_view word, WordClass c) const;
  // The base forms of `word` in class c reached by the exception list or by morphy's suffix
  // detachment rules (only results that are in the index count), not including `word` itself.
  std::vector<std::string> inflection_bases(std::string_view word, WordClass c) const;
  // SemCor occurrences of `lemma` in class c (0 when unseen or unknown).
  int frequency(std::string_view lemma, WordClass c) const;

  // spaCy 2.x rule lemmatizer (the one HumanML3D's tokens were made with), driven by the same
  // WordNet tables: rule results found in the index, in rule order, with listed exceptions put in
  // front; when no rule result is in the index, the first rule result; else the word itself.
  // Only nouns, verbs and adjectives have rules; adverbs come back unchanged.
  std::string lemmatize(std::string_view word, WordClass c) const;
  // Every candidate of that procedure, best first (lemmatize() is the first one).
  std::vector<std::string> lemma_candidates(std::string_view word, WordClass c) const;

  const std::filesystem::path& dir() const { return dir_; }

 private:
  struct ClassTables {
    std::unordered_set<std::string> lemmas;
    std::unordered_map<std::string, std::vector<std::string>> exceptions;
    std::unordered_map<std::string, int> frequency;
  };
  std::filesystem::path dir_;
  std::array<ClassTables, kWordClassCount> tables_;
};

}  // namespace t2m::text
