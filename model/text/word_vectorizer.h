// HumanML3D tokens -> the text inputs of every T2M network (official utils/word_vectorizer.py and
// the dataset's sos/eos/padding):
//   word_emb (22, 300)  GloVe row of the word, or the 'unk' row for a word outside the vocabulary
//   pos_ohot (22, 15)   one-hot over POS_enumerator: the first VIP list containing the word
//                       (Loc, Body, Obj, Act, Desc, checked in that order), else the token's tag,
//                       else OTHER; an unknown word is always OTHER
//   cap_len             valid tokens including sos and eos (<= 22)
// At most 20 caption tokens are kept; 'sos/OTHER' + tokens + 'eos/OTHER', padded with 'unk/OTHER'.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "model/text/word_vectors.h"

namespace t2m::text {

inline constexpr std::size_t kMaxTextTokens = 20;    // max_text_len
inline constexpr std::size_t kTextSequence = 22;     // max_text_len + sos + eos
inline constexpr std::size_t kPosCategories = 15;    // len(POS_enumerator)

// POS_enumerator, in the official order (the index is the one-hot position).
enum class PosCategory {
  VERB = 0, NOUN, DET, ADP, NUM, AUX, PRON, ADJ, ADV,
  Loc_VIP, Body_VIP, Obj_VIP, Act_VIP, Desc_VIP, OTHER,
};
const char* pos_category_name(PosCategory c);
// The enumerator entry for a tag name ("VERB", "Loc_VIP", ...); OTHER for anything else.
PosCategory pos_category_of_tag(std::string_view tag);
// The first VIP list containing `word`, or OTHER when it is in none.
PosCategory vip_category(std::string_view word);

struct TokenFeatures {
  bool known = false;  // the word is in the vocabulary (else the 'unk' vector was used)
  PosCategory pos = PosCategory::OTHER;
};

class WordVectorizer {
 public:
  // Throws t2m::Error if the vocabulary has no 'unk' row (the official fallback).
  explicit WordVectorizer(const WordVectors& vectors);

  // One "word/TAG" token: writes dim() floats to `vector` and kPosCategories floats to `pos_ohot`.
  // Throws t2m::Error for a token without exactly one '/'.
  TokenFeatures lookup(std::string_view token, float* vector, float* pos_ohot) const;
  std::size_t dim() const { return vectors_->dim; }
  const WordVectors& vectors() const { return *vectors_; }

 private:
  const WordVectors* vectors_;
  const float* unk_;
};

// The network input for one caption, as flat row-major arrays.
struct EncodedText {
  std::size_t length = kTextSequence;  // rows of word_emb / pos_ohot (always 22)
  std::size_t dim = 0;                 // word vector size (300)
  std::vector<float> word_emb;         // length x dim
  std::vector<float> pos_ohot;         // length x kPosCategories
  std::size_t cap_len = 0;             // valid rows, sos and eos included
  std::vector<std::string> tokens;     // the 22 tokens actually encoded (sos ... eos unk ...)
  std::vector<TokenFeatures> features; // per row
};

// Tokens as in a HumanML3D text line ("a/DET", "man/NOUN", ...), before sos/eos.
EncodedText encode_tokens(const WordVectorizer& vectorizer, const std::vector<std::string>& tokens);

}  // namespace t2m::text
