// Which words WordNet 3.0 relates to a word: the other words of its most frequent senses (synonyms)
// and of the senses one step above them (hypernyms, an adjective's similar ones, an adverb's
// adjective), and the word's derivations ("greeting" -> "greet"). Read from Debian wordnet-base's index.* and data.* files. The word-vector retrofit
// (retrofit.h) uses it to give words the training captions never use a place near the caption
// words they mean ("stroll" near "walk", "veer" near "turn", "hello" near "greeting").
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "model/text/wordnet_lexicon.h"

namespace t2m::text {

struct WordNetRelationsConfig {
  WordNetConfig wordnet;
  // Senses of a word looked at per word class, most frequent first (WordNet orders them by their
  // SemCor counts): rare senses ("walk" as a baseball term) would pull a word away from its meaning.
  int max_senses = 3;
};

class WordNetRelations {
 public:
  // Opens the index and data files; throws t2m::Error naming a missing or malformed file.
  static WordNetRelations load(const WordNetRelationsConfig& config);

  // Single-word lemmas related to `lemma` (lower case), in any word class, without `lemma` itself
  // and without repeats, in the order found: synonyms of sense 1, its hypernyms' words, sense 2, ...
  // Empty for a word WordNet does not know. Multi-word lemmas ("pull_back") are left out.
  std::vector<std::string> related(std::string_view lemma) const;

 private:
  struct ClassFiles {
    std::filesystem::path index, data;
    std::vector<std::pair<std::string, std::vector<long>>> senses;  // sorted by lemma
  };
  struct Pointer {
    std::string symbol;  // "@" hypernym, "+" derivation, ...
    int cls;             // target word class (0 noun, 1 verb, 2 adjective, 3 adverb)
    long offset;         // target synset
    int source_word, target_word;  // 0 0: between whole synsets; else word numbers (1-based)
  };
  struct Synset {
    std::vector<std::string> words;  // lower case, multi-word ones included ("pull_back")
    std::vector<Pointer> pointers;
  };
  Synset read_synset(int cls, long offset) const;

  WordNetRelationsConfig config_;
  std::vector<ClassFiles> classes_;
  mutable std::vector<std::ifstream> data_;
};

}  // namespace t2m::text
