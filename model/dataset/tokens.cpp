#include "model/dataset/tokens.h"

#include <memory>

#include "model/text/caption_tokenizer.h"

namespace t2m::dataset {

Tokenize default_tokenizer() {
  // Shared by the workers: tokenize() is const and keeps no state between calls.
  auto tokenizer = std::make_shared<const text::CaptionTokenizer>();
  return [tokenizer](const std::string& caption) {
    return text::CaptionTokenizer::join(tokenizer->tokenize(caption));
  };
}

}  // namespace t2m::dataset
