// Word vectors retrofitted to WordNet with anchors (model/text/retrofit.h) and the WordNet relations
// it reads (model/text/wordnet_relations.h): bad input first, then exact small cases, then the real
// WordNet of Debian's wordnet-base.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "expect_error.h"
#include "model/text/retrofit.h"
#include "model/text/wordnet_relations.h"

using t2m::test::expect_error_with;
using namespace t2m::text;

namespace {

const std::filesystem::path kWordNet = WordNetConfig{}.dir;

#define REQUIRE_WORDNET()                                                                       \
  do {                                                                                          \
    if (!std::filesystem::exists(kWordNet / "data.verb"))                                      \
      GTEST_SKIP() << "WordNet absent at " << kWordNet << " (apt-get install wordnet-base)"; \
  } while (0)

WordVectors make(const std::vector<std::pair<std::string, std::vector<float>>>& rows) {
  WordVectors v;
  for (const auto& [w, x] : rows) v.add(w, x.data(), x.size());
  return v;
}

RetrofitJob job_for(WordVectors& v) {
  RetrofitJob job;
  job.vectors = &v;
  job.neighbours.assign(v.size(), {});
  job.anchored.assign(v.size(), false);
  return job;
}

std::vector<float> row(const WordVectors& v, const std::string& w) {
  const float* p = v.find(w);
  return std::vector<float>(p, p + v.dim);
}

bool has(const std::vector<std::string>& list, const std::string& w) {
  return std::find(list.begin(), list.end(), w) != list.end();
}

}  // namespace

TEST(Retrofit, RefusesBadInput) {
  WordVectors empty;
  RetrofitJob none;
  expect_error_with([&] { none.validate(); }, {"vectors", "no word vectors"});
  none.vectors = &empty;
  expect_error_with([&] { none.validate(); }, {"vectors"});

  WordVectors v = make({{"a", {1, 0}}, {"b", {0, 1}}});
  const struct {
    const char* what;
    void (*spoil)(RetrofitJob&);
    std::vector<std::string> parts;
  } cases[] = {
      {"neighbour lists", [](RetrofitJob& j) { j.neighbours.pop_back(); }, {"neighbours", "one list per row"}},
      {"anchor flags", [](RetrofitJob& j) { j.anchored.push_back(true); }, {"anchored", "one flag per row"}},
      {"out of range", [](RetrofitJob& j) { j.neighbours[0] = {2}; }, {"neighbours", "row 0 names row 2 of 2"}},
      {"itself", [](RetrofitJob& j) { j.neighbours[1] = {1}; }, {"neighbours", "row 1 names itself"}},
      {"iterations", [](RetrofitJob& j) { j.iterations = 0; }, {"iterations", ">= 1"}},
      {"alpha 0", [](RetrofitJob& j) { j.alpha = 0.0f; }, {"alpha", "> 0"}},
      {"alpha nan", [](RetrofitJob& j) { j.alpha = std::numeric_limits<float>::quiet_NaN(); }, {"alpha"}},
      {"alphas size", [](RetrofitJob& j) { j.alphas = {1.0f}; }, {"alphas", "one per row"}},
      {"alphas negative", [](RetrofitJob& j) { j.alphas = {1.0f, -0.5f}; }, {"alphas", ">= 0"}},
      {"alphas inf", [](RetrofitJob& j) { j.alphas = {std::numeric_limits<float>::infinity(), 1.0f}; }, {"alphas"}},
  };
  for (const auto& c : cases) {
    RetrofitJob job = job_for(v);
    c.spoil(job);
    SCOPED_TRACE(c.what);
    expect_error_with([&] { job.validate(); }, c.parts);
    expect_error_with([&] { job.run(); }, c.parts);
  }
  EXPECT_EQ(row(v, "a"), (std::vector<float>{1, 0})) << "a refused job leaves the vectors as they were";
}

TEST(Retrofit, AnchorsStayAndOthersMoveTowardsTheirNeighbours) {
  // walk (anchored) <- stroll (in the corpus, alpha 1) <- amble (outside it, alpha 0); odd has no neighbour.
  WordVectors v = make({{"walk", {1, 0}}, {"stroll", {0, 1}}, {"amble", {0, -1}}, {"odd", {3, 3}}});
  RetrofitJob job = job_for(v);
  job.anchored = {true, false, false, false};
  job.neighbours = {{1}, {0, 2}, {1}, {}};
  job.alphas = {1.0f, 1.0f, 0.0f, 1.0f};
  job.iterations = 200;
  EXPECT_EQ(job.run(), 2u);
  EXPECT_EQ(row(v, "walk"), (std::vector<float>{1, 0}));
  EXPECT_EQ(row(v, "odd"), (std::vector<float>{3, 3}));
  // Fixed point: amble = stroll; stroll = (stroll^ + (walk + amble) / 2) / 2 -> stroll = (2 stroll^ + walk) / 3.
  const auto s = row(v, "stroll"), a = row(v, "amble");
  EXPECT_NEAR(s[0], 1.0f / 3, 1e-5);
  EXPECT_NEAR(s[1], 2.0f / 3, 1e-5);
  EXPECT_NEAR(a[0], s[0], 1e-5);
  EXPECT_NEAR(a[1], s[1], 1e-5);
}

TEST(Retrofit, OneIterationIsTheFormulaAndRowOrderDoesNotMatter) {
  const struct {
    float alpha;
    std::vector<float> expected_b;  // b^ = (0, 2), neighbours a = (4, 0) and c = (0, -2)
  } cases[] = {{1.0f, {1.0f, 0.5f}}, {3.0f, {0.5f, 1.25f}}, {0.25f, {1.6f, -0.4f}}};
  for (const auto& c : cases) {
    WordVectors v = make({{"a", {4, 0}}, {"b", {0, 2}}, {"c", {0, -2}}});
    RetrofitJob job = job_for(v);
    job.anchored = {true, false, true};
    job.neighbours = {{1}, {0, 2}, {1}};
    job.alpha = c.alpha;
    job.iterations = 1;
    job.run();
    const auto b = row(v, "b");
    EXPECT_NEAR(b[0], c.expected_b[0], 1e-6) << c.alpha;
    EXPECT_NEAR(b[1], c.expected_b[1], 1e-6) << c.alpha;

    // The same graph with the rows in another order gives the same vectors (Jacobi, not Gauss-Seidel).
    WordVectors w = make({{"c", {0, -2}}, {"b", {0, 2}}, {"a", {4, 0}}});
    RetrofitJob other = job_for(w);
    other.anchored = {true, false, true};
    other.neighbours = {{1}, {2, 0}, {1}};
    other.alpha = c.alpha;
    other.iterations = 1;
    other.run();
    EXPECT_EQ(row(w, "b"), b);
  }
}

TEST(WordNetRelations, RefusesBadInput) {
  WordNetRelationsConfig missing;
  missing.wordnet.dir = "/nonexistent/wordnet";
  expect_error_with([&] { WordNetRelations::load(missing); }, {"/nonexistent/wordnet", "WordNet folder not found"});
  WordNetRelationsConfig senses;
  senses.max_senses = 0;
  expect_error_with([&] { WordNetRelations::load(senses); }, {"max_senses"});
  // A folder with an index that is not WordNet's.
  const auto dir = std::filesystem::temp_directory_path() / "t2m_retrofit_test_bad_wordnet";
  std::filesystem::create_directories(dir);
  for (const char* f : {"index.noun", "index.verb", "index.adj", "index.adv", "data.noun", "data.verb", "data.adj", "data.adv"})
    std::ofstream(dir / f) << "";
  std::ofstream(dir / "index.verb") << "walk v x 0\n";
  WordNetRelationsConfig bad;
  bad.wordnet.dir = dir;
  expect_error_with([&] { WordNetRelations::load(bad); }, {"index.verb", "line 1", "malformed index line"});
  std::filesystem::remove_all(dir);
}

TEST(WordNetRelations, RelatesWordsTheCaptionsMiss) {
  REQUIRE_WORDNET();
  const auto wn = WordNetRelations::load({});
  const struct {
    const char* word;
    std::vector<const char*> has;
    std::vector<const char*> not_has;
  } cases[] = {
      {"stroll", {"walk", "saunter"}, {"stroll", "run"}},
      {"veer", {"turn", "swerve", "curve"}, {"veer"}},
      {"quickly", {"quick", "rapidly"}, {}},         // an adverb's adjective
      {"greeting", {"greet", "salutation"}, {}},     // a derivation
      {"sprint", {"run", "dash"}, {}},
      {"left", {}, {"right"}},                       // antonyms are not followed
      {"right", {}, {"left"}},
  };
  for (const auto& c : cases) {
    const auto r = wn.related(c.word);
    for (const char* w : c.has) EXPECT_TRUE(has(r, w)) << c.word << " should relate to " << w;
    for (const char* w : c.not_has) EXPECT_FALSE(has(r, w)) << c.word << " should not relate to " << w;
    for (const auto& w : r) {
      EXPECT_EQ(w.find('_'), std::string::npos) << c.word << ": " << w;
      EXPECT_EQ(std::count(r.begin(), r.end(), w), 1) << c.word << ": " << w << " repeated";
    }
  }
  EXPECT_TRUE(wn.related("zzqx").empty());
  EXPECT_TRUE(wn.related("").empty());
  // More senses, more relations.
  WordNetRelationsConfig one;
  one.max_senses = 1;
  EXPECT_LT(WordNetRelations::load(one).related("walk").size(), wn.related("walk").size());
}

TEST(WordNetRelations, NeighboursAreSymmetricAndMoveUnseenWordsTowardsCaptionWords) {
  REQUIRE_WORDNET();
  const auto wn = WordNetRelations::load({});
  // walk and turn are caption words (anchored); stroll and veer are not; "box" WordNet does not relate.
  WordVectors v = make({{"walk", {1, 0, 0}}, {"turn", {0, 1, 0}}, {"stroll", {0, 0, 1}}, {"veer", {0, 0, 1}},
                        {"box", {0, 0, 1}}});
  RetrofitJob job = job_for(v);
  job.neighbours = wordnet_neighbours(v, wn);
  for (std::size_t i = 0; i < v.size(); ++i)
    for (std::size_t j : job.neighbours[i]) {
      const auto& back = job.neighbours[j];
      EXPECT_NE(std::find(back.begin(), back.end(), i), back.end()) << v.words[i] << " - " << v.words[j];
    }
  job.anchored = {true, true, false, false, false};
  job.alphas = {1, 1, 0, 0, 0};  // stroll, veer, box: outside the corpus
  job.run();
  EXPECT_EQ(row(v, "walk"), (std::vector<float>{1, 0, 0}));
  EXPECT_EQ(row(v, "stroll"), (std::vector<float>{1, 0, 0})) << "its only known relation is walk";
  EXPECT_EQ(row(v, "veer"), (std::vector<float>{0, 1, 0})) << "its only known relation is turn";
  EXPECT_EQ(row(v, "box"), (std::vector<float>{0, 0, 1}));
}
