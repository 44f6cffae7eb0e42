#include "model/text/caption_tokenizer.h"

#include "model/text/word_splitter.h"
#include "skeleton/error.h"

namespace t2m::text {

CaptionTokenizer::CaptionTokenizer(const CaptionTokenizerConfig& config)
    : lexicon_(std::make_unique<WordNetLexicon>(WordNetLexicon::load(config.wordnet))),
      vocabulary_(config.vocabulary.empty()
                      ? nullptr
                      : std::make_unique<std::unordered_set<std::string>>(config.vocabulary.begin(),
                                                                          config.vocabulary.end())),
      tagger_(*lexicon_, vocabulary_.get()) {}

std::vector<CaptionToken> CaptionTokenizer::tokenize(std::string_view caption,
                                                     const std::string& source) const {
  require_utf8(caption, source);
  std::string text;
  text.reserve(caption.size());
  for (char c : caption)
    if (c != '-') text += c;  // official: sentence.replace('-', '')
  bool blank = true;
  for (char c : text) blank = blank && (c == ' ' || c == '\t' || c == '\n' || c == '\r');
  if (blank) fail(source, "", "empty caption");

  // Lower-casing keeps byte offsets (ASCII and Latin-1 only), so pieces map back to the original.
  const std::string lower = lower_case(text);
  const std::vector<TextPiece> pieces = split_words(lower);
  std::vector<std::string> words;
  words.reserve(pieces.size());
  for (const auto& p : pieces) words.push_back(p.text);
  const std::vector<TaggedWord> tagged = tagger_.tag(words);

  std::vector<CaptionToken> out;
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    if (!is_alphabetic(pieces[i].text)) continue;
    CaptionToken t;
    t.original = text.substr(pieces[i].offset, pieces[i].text.size());
    t.upos = tagged[i].upos;
    const bool lemmatized = (t.upos == Upos::NOUN || t.upos == Upos::VERB) && words[i] != "left";
    t.word = lemmatized ? tagged[i].lemma : words[i];
    out.push_back(std::move(t));
  }
  if (out.empty())
    fail(source, "", "no word left after dropping punctuation and numbers: '" + std::string(caption) + "'");
  return out;
}

std::string CaptionTokenizer::join(const std::vector<CaptionToken>& tokens) {
  std::string out;
  for (const auto& t : tokens) {
    if (!out.empty()) out += ' ';
    out += t.token();
  }
  return out;
}

}  // namespace t2m::text
