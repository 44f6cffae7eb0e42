// The word vectorizer (official WordVectorizer + sos/eos/padding) and the per-token report.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <numeric>
#include <string>
#include <vector>

#include "model/text/token_report.h"
#include "model/text/word_vectorizer.h"
#include "shared_data.h"
#include "skeleton/error.h"
#include "skeleton/npy.h"

namespace {

using t2m::text::PosCategory;
using t2m::text::WordVectors;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const t2m::Error& e) {
    return e.what();
  }
  return "";
}

// A vocabulary whose row i is filled with the value i, so lookups are visible.
WordVectors numbered(const std::vector<std::string>& words, std::size_t dim) {
  WordVectors v;
  for (std::size_t i = 0; i < words.size(); ++i) {
    const std::vector<float> row(dim, float(i));
    v.add(words[i], row.data(), dim);
  }
  return v;
}

const std::vector<std::string> kWords = {"sos", "eos", "unk", "a", "man", "kick", "something", "or",
                                         "someone", "with", "his", "left", "leg", "dance", "slowly", "and"};

// ---------------------------------------------------------------- invalid input

TEST(WordVectorizerInvalid, NoUnkWord) {
  const WordVectors v = numbered({"sos", "eos", "a"}, 4);
  const std::string msg = error_of([&] { t2m::text::WordVectorizer w(v); });
  EXPECT_NE(msg.find("no 'unk'"), std::string::npos) << msg;
}

TEST(WordVectorizerInvalid, MalformedTokens) {
  const WordVectors v = numbered(kWords, 4);
  const t2m::text::WordVectorizer w(v);
  float vec[4], pos[t2m::text::kPosCategories];
  for (const std::string token : {"man", "man/NOUN/X", "", "a//DET"}) {
    const std::string msg = error_of([&] { w.lookup(token, vec, pos); });
    EXPECT_NE(msg.find("exactly one '/'"), std::string::npos) << token << ": " << msg;
  }
}

// ---------------------------------------------------------------- categories

TEST(WordVectorizer, PosEnumeratorAndVipOrder) {
  const std::vector<std::string> names = {"VERB", "NOUN", "DET", "ADP", "NUM", "AUX", "PRON", "ADJ",
                                          "ADV", "Loc_VIP", "Body_VIP", "Obj_VIP", "Act_VIP", "Desc_VIP", "OTHER"};
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(static_cast<std::size_t>(t2m::text::pos_category_of_tag(names[i])), i);
    EXPECT_EQ(t2m::text::pos_category_name(static_cast<PosCategory>(i)), names[i]);
  }
  for (const char* tag : {"CCONJ", "SCONJ", "PART", "PROPN", "INTJ", "SYM", "X", "PUNCT", "noun", ""})
    EXPECT_EQ(t2m::text::pos_category_of_tag(tag), PosCategory::OTHER) << tag;
  EXPECT_EQ(t2m::text::vip_category("left"), PosCategory::Loc_VIP);
  EXPECT_EQ(t2m::text::vip_category("curve"), PosCategory::Loc_VIP);
  EXPECT_EQ(t2m::text::vip_category("feet"), PosCategory::Body_VIP);
  EXPECT_EQ(t2m::text::vip_category("basketball"), PosCategory::Obj_VIP);
  EXPECT_EQ(t2m::text::vip_category("dance"), PosCategory::Act_VIP);
  EXPECT_EQ(t2m::text::vip_category("sadly"), PosCategory::Desc_VIP);
  EXPECT_EQ(t2m::text::vip_category("person"), PosCategory::OTHER);
}

TEST(WordVectorizer, LookupRules) {
  const WordVectors v = numbered(kWords, 3);
  const t2m::text::WordVectorizer w(v);
  struct Case { std::string token; bool known; PosCategory pos; float row; };
  const std::vector<Case> cases = {
      {"man/NOUN", true, PosCategory::NOUN, 4},
      {"kick/NOUN", true, PosCategory::Act_VIP, 5},      // VIP wins over the tag
      {"left/ADJ", true, PosCategory::Loc_VIP, 11},
      {"leg/NOUN", true, PosCategory::Body_VIP, 12},
      {"slowly/ADV", true, PosCategory::Desc_VIP, 14},
      {"or/CCONJ", true, PosCategory::OTHER, 7},         // tag outside the enumerator
      {"sos/OTHER", true, PosCategory::OTHER, 0},
      {"woman/NOUN", false, PosCategory::OTHER, 2},      // unknown: 'unk' row, OTHER
      {"feet/NOUN", false, PosCategory::OTHER, 2},       // in a VIP list but not in the vocabulary
      {"Man/NOUN", false, PosCategory::OTHER, 2},        // no lower-casing here
  };
  for (const auto& c : cases) {
    float vec[3] = {-1, -1, -1};
    float pos[t2m::text::kPosCategories];
    const auto f = w.lookup(c.token, vec, pos);
    EXPECT_EQ(f.known, c.known) << c.token;
    EXPECT_EQ(f.pos, c.pos) << c.token;
    for (float x : vec) EXPECT_EQ(x, c.row) << c.token;
    for (std::size_t k = 0; k < t2m::text::kPosCategories; ++k)
      EXPECT_EQ(pos[k], k == static_cast<std::size_t>(c.pos) ? 1.0f : 0.0f) << c.token;
  }
}

// ---------------------------------------------------------------- sequence edges

TEST(WordVectorizer, SosEosPaddingAndTwentyTokenLimit) {
  const WordVectors v = numbered(kWords, 2);
  const t2m::text::WordVectorizer w(v);
  struct Case { std::size_t n; std::size_t cap_len; };
  for (const Case c : {Case{0, 2}, Case{1, 3}, Case{19, 21}, Case{20, 22}, Case{21, 22}, Case{35, 22}}) {
    std::vector<std::string> tokens;
    for (std::size_t i = 0; i < c.n; ++i) tokens.push_back(i % 2 ? "man/NOUN" : "a/DET");
    const auto e = t2m::text::encode_tokens(w, tokens);
    EXPECT_EQ(e.cap_len, c.cap_len) << c.n;
    ASSERT_EQ(e.length, 22u);
    ASSERT_EQ(e.tokens.size(), 22u);
    EXPECT_EQ(e.word_emb.size(), 22u * 2u);
    EXPECT_EQ(e.pos_ohot.size(), 22u * 15u);
    EXPECT_EQ(e.tokens.front(), "sos/OTHER");
    EXPECT_EQ(e.tokens[e.cap_len - 1], "eos/OTHER");
    for (std::size_t i = 1; i + 1 < e.cap_len; ++i) EXPECT_EQ(e.tokens[i], tokens[i - 1]);
    for (std::size_t i = e.cap_len; i < 22; ++i) {
      EXPECT_EQ(e.tokens[i], "unk/OTHER");
      EXPECT_EQ(e.word_emb[i * 2], 2.0f);  // the 'unk' row
      EXPECT_EQ(e.pos_ohot[i * 15 + 14], 1.0f);
    }
    for (std::size_t i = 0; i < 22; ++i)
      EXPECT_EQ(std::accumulate(e.pos_ohot.begin() + i * 15, e.pos_ohot.begin() + (i + 1) * 15, 0.0f), 1.0f);
    EXPECT_EQ(e.word_emb[0], 0.0f);                 // sos row
    EXPECT_EQ(e.word_emb[(e.cap_len - 1) * 2], 1.0f);  // eos row
  }
}

// ---------------------------------------------------------------- real data

TEST(WordVectorizerRealData, OfficialExampleOnT2MVocabulary) {
  T2M_REQUIRE_SHARED("data/t2m-vocab/words.txt");
  constexpr std::size_t kRows = 4199, kDim = 2;
  std::vector<float> m(kRows * kDim);
  for (std::size_t i = 0; i < m.size(); ++i) m[i] = float(i / kDim);
  const auto npy = std::filesystem::temp_directory_path() / "t2m_word_vectorizer_test_vocab.npy";
  t2m::write_npy(npy, m.data(), {kRows, kDim});
  const WordVectors v = t2m::text::read_vocab_npy(t2m::test::shared_path("data/t2m-vocab/words.txt"), npy);
  const t2m::text::WordVectorizer w(v);
  // The example of docs/official_t2m.md §5.2:
  // a/DET man/NOUN kick/VERB something/PRON or/CCONJ someone/PRON with/ADP his/DET left/ADJ leg/NOUN
  const std::vector<std::string> tokens = {"a/DET", "man/NOUN", "kick/VERB", "something/PRON", "or/CCONJ",
                                           "someone/PRON", "with/ADP", "his/DET", "left/ADJ", "leg/NOUN"};
  const auto e = t2m::text::encode_tokens(w, tokens);
  EXPECT_EQ(e.cap_len, 12u);
  const std::vector<PosCategory> expected = {
      PosCategory::OTHER, PosCategory::DET, PosCategory::NOUN, PosCategory::Act_VIP, PosCategory::PRON,
      PosCategory::OTHER, PosCategory::PRON, PosCategory::ADP, PosCategory::DET, PosCategory::Loc_VIP,
      PosCategory::Body_VIP, PosCategory::OTHER};
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(e.features[i].pos, expected[i]) << e.tokens[i];
    EXPECT_TRUE(e.features[i].known) << e.tokens[i];
  }
  // Rows follow words.txt line numbers: sos 0, a 3, man 4, kick 5, ..., leg 12.
  const std::vector<float> rows = {0, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 1};
  for (std::size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(e.word_emb[i * kDim], rows[i]) << e.tokens[i];
}

// ---------------------------------------------------------------- token report

TEST(TokenReport, KnownUnknownAndCut) {
  const WordVectors v = numbered(kWords, 2);
  std::vector<t2m::text::CaptionToken> tokens;
  auto push = [&](const char* original, const char* word, t2m::text::Upos tag) {
    t2m::text::CaptionToken t;
    t.original = original;
    t.word = word;
    t.upos = tag;
    tokens.push_back(t);
  };
  push("A", "a", t2m::text::Upos::DET);
  push("man", "man", t2m::text::Upos::NOUN);
  push("kicks", "kick", t2m::text::Upos::VERB);
  push("zumba", "zumba", t2m::text::Upos::NOUN);
  for (int i = 0; i < 18; ++i) push("and", "and", t2m::text::Upos::CCONJ);
  const auto report = t2m::text::report_tokens(tokens, v);
  ASSERT_EQ(report.size(), 22u);
  EXPECT_EQ(report[0].original, "A");
  EXPECT_EQ(report[0].token, "a/DET");
  EXPECT_EQ(report[2].word, "kick");
  EXPECT_EQ(report[2].tag, "VERB");
  EXPECT_EQ(report[2].pos, PosCategory::Act_VIP);
  EXPECT_TRUE(report[2].known);
  EXPECT_FALSE(report[3].known);
  EXPECT_EQ(report[3].pos, PosCategory::OTHER);
  for (std::size_t i = 0; i < report.size(); ++i) EXPECT_EQ(report[i].cut, i >= 20) << i;
}

}  // namespace
