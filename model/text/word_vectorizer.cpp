#include "model/text/word_vectorizer.h"

#include <algorithm>
#include <utility>

#include "skeleton/error.h"

namespace t2m::text {
namespace {

// A vector, not an initializer_list: a list's backing array would not outlive the initializer.
using List = std::vector<std::string_view>;

// The official VIP_dict, in its (insertion) order; 'dance' appears twice in Act_VIP there too.
const std::array<std::pair<PosCategory, List>, 5>& vip_lists() {
  static const std::array<std::pair<PosCategory, List>, 5> lists = {{
      {PosCategory::Loc_VIP, {"left", "right", "clockwise", "counterclockwise", "anticlockwise", "forward",
                              "back", "backward", "up", "down", "straight", "curve"}},
      {PosCategory::Body_VIP, {"arm", "chin", "foot", "feet", "face", "hand", "mouth", "leg", "waist", "eye",
                               "knee", "shoulder", "thigh"}},
      {PosCategory::Obj_VIP, {"stair", "dumbbell", "chair", "window", "floor", "car", "ball", "handrail",
                              "baseball", "basketball"}},
      {PosCategory::Act_VIP, {"walk", "run", "swing", "pick", "bring", "kick", "put", "squat", "throw", "hop",
                              "dance", "jump", "turn", "stumble", "dance", "stop", "sit", "lift", "lower",
                              "raise", "wash", "stand", "kneel", "stroll", "rub", "bend", "balance", "flap",
                              "jog", "shuffle", "lean", "rotate", "spin", "spread", "climb"}},
      {PosCategory::Desc_VIP, {"slowly", "carefully", "fast", "careful", "slow", "quickly", "happy", "angry",
                               "sad", "happily", "angrily", "sadly"}},
  }};
  return lists;
}

constexpr std::array<const char*, kPosCategories> kNames = {
    "VERB", "NOUN", "DET", "ADP", "NUM", "AUX", "PRON", "ADJ", "ADV",
    "Loc_VIP", "Body_VIP", "Obj_VIP", "Act_VIP", "Desc_VIP", "OTHER"};

}  // namespace

const char* pos_category_name(PosCategory c) { return kNames[static_cast<std::size_t>(c)]; }

PosCategory pos_category_of_tag(std::string_view tag) {
  for (std::size_t i = 0; i < kNames.size(); ++i)
    if (tag == kNames[i]) return static_cast<PosCategory>(i);
  return PosCategory::OTHER;
}

PosCategory vip_category(std::string_view word) {
  for (const auto& [category, words] : vip_lists())
    if (std::find(words.begin(), words.end(), word) != words.end()) return category;
  return PosCategory::OTHER;
}

WordVectorizer::WordVectorizer(const WordVectors& vectors) : vectors_(&vectors), unk_(vectors.find("unk")) {
  if (!unk_) fail("", "word vectors", "the vocabulary has no 'unk' word (needed for unknown words)");
}

TokenFeatures WordVectorizer::lookup(std::string_view token, float* vector, float* pos_ohot) const {
  const auto slash = token.find('/');
  if (slash == std::string_view::npos || token.find('/', slash + 1) != std::string_view::npos)
    fail("", "token '" + std::string(token) + "'", "expected exactly one '/' as in 'word/TAG'");
  const std::string_view word = token.substr(0, slash), tag = token.substr(slash + 1);
  TokenFeatures f;
  const float* row = vectors_->find(word);
  f.known = row != nullptr;
  if (f.known) {
    f.pos = vip_category(word);
    if (f.pos == PosCategory::OTHER) f.pos = pos_category_of_tag(tag);
  } else {
    row = unk_;
    f.pos = PosCategory::OTHER;
  }
  std::copy(row, row + vectors_->dim, vector);
  std::fill(pos_ohot, pos_ohot + kPosCategories, 0.0f);
  pos_ohot[static_cast<std::size_t>(f.pos)] = 1.0f;
  return f;
}

EncodedText encode_tokens(const WordVectorizer& vectorizer, const std::vector<std::string>& tokens) {
  EncodedText out;
  out.dim = vectorizer.dim();
  out.tokens.reserve(kTextSequence);
  out.tokens.emplace_back("sos/OTHER");
  const std::size_t kept = std::min(tokens.size(), kMaxTextTokens);
  out.tokens.insert(out.tokens.end(), tokens.begin(), tokens.begin() + static_cast<std::ptrdiff_t>(kept));
  out.tokens.emplace_back("eos/OTHER");
  out.cap_len = out.tokens.size();
  while (out.tokens.size() < kTextSequence) out.tokens.emplace_back("unk/OTHER");

  out.word_emb.assign(out.length * out.dim, 0.0f);
  out.pos_ohot.assign(out.length * kPosCategories, 0.0f);
  out.features.resize(out.length);
  for (std::size_t i = 0; i < out.length; ++i)
    out.features[i] = vectorizer.lookup(out.tokens[i], out.word_emb.data() + i * out.dim,
                                        out.pos_ohot.data() + i * kPosCategories);
  return out;
}

}  // namespace t2m::text
