// Arbitrary bytes as a caption through the text front end the sampler and the dataset builder
// use: UTF-8 check, spaCy-like splitting, POS tagging and lemmatizing on WordNet, with the T2M
// vocabulary steering the lemmas when the shared words.txt is present.
#include <cstdint>
#include <fstream>
#include <memory>
#include <string>

#include "fuzz/fuzz_input.h"
#include "model/text/caption_tokenizer.h"
#include "model/text/word_splitter.h"
#include "skeleton/error.h"

namespace {

const t2m::text::CaptionTokenizer& tokenizer() {
  static const std::unique_ptr<t2m::text::CaptionTokenizer> tok = [] {
    t2m::text::CaptionTokenizerConfig config;
    std::ifstream words(std::string(T2M_SHARED_DIR) + "/data/t2m-vocab/words.txt");
    for (std::string w; std::getline(words, w);)
      if (!w.empty()) config.vocabulary.push_back(w);
    return std::make_unique<t2m::text::CaptionTokenizer>(config);
  }();
  return *tok;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text = t2m::fuzz::as_text(data, size);
  try {
    t2m::text::require_utf8(text, "caption");
    for (const auto& piece : t2m::text::split_words(text)) {
      if (piece.offset > text.size()) __builtin_trap();
      t2m::text::is_alphabetic(piece.text);
      t2m::text::lower_case(piece.text);
    }
  } catch (const t2m::Error&) {
  }
  try {
    const auto tokens = tokenizer().tokenize(text, "caption");
    for (const auto& t : tokens)
      if (t.word.empty()) __builtin_trap();  // every token is a word
    t2m::text::CaptionTokenizer::join(tokens);
  } catch (const t2m::Error&) {
  }
  return 0;
}
