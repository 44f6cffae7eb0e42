#include "model/text/token_report.h"

namespace t2m::text {

std::vector<TokenReport> report_tokens(const std::vector<CaptionToken>& tokens, const WordVectors& vectors) {
  std::vector<TokenReport> out;
  out.reserve(tokens.size());
  for (std::size_t i = 0; i < tokens.size(); ++i) {
    TokenReport r;
    r.original = tokens[i].original;
    r.token = tokens[i].token();
    r.word = tokens[i].word;
    r.tag = upos_name(tokens[i].upos);
    r.known = vectors.contains(r.word);
    r.cut = i >= kMaxTextTokens;
    // Same rule as WordVectorizer::lookup, without touching the vectors.
    if (r.known && !r.cut) {
      r.pos = vip_category(r.word);
      if (r.pos == PosCategory::OTHER) r.pos = pos_category_of_tag(r.tag);
    }
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace t2m::text
