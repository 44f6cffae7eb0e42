// What the viewer shows about a caption: one row per token, from the word as written to what the
// networks actually receive (vocabulary hit or 'unk', POS category, cut by the 20-token limit).
#pragma once

#include <string>
#include <vector>

#include "model/text/caption_tokenizer.h"
#include "model/text/word_vectorizer.h"

namespace t2m::text {

struct TokenReport {
  std::string original;  // as written in the caption
  std::string token;     // "word/UPOS" as HumanML3D stores it
  std::string word;      // the looked-up word (lemma for NOUN/VERB)
  std::string tag;       // UPOS name
  bool known = false;    // the word is in the vocabulary (else it is encoded as 'unk', OTHER)
  bool cut = false;      // beyond the first kMaxTextTokens tokens: not seen by the networks
  PosCategory pos = PosCategory::OTHER;  // the one-hot category used (OTHER when cut)
};

std::vector<TokenReport> report_tokens(const std::vector<CaptionToken>& tokens, const WordVectors& vectors);

}  // namespace t2m::text
