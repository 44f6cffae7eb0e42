// A deterministic rule-based part-of-speech tagger and lemmatizer for English motion
// descriptions, written to reproduce the `word/UPOS` tokens HumanML3D was built with (spaCy 2.3
// en_core_web_sm + its rule lemmatizer). No statistical model: closed-class words (determiners,
// pronouns, prepositions, auxiliaries, conjunctions, numerals, particles) come from small tables;
// open-class readings, inflections and frequency priors come from WordNet (WordNetLexicon); a
// left-to-right pass picks a reading from the context typical of captions ("a person walks",
// "his left leg", "turns left", "before going back to").
#pragma once

#include <string>
#include <string_view>
#include <unordered_set>
#include <vector>

#include "model/text/wordnet_lexicon.h"

namespace t2m::text {

// Universal POS tags, as spaCy names them.
enum class Upos { ADJ, ADP, ADV, AUX, CCONJ, DET, INTJ, NOUN, NUM, PART, PRON, PROPN, PUNCT, SCONJ, SYM, VERB, X };
const char* upos_name(Upos tag);

struct TaggedWord {
  std::string text;   // the token as given (lower case)
  Upos upos = Upos::X;
  std::string lemma;  // spaCy-style lemma for NOUN/VERB/ADJ; the text itself otherwise
};

class PosTagger {
 public:
  // `vocabulary` (optional, may be null; must outlive the tagger): the words a set of word
  // vectors knows. When the chosen reading of an open-class word yields a word outside it, the
  // tagger takes the first other reading or lemma candidate that is inside ("swinging" ->
  // swing, not swinge; "tired" -> tired/ADJ, not tire/VERB). HumanML3D's vocabulary holds exactly
  // the words spaCy produced on its captions, so this moves the output towards the official one
  // and never turns a known word into 'unk'.
  explicit PosTagger(const WordNetLexicon& lexicon,
                     const std::unordered_set<std::string>* vocabulary = nullptr)
      : lex_(&lexicon), vocabulary_(vocabulary) {}
  // Tags one caption's tokens (punctuation and numbers included: they are context). Tokens are
  // expected in lower case, as HumanML3D's captions are.
  std::vector<TaggedWord> tag(const std::vector<std::string>& tokens) const;

 private:
  const WordNetLexicon* lex_;
  const std::unordered_set<std::string>* vocabulary_;
};

}  // namespace t2m::text
