// Raw caption -> HumanML3D tokens `word/UPOS`, the torch-free equivalent of the official
// text_process.py (spaCy en_core_web_sm) path:
//   remove '-' characters; tokenize; drop tokens that are not purely alphabetic; the word is the
//   lemma for NOUN and VERB (except 'left', kept so it does not become 'leave'), the text itself
//   for every other tag.
// One deliberate difference: the caption is lower-cased first. The official path does not
// lower-case (a capitalised 'A' would fall back to 'unk'), but HumanML3D's stored captions and
// tokens are all lower case, so lower-casing is what reproduces the data.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <unordered_set>
#include <vector>

#include "model/text/pos_tagger.h"
#include "model/text/wordnet_lexicon.h"

namespace t2m::text {

struct CaptionToken {
  std::string original;  // the token as written in the caption (case kept, '-' removed)
  std::string word;      // HumanML3D word: lemma for NOUN/VERB except 'left', else lower-case text
  Upos upos = Upos::X;
  std::string token() const { return word + "/" + upos_name(upos); }
};

struct CaptionTokenizerConfig {
  WordNetConfig wordnet;
  // Optional: the vocabulary of the word vectors in use (e.g. the T2M words.txt). Ambiguous
  // lemmas and readings are then resolved towards known words (see PosTagger). Empty: off.
  std::vector<std::string> vocabulary;
};

class CaptionTokenizer {
 public:
  // Loads WordNet; throws t2m::Error when its folder or files are missing.
  explicit CaptionTokenizer(const CaptionTokenizerConfig& config = {});

  // Safe to call from several threads at once: const, no state kept between calls.
  // Throws t2m::Error naming `source` for text that is not UTF-8, empty, or has no alphabetic
  // word left (only punctuation or numbers): such a caption carries nothing for the models.
  std::vector<CaptionToken> tokenize(std::string_view caption,
                                     const std::string& source = "caption") const;

  // The tokens joined as in the second field of a HumanML3D text line ("a/DET man/NOUN ...").
  static std::string join(const std::vector<CaptionToken>& tokens);

  const WordNetLexicon& lexicon() const { return *lexicon_; }

 private:
  std::unique_ptr<WordNetLexicon> lexicon_;  // stable address for the tagger
  std::unique_ptr<std::unordered_set<std::string>> vocabulary_;  // null when not configured
  PosTagger tagger_;
};

}  // namespace t2m::text
