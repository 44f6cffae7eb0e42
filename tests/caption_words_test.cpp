// model/caption_words: the training captions' word counts a bundle carries (caption_words.json), the
// words of a text the model was never trained on and the covered words nearest to them, the file's
// place in a bundle (written, listed in the manifest, validated), and counting a dataset split.
// Bad input first, then the cases.
#include "model/caption_words.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bundle_fixture.h"
#include "expect_error.h"
#include "model/bundle.h"
#include "skeleton/atomic_file.h"

namespace fs = std::filesystem;
using namespace t2m;
using bundle::CaptionWords;

namespace {

std::vector<std::string> parse_errors(const std::string& text) {
  std::vector<std::string> errors;
  bundle::caption_words_from_json(text, "cw.json", errors);
  return errors;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

bool mentions(const std::vector<std::string>& errors, const std::string& part) {
  for (const auto& e : errors)
    if (e.find(part) != std::string::npos) return true;
  return false;
}

// The training captions of the fixture bundle's model (as if it had been trained on them): walking,
// turning, kicking, waving, sitting; never jumping, running or throwing.
CaptionWords fixture_captions() {
  CaptionWords w;
  w.add_caption({"a/DET", "man/NOUN", "walk/VERB", "forward/ADV"});
  w.add_caption({"a/DET", "person/NOUN", "turn/VERB", "left/ADV", "and/CCONJ", "walk/VERB", "back/ADV"});
  w.add_caption({"the/DET", "man/NOUN", "kick/VERB", "his/PRON", "right/ADJ", "leg/NOUN"});
  w.add_caption({"a/DET", "person/NOUN", "wave/VERB", "his/PRON", "left/ADJ", "hand/NOUN"});
  w.add_caption({"a/DET", "man/NOUN", "sit/VERB", "down/ADV", "then/ADV", "stand/VERB", "up/ADV"});
  return w;
}

// A vocabulary with hand-made 3-d vectors, so the nearest words are known.
bundle::Vocabulary tiny_vocabulary() {
  bundle::Vocabulary v;
  v.dim = 3;
  auto add = [&](const std::string& w, float x, float y, float z) {
    v.words.push_back(w);
    v.vectors.insert(v.vectors.end(), {x, y, z});
  };
  add("walk", 1.0f, 0.0f, 0.0f);
  add("stroll", 0.9f, 0.1f, 0.0f);  // not covered: never a candidate
  add("run", 0.8f, 0.6f, 0.0f);     // not covered
  add("jog", 0.7f, 0.7f, 0.1f);     // covered
  add("hop", 0.0f, 1.0f, 0.1f);     // covered
  add("jump", 0.0f, 1.0f, 0.0f);    // not covered
  add("kick", 0.1f, 0.2f, 1.0f);    // covered
  add("zero", 0.0f, 0.0f, 0.0f);    // covered, no direction: never a neighbour
  return v;
}

}  // namespace

TEST(CaptionWordsInvalid, ParseProblemsAreNamed) {
  EXPECT_TRUE(mentions(parse_errors("{"), "not valid JSON"));
  EXPECT_TRUE(mentions(parse_errors("[]"), "must be a JSON object"));
  EXPECT_TRUE(mentions(parse_errors(R"({"version":1,"captions":1,"words":{}})"), "cw.json: format"));
  EXPECT_TRUE(mentions(parse_errors(R"({"format":"t2m-caption-words","version":2,"captions":1,"words":{}})"), "version"));
  EXPECT_TRUE(mentions(parse_errors(R"({"format":"t2m-caption-words","version":1,"captions":-1,"words":{}})"), "captions"));
  EXPECT_TRUE(mentions(parse_errors(R"({"format":"t2m-caption-words","version":1,"captions":1,"words":[]})"), "words"));
  EXPECT_TRUE(mentions(parse_errors(R"({"format":"t2m-caption-words","version":1,"captions":1,"split":3,"words":{}})"), "split"));
  const auto bad_words = parse_errors(
      R"({"format":"t2m-caption-words","version":1,"captions":1,"words":{"a b":1,"walk/VERB":2,"x":0,"y":"3","":1}})");
  EXPECT_TRUE(mentions(bad_words, "words.a b"));
  EXPECT_TRUE(mentions(bad_words, "words.walk/VERB"));
  EXPECT_TRUE(mentions(bad_words, "words.x: count must be a positive integer"));
  EXPECT_TRUE(mentions(bad_words, "words.y"));
  EXPECT_EQ(bad_words.size(), 5u);
}

TEST(CaptionWordsInvalid, BundleFileProblems) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  test::TempDir tmp;
  auto fb = test::make_fixture_contents();
  fb->contents.caption_words = fixture_captions();
  const fs::path dir = tmp.path / "b";
  bundle::write_bundle(dir, fb->contents);
  ASSERT_TRUE(bundle::check_bundle(dir).ok());
  const fs::path file = dir / bundle::kCaptionWordsFile;
  const std::string good = read_text(file);
  {
    // Replaced after writing: the manifest's checksum catches it.
    write_file_atomic(file, good.substr(0, good.size() - 3) + " }\n");
    const auto r = bundle::check_bundle(dir);
    EXPECT_TRUE(mentions(r.errors, "caption_words.json")) << r.errors.size();
    write_file_atomic(file, good);
  }
  {
    // Listed but missing.
    fs::remove(file);
    EXPECT_TRUE(mentions(bundle::check_bundle(dir).errors, "missing (the manifest lists it)"));
  }
  {
    // Present but not listed (dropped from the manifest): refused, not silently trusted.
    auto plain = test::make_fixture_contents();
    bundle::write_bundle(tmp.path / "plain", plain->contents);
    write_file_atomic(tmp.path / "plain" / bundle::kCaptionWordsFile, good);
    EXPECT_TRUE(mentions(bundle::check_bundle(tmp.path / "plain").errors, "not in the manifest"));
  }
  {
    // Listed with a malformed body: the parse problems, named by file and field.
    auto again = test::make_fixture_contents();
    bundle::write_bundle(tmp.path / "c", again->contents);
    bundle::CaptionWords w;
    bundle::add_caption_words(tmp.path / "c", w);
    write_file_atomic(tmp.path / "c" / bundle::kCaptionWordsFile, R"({"format":"x","version":1,"captions":0,"words":{}})");
    EXPECT_TRUE(mentions(bundle::check_bundle(tmp.path / "c", {false, true}).errors, "caption_words.json: format"));
  }
  test::expect_error_with([&] { bundle::add_caption_words(tmp.path / "none", fixture_captions()); },
                          {"bundle.json", "missing or unreadable"});
}

TEST(CaptionWords, CountsAndJsonRoundTrip) {
  const CaptionWords w = fixture_captions();
  EXPECT_EQ(w.captions, 5);
  EXPECT_EQ(w.count("a"), 4);
  EXPECT_EQ(w.count("walk"), 2);
  EXPECT_EQ(w.count("jump"), 0);
  std::vector<std::string> errors;
  const CaptionWords back = bundle::caption_words_from_json(bundle::caption_words_to_json(w), "x", errors);
  EXPECT_TRUE(errors.empty());
  EXPECT_EQ(back.counts, w.counts);
  EXPECT_EQ(back.captions, 5);
  EXPECT_EQ(back.split, "train");
}

TEST(CaptionWords, UntrainedWordsAndTheirNearestCoveredWords) {
  CaptionWords covered;
  covered.add_caption({"walk/VERB", "jog/VERB", "hop/VERB", "kick/VERB", "zero/X", "a/DET", "up/ADV"});
  const bundle::Vocabulary v = tiny_vocabulary();
  struct Case {
    std::vector<std::string> tokens;
    std::vector<std::string> words;
    std::vector<std::vector<std::string>> nearest;
  };
  const std::vector<Case> cases = {
      {{"a/DET", "walk/VERB"}, {}, {}},                                    // all covered
      {{"jump/VERB"}, {"jump"}, {{"hop", "jog", "kick"}}},                 // by cosine; uncovered run never offered
      {{"run/VERB", "a/DET", "run/VERB"}, {"run"}, {{"jog", "walk", "hop"}}},  // once, in text order
      {{"stroll/VERB", "jump/VERB"}, {"stroll", "jump"}, {{"walk", "jog", "kick"}, {"hop", "jog", "kick"}}},
      {{"moonwalk/VERB"}, {"moonwalk"}, {{}}},                             // no vector: no neighbours
      {{}, {}, {}},
  };
  for (const Case& c : cases) {
    const auto got = bundle::untrained_words(c.tokens, covered, v, 3);
    ASSERT_EQ(got.size(), c.words.size()) << (c.tokens.empty() ? "" : c.tokens[0]);
    for (std::size_t i = 0; i < got.size(); ++i) {
      EXPECT_EQ(got[i].word, c.words[i]);
      EXPECT_EQ(got[i].nearest, c.nearest[i]) << got[i].word;
    }
  }
  EXPECT_EQ(bundle::untrained_words({"jump/VERB"}, covered, v, 1)[0].nearest, (std::vector<std::string>{"hop"}));
  EXPECT_TRUE(bundle::untrained_words({"jump/VERB"}, covered, v, 0)[0].nearest.empty());
  EXPECT_EQ(bundle::describe_untrained(bundle::untrained_words({"jump/VERB", "moonwalk/X"}, covered, v, 2)),
            "jump (nearest trained: hop, jog); moonwalk");
}

TEST(CaptionWords, TheFixtureBundleCarriesItsTrainingCaptions) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  test::TempDir tmp;
  auto fb = test::make_fixture_contents();
  fb->contents.caption_words = fixture_captions();
  const bundle::BundleInfo info = bundle::write_bundle(tmp.path / "b", fb->contents);
  bool listed = false;
  for (const auto& f : info.manifest) listed |= f.name == bundle::kCaptionWordsFile;
  EXPECT_TRUE(listed);
  const bundle::Bundle b = bundle::load_bundle(tmp.path / "b");
  ASSERT_TRUE(b.caption_words);
  EXPECT_EQ(b.caption_words->counts, fixture_captions().counts);
  // "a person jumps up and down": of its words, only "jump" is in no training caption.
  const auto u = bundle::untrained_words({"a/DET", "person/NOUN", "jump/VERB", "up/ADV", "and/CCONJ", "down/ADV"},
                                         *b.caption_words, b.vocabulary, 3);
  ASSERT_EQ(u.size(), 1u);
  EXPECT_EQ(u[0].word, "jump");
  ASSERT_EQ(u[0].nearest.size(), 3u);
  for (const auto& n : u[0].nearest) EXPECT_GT(b.caption_words->count(n), 0) << n;
  // A bundle without the file loads as before, with nothing known about its captions.
  auto plain = test::make_fixture_contents();
  bundle::write_bundle(tmp.path / "plain", plain->contents);
  EXPECT_FALSE(bundle::load_bundle(tmp.path / "plain").caption_words);
  // Added afterwards (t2m bundle caption-words): listed, checksummed, loaded.
  bundle::add_caption_words(tmp.path / "plain", fixture_captions());
  const auto r = bundle::check_bundle(tmp.path / "plain");
  ASSERT_TRUE(r.ok()) << r.errors.front();
  EXPECT_EQ(r.bundle->caption_words->captions, 5);
}

TEST(CaptionWords, CountsADatasetSplit) {
  test::TempDir tmp;
  const fs::path d = tmp.path / "data";
  fs::create_directories(d / "texts");
  write_file_atomic(d / "train.txt", "000001\n000002\r\n\n");
  write_file_atomic(d / "test.txt", "000003\n");
  write_file_atomic(d / "texts" / "000001.txt",
                    "a man walks forward.#a/DET man/NOUN walk/VERB forward/ADV#0.0#0.0\n"
                    "a person walks.#a/DET person/NOUN walk/VERB#0.0#0.0\n");
  write_file_atomic(d / "texts" / "000002.txt", "someone kicks.#someone/PRON kick/VERB#1.0#2.5\n");
  write_file_atomic(d / "texts" / "000003.txt", "a man jumps.#a/DET man/NOUN jump/VERB#0.0#0.0\n");
  const CaptionWords w = bundle::count_caption_words(d, "train");
  EXPECT_EQ(w.captions, 3);
  EXPECT_EQ(w.count("walk"), 2);
  EXPECT_EQ(w.count("kick"), 1);
  EXPECT_EQ(w.count("jump"), 0);  // test split only
  EXPECT_EQ(bundle::count_caption_words(d, "test").count("jump"), 1);
  test::expect_error_with([&] { bundle::count_caption_words(d, "val"); }, {"val.txt", "missing"});
  write_file_atomic(d / "val.txt", "000009\n");
  test::expect_error_with([&] { bundle::count_caption_words(d, "val"); }, {"000009.txt", "missing"});
}
