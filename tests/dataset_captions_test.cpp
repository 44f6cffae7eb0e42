// The parts of the dataset builder that need no motion: label files, captions, mirroring of
// captions, windows, splits, the official statistics and the text line format.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "model/dataset/captions.h"
#include "model/dataset/labels.h"
#include "model/dataset/sources.h"
#include "model/dataset/splits.h"
#include "model/dataset/statistics.h"
#include "model/dataset/text_lines.h"
#include "model/dataset/windows.h"
#include "shared_data.h"
#include "skeleton/error.h"
#include "skeleton/skeleton_def.h"

namespace fs = std::filesystem;
using namespace t2m::dataset;

namespace {

// A scratch folder under the system temp dir, removed at the end of the test.
struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / ("t2m_dataset_captions_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

// Expects a t2m::Error whose message contains every one of `parts`.
template <typename F>
void expect_error(F&& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no error thrown";
  } catch (const t2m::Error& e) {
    const std::string msg = e.what();
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
  }
}

LabelNames small_names() {
  LabelNames n;
  n.dataset = "dataset-1";
  n.content = {"walk", "walk-left", "bow"};
  n.style = {"normal", "happy"};
  return n;
}

const std::vector<std::string> kContents = {
    "walk", "run", "dash", "walk-back", "walk-left", "walk-right", "walk-turn-left", "walk-turn-right",
    "wave-left-hand", "wave-right-hand", "wave-both-hands", "raise-up-left-hand", "raise-up-right-hand",
    "raise-up-both-hands", "bow", "bye", "byebye", "guide", "respond", "call", "punch", "kick", "slash",
    "dance-long", "dance-short"};
const std::vector<std::string> kStyles = {
    "normal", "happy", "sad", "angry", "proud", "not-confident", "masculinity", "masculine", "feminine", "childish",
    "old", "elderly", "tired", "exhausted", "active", "musical", "giant", "chimpira", "youthful"};

bool has_word(const std::string& s, const std::string& w) {
  std::string padded = " " + s + " ";
  for (auto& c : padded)
    if (c == '.' || c == ',') c = ' ';
  return padded.find(" " + w + " ") != std::string::npos;
}

}  // namespace

// ---- invalid input first -------------------------------------------------------------------

TEST(DatasetLabels, MissingCfgNamesTheFile) {
  TempDir tmp;
  expect_error([&] { read_label_names(tmp.path); }, {"content_label.txt", "missing"});
  write(tmp.path / "cfg" / "content_label.txt", "dataset-1_walk\n");
  expect_error([&] { read_label_names(tmp.path); }, {"style_label.txt", "missing"});
}

TEST(DatasetLabels, BadCfgLines) {
  TempDir tmp;
  write(tmp.path / "cfg" / "content_label.txt", "dataset-1_walk\nwalk\n");
  write(tmp.path / "cfg" / "style_label.txt", "dataset-1_normal\n");
  expect_error([&] { read_label_names(tmp.path); }, {"content_label.txt", "line 2"});
  write(tmp.path / "cfg" / "content_label.txt", "dataset-1_walk\ndataset-2_run\n");
  expect_error([&] { read_label_names(tmp.path); }, {"content_label.txt", "line 2", "prefix"});
  write(tmp.path / "cfg" / "content_label.txt", "\n\n");
  expect_error([&] { read_label_names(tmp.path); }, {"content_label.txt", "empty"});
  write(tmp.path / "cfg" / "content_label.txt", "dataset-1_walk\n");
  write(tmp.path / "cfg" / "style_label.txt", "dataset-2_normal\n");
  expect_error([&] { read_label_names(tmp.path); }, {"style_label.txt", "prefix"});
}

TEST(DatasetLabels, BadJsonNamesFileAndField) {
  const LabelNames n = small_names();
  const fs::path p = "x/dataset-1_walk_normal_001.json";
  expect_error([&] { parse_clip_label_json("{\"content\": 3, \"style\": 0}", n, p); },
               {p.string(), "content", "out of range", "[0, 3)"});
  expect_error([&] { parse_clip_label_json("{\"content\": 0, \"style\": -1}", n, p); }, {p.string(), "style", "out of range"});
  expect_error([&] { parse_clip_label_json("{\"content\": 0}", n, p); }, {p.string(), "style", "missing"});
  expect_error([&] { parse_clip_label_json("{\"content\": \"walk\", \"style\": 0}", n, p); }, {"content", "integer"});
  expect_error([&] { parse_clip_label_json("{\"content\": 1.5, \"style\": 0}", n, p); }, {"content", "integer"});
  expect_error([&] { parse_clip_label_json("{\"content\": 0, ", n, p); }, {p.string(), "bad JSON"});
  expect_error([&] { parse_clip_label_json("[0, 1]", n, p); }, {p.string(), "object"});
  expect_error([&] { read_clip_label_json("/nonexistent/a.json", n); }, {"/nonexistent/a.json", "missing"});
}

TEST(DatasetLabels, BadLabelTables) {
  TempDir tmp;
  const fs::path csv = tmp.path / "labels.csv";
  expect_error([&] { read_label_table(csv); }, {"labels.csv", "missing"});
  write(csv, "file,caption\n");
  expect_error([&] { read_label_table(csv); }, {"labels.csv", "no rows"});
  write(csv, "a.bvh,a person walks,1\n");
  expect_error([&] { read_label_table(csv); }, {"labels.csv", "line 1", "fields"});
  write(csv, "a.bvh,\n");
  expect_error([&] { read_label_table(csv); }, {"line 1: caption", "empty"});
  write(csv, "a.bvh,walks # fast\n");
  expect_error([&] { read_label_table(csv); }, {"line 1: caption", "'#'"});
  write(csv, "a.bvh,walks,x,2\n");
  expect_error([&] { read_label_table(csv); }, {"line 1: start", "'x'"});
  write(csv, "a.bvh,walks,3,2\n");
  expect_error([&] { read_label_table(csv); }, {"line 1: end", "after start"});
  write(csv, "a.bvh,\"walks, then\n");
  expect_error([&] { read_label_table(csv); }, {"line 1", "unterminated quote"});
}

TEST(DatasetCaptions, UnknownLabelsAreErrors) {
  expect_error([] { generate_captions("juggle", "normal", 1); }, {"content", "juggle"});
  expect_error([] { generate_captions("walk", "sleepy", 1); }, {"style", "sleepy"});
  CaptionConfig bad;
  bad.min_captions = 4;
  bad.max_captions = 3;
  expect_error([&] { generate_captions("walk", "normal", 1, bad); }, {"captions"});
  CaptionConfig negative;
  negative.plain_captions = -1;
  expect_error([&] { generate_captions("walk", "normal", 1, negative); }, {"captions", "plain_captions"});
}

TEST(DatasetWindows, BadConfig) {
  WindowConfig bad;
  bad.min_feature_frames = 0;
  expect_error([&] { plan_windows(100, bad); }, {"windows"});
}

TEST(DatasetStatistics, NoFramesOrWrongDimension) {
  FeatureMoments m(263);
  expect_error([&] { official_statistics(m, 22); }, {"no frames"});
  expect_error([&] { official_statistics(FeatureMoments(251), 22); }, {"dimension"});
  t2m::FeatureMotion wrong(3, 251);
  expect_error([&] { m.add(wrong); }, {"dimension"});
}

TEST(DatasetTextLines, BadLines) {
  expect_error([] { parse_text_line("a man walks#a/DET man/NOUN#0.0", "t.txt", 3); }, {"t.txt", "line 3", "fields"});
  expect_error([] { parse_text_line("a man walks#a/DET man#0.0#0.0", "t.txt", 1); }, {"t.txt", "tokens", "'man'"});
  expect_error([] { parse_text_line("a man walks#a/DET#x#0.0", "t.txt", 1); }, {"from", "'x'"});
  expect_error([] { parse_text_line("#a/DET#0.0#0.0", "t.txt", 1); }, {"caption", "empty"});
  TextLine bad;
  bad.caption = "a # b";
  expect_error([&] { format_text_line(bad); }, {"caption", "'#'"});
}

// ---- behaviour ------------------------------------------------------------------------------

TEST(DatasetLabels, RealBandaiLabelsAgreeWithFileNames) {
  T2M_REQUIRE_SHARED("data/bandai-namco/dataset-1/cfg/content_label.txt");
  for (const char* ds : {"dataset-1", "dataset-2"}) {
    const fs::path dir = t2m::test::shared_path(std::string("data/bandai-namco/") + ds);
    const LabelNames names = read_label_names(dir);
    EXPECT_EQ(names.dataset, ds);
    EXPECT_EQ(names.content.size(), std::string(ds) == "dataset-1" ? 17u : 10u);
    EXPECT_EQ(names.style.size(), std::string(ds) == "dataset-1" ? 15u : 7u);
    int checked = 0;
    for (const auto& e : fs::directory_iterator(dir / "data")) {
      if (e.path().extension() != ".json") continue;
      const ClipLabel label = read_clip_label_json(e.path(), names);
      const auto parsed = parse_clip_name(e.path().stem().string(), names);
      ASSERT_TRUE(parsed) << e.path();
      EXPECT_EQ(parsed->content, label.content) << e.path();
      EXPECT_EQ(parsed->style, label.style) << e.path();
      EXPECT_TRUE(known_content(label.content)) << label.content;
      EXPECT_TRUE(known_style(label.style)) << label.style;
      ++checked;
    }
    EXPECT_EQ(checked, std::string(ds) == "dataset-1" ? 174 : 2601);
  }
}

TEST(DatasetLabels, ClipNames) {
  const LabelNames n = small_names();
  struct Case {
    const char* stem;
    bool ok;
  } cases[] = {{"dataset-1_walk-left_happy_001", true}, {"dataset-1_bow_normal_12", true},
               {"dataset-2_walk_normal_001", false},    {"dataset-1_walk_sleepy_001", false},
               {"dataset-1_walk_normal", false},        {"dataset-1_walk_normal_001_x", false},
               {"dataset-1_walk_normal_", false}};
  for (const auto& c : cases) EXPECT_EQ(parse_clip_name(c.stem, n).has_value(), c.ok) << c.stem;
  const auto p = parse_clip_name("dataset-1_walk-left_happy_001", n);
  EXPECT_EQ(p->content, "walk-left");
  EXPECT_EQ(p->style, "happy");
  EXPECT_EQ(p->take, "001");
}

TEST(DatasetLabels, LabelTableRows) {
  TempDir tmp;
  const fs::path csv = tmp.path / "labels.csv";
  write(csv, "file,caption,start,end\nclips/a.bvh,\"a person walks, then stops\",0,0\n/abs/b.bvh,\"says \"\"hi\"\"\",1.5,4\n\n"
             "c.bvh,someone jumps\n");
  const auto rows = read_label_table(csv);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].file, tmp.path / "clips/a.bvh");
  EXPECT_EQ(rows[0].caption, "a person walks, then stops");
  EXPECT_EQ(rows[1].file, fs::path("/abs/b.bvh"));
  EXPECT_EQ(rows[1].caption, "says \"hi\"");
  EXPECT_DOUBLE_EQ(rows[1].start, 1.5);
  EXPECT_DOUBLE_EQ(rows[1].end, 4.0);
  EXPECT_EQ(rows[2].line, 5);
}

TEST(DatasetCaptions, EveryLabelGivesThreeToFiveDistinctCaptions) {
  for (const auto& c : kContents)
    for (const auto& s : kStyles) {
      const auto caps = generate_captions(c, s, clip_seed(7, c + s));
      EXPECT_GE(caps.size(), 3u) << c << " " << s;
      EXPECT_LE(caps.size(), 5u) << c << " " << s;
      EXPECT_EQ(std::set<std::string>(caps.begin(), caps.end()).size(), caps.size()) << c << " " << s;
      for (const auto& cap : caps) {
        for (char ch : cap) EXPECT_FALSE(std::isupper(static_cast<unsigned char>(ch))) << cap;
        EXPECT_EQ(cap.find('#'), std::string::npos) << cap;
        EXPECT_EQ(cap.find("{his}"), std::string::npos) << cap;
        EXPECT_EQ(cap.find("  "), std::string::npos) << cap;
      }
    }
}

TEST(DatasetCaptions, DeterministicForASeed) {
  for (std::uint64_t seed : {0ull, 1ull, 12345ull}) {
    EXPECT_EQ(generate_captions("walk-turn-left", "old", seed), generate_captions("walk-turn-left", "old", seed));
  }
  // Different seeds give different sets for most labels.
  int differ = 0;
  for (const auto& c : kContents) differ += generate_captions(c, "happy", 1) != generate_captions(c, "happy", 2);
  EXPECT_GE(differ, static_cast<int>(kContents.size()) - 2);
  EXPECT_EQ(clip_seed(3, "dataset-1/x"), clip_seed(3, "dataset-1/x"));
  EXPECT_NE(clip_seed(3, "dataset-1/x"), clip_seed(4, "dataset-1/x"));
  EXPECT_NE(clip_seed(3, "dataset-1/x"), clip_seed(3, "dataset-1/y"));
}

TEST(DatasetCaptions, DirectionWordsFollowTheContent) {
  struct Case {
    const char* content;
    std::vector<const char*> any_of;  // every caption has one of these words
    const char* never;                // and never this one
  } cases[] = {
      {"walk-turn-left", {"left"}, "right"},
      {"walk-turn-right", {"right"}, "left"},
      {"walk-left", {"left"}, "right"},
      {"walk-right", {"right"}, "left"},
      {"wave-left-hand", {"left"}, "right"},
      {"raise-up-right-hand", {"right"}, "left"},
      {"raise-up-both-hands", {"both"}, "left"},
      {"walk-back", {"backwards", "backward", "back"}, "forward"},
      {"walk", {"forward", "ahead"}, "backwards"},
      {"dash", {"dashes", "sprints", "runs", "dash", "dashing", "sprinting", "running"}, "walks"},
      {"bye", {"goodbye"}, "left"},
      {"wave-both-hands", {"both"}, "left"},
  };
  for (const auto& c : cases)
    for (const auto& s : kStyles)
      for (std::uint64_t seed = 0; seed < 5; ++seed)
        for (const auto& cap : generate_captions(c.content, s, seed)) {
          bool found = false;
          for (const char* w : c.any_of) found = found || has_word(cap, w);
          EXPECT_TRUE(found) << c.content << ": " << cap;
          EXPECT_FALSE(has_word(cap, c.never)) << c.content << ": " << cap;
        }
}

TEST(DatasetCaptions, StyleShowsInTheCaptions) {
  // Every caption of a styled clip carries the style (so no two styles share a caption), and
  // the normal style adds nothing.
  for (const auto& c : kContents) {
    std::map<std::string, std::string> owner;
    for (const char* s : {"normal", "happy", "sad", "angry", "proud", "not-confident", "masculine", "feminine",
                          "childish", "old", "tired", "active", "musical", "giant", "chimpira", "youthful"})
      for (std::uint64_t seed = 0; seed < 4; ++seed)
        for (const auto& cap : generate_captions(c, s, seed)) {
          const auto [it, fresh] = owner.emplace(cap, s);
          EXPECT_TRUE(fresh || it->second == s) << "'" << cap << "' for " << s << " and " << it->second;
        }
  }
  for (const auto& cap : generate_captions("walk", "old", 3))
    EXPECT_TRUE(cap.find("old") != std::string::npos || cap.find("elderly") != std::string::npos ||
                cap.find("slowly") != std::string::npos || cap.find("feebly") != std::string::npos ||
                cap.find("shuffling") != std::string::npos)
        << cap;
}

TEST(DatasetCaptions, PlainCaptionsDropTheStyleOnly) {
  // Every caption the normal style can give a content (it saturates long before 3000 seeds).
  const auto plain_set = [](const std::string& content) {
    std::set<std::string> all;
    for (std::uint64_t seed = 0; seed < 3000; ++seed)
      for (const auto& cap : generate_captions(content, "normal", seed)) all.insert(cap);
    return all;
  };
  const struct {
    int plain;
    std::size_t expected_plain_max;  // plain captions asked for; never all of a clip's captions
  } cases[] = {{0, 0}, {1, 1}, {2, 2}, {4, 4}};
  for (const char* content : {"walk-back", "dash", "wave-left-hand", "walk-turn-right"}) {
    const std::set<std::string> normal = plain_set(content);
    for (const auto& c : cases)
      for (const char* style : {"sad", "youthful", "elderly", "chimpira"})
        for (std::uint64_t seed = 0; seed < 20; ++seed) {
          CaptionConfig cfg;
          cfg.plain_captions = c.plain;
          const auto styled_only = generate_captions(content, style, seed);
          const auto caps = generate_captions(content, style, seed, cfg);
          ASSERT_EQ(caps.size(), styled_only.size()) << content << " " << style;  // same count, 3-5
          EXPECT_EQ(std::set<std::string>(caps.begin(), caps.end()).size(), caps.size());
          const std::size_t plain = std::min<std::size_t>(c.expected_plain_max, caps.size() - 1);
          for (std::size_t i = 0; i < caps.size(); ++i) {
            const bool is_plain = normal.count(caps[i]) != 0;
            if (i < caps.size() - plain) {
              EXPECT_EQ(caps[i], styled_only[i]) << "styled captions stay as they were";
              EXPECT_FALSE(is_plain) << caps[i];
            } else {
              EXPECT_TRUE(is_plain) << content << " " << style << ": '" << caps[i] << "' carries a style";
            }
          }
        }
  }
  // The normal style has nothing to drop: unchanged.
  CaptionConfig cfg;
  cfg.plain_captions = 2;
  for (std::uint64_t seed = 0; seed < 20; ++seed)
    EXPECT_EQ(generate_captions("walk-back", "normal", seed, cfg), generate_captions("walk-back", "normal", seed));
}

TEST(DatasetCaptions, VariedCaptionsWidenThePhrasingOnly) {
  CaptionConfig varied;
  varied.varied_captions = true;
  // Off is the default: the same captions as without the option.
  for (const auto& c : kContents)
    EXPECT_EQ(generate_captions(c, "sad", 3, CaptionConfig{}), generate_captions(c, "sad", 3)) << c;

  // On: still 3-5 distinct well-formed captions, the direction words of the content, the style in
  // every styled caption, deterministic; more words than without.
  const struct {
    const char* content;
    std::vector<const char*> any_of;
    const char* never;
  } directions[] = {
      {"walk-turn-left", {"left"}, "right"},        {"walk-left", {"left"}, "right"},
      {"wave-right-hand", {"right"}, "left"},       {"raise-up-left-hand", {"left"}, "right"},
      {"raise-up-both-hands", {"both"}, "left"},    {"wave-both-hands", {"both"}, "right"},
      {"walk-back", {"backwards", "backward", "back"}, "forward"},
      {"walk", {"forward", "ahead"}, "backwards"},
      {"dash", {"dashes", "sprints", "runs", "dash", "races", "bursts", "dashing", "sprinting", "running", "racing",
                "bursting"}, "walks"},
      {"bye", {"goodbye", "farewell", "bye"}, "left"},
  };
  for (const auto& d : directions)
    for (const auto& s : kStyles)
      for (std::uint64_t seed = 0; seed < 10; ++seed) {
        const auto caps = generate_captions(d.content, s, seed, varied);
        EXPECT_EQ(caps, generate_captions(d.content, s, seed, varied));
        ASSERT_GE(caps.size(), 3u);
        ASSERT_LE(caps.size(), 5u);
        EXPECT_EQ(std::set<std::string>(caps.begin(), caps.end()).size(), caps.size());
        for (const auto& cap : caps) {
          bool found = false;
          for (const char* w : d.any_of) found = found || has_word(cap, w);
          EXPECT_TRUE(found) << d.content << ": " << cap;
          EXPECT_FALSE(has_word(cap, d.never)) << d.content << ": " << cap;
          EXPECT_EQ(cap.find("{his}"), std::string::npos) << cap;
          EXPECT_EQ(cap.find("  "), std::string::npos) << cap;
          for (char ch : cap) EXPECT_FALSE(std::isupper(static_cast<unsigned char>(ch))) << cap;
        }
      }
  const auto words_of = [](const CaptionConfig& cfg) {
    std::set<std::string> words;
    std::size_t captions = 0, clauses = 0;
    for (const auto& c : kContents)
      for (const auto& s : kStyles)
        for (std::uint64_t seed = 0; seed < 20; ++seed)
          for (const auto& cap : generate_captions(c, s, seed, cfg)) {
            ++captions;
            clauses += cap.find(" while standing ") != std::string::npos || cap.find(" for several meters") != std::string::npos ||
                       cap.find(" to greet someone") != std::string::npos || cap.find(" without stopping") != std::string::npos;
            std::string w;
            for (char ch : cap + " ") {
              if (std::isalpha(static_cast<unsigned char>(ch))) {
                w += ch;
              } else if (!w.empty()) {
                words.insert(w);
                w.clear();
              }
            }
          }
    return std::make_tuple(words, captions, clauses);
  };
  const auto [plain_words, plain_count, plain_clauses] = words_of(CaptionConfig{});
  const auto [varied_words, varied_count, varied_clauses] = words_of(varied);
  EXPECT_EQ(plain_clauses, 0u);
  EXPECT_GT(varied_clauses, varied_count / 40) << "some captions carry a clause";
  EXPECT_GE(varied_words.size(), plain_words.size() + 40);
  for (const char* w : {"woman", "paces", "diagonal", "farewell", "greeting", "treads", "volunteering"})
    EXPECT_TRUE(varied_words.count(w)) << w;
  // The possessive follows the subject.
  for (std::uint64_t seed = 0; seed < 200; ++seed)
    for (const auto& cap : generate_captions("wave-left-hand", "normal", seed, varied)) {
      if (cap.rfind("she ", 0) == 0) {
        EXPECT_EQ(cap.find(" his "), std::string::npos) << cap;
      }
      if (cap.rfind("he ", 0) == 0) {
        EXPECT_EQ(cap.find(" her "), std::string::npos) << cap;
      }
    }

  // The everyday check (tools/everyday_sentences.tsv) measures phrasing the training text does not hold:
  // none of its sentences, and none of its distinctive phrases, is a caption.
  std::ifstream tsv(std::string(T2M_SOURCE_DIR) + "/tools/everyday_sentences.tsv");
  ASSERT_TRUE(tsv) << "tools/everyday_sentences.tsv";
  std::set<std::string> everyday;
  for (std::string line; std::getline(tsv, line);)
    if (!line.empty() && line[0] != '#') everyday.insert(line.substr(0, line.find('\t')));
  EXPECT_GE(everyday.size(), 100u);
  const char* phrases[] = {"strolls", "veers", "backs up", "a few steps", "across the room", "to ask a question",
                           "hello", "in reverse", "retreats", "at a slant", "reaches up", "carrying", "in a hurry",
                           "a normal pace", "celebration", "surrendering", "the crowd", "the camera"};
  for (const auto& c : kContents)
    for (const auto& s : kStyles)
      for (std::uint64_t seed = 0; seed < 20; ++seed)
        for (std::string cap : generate_captions(c, s, seed, varied)) {
          if (!cap.empty() && cap.back() == '.') cap.pop_back();
          EXPECT_FALSE(everyday.count(cap)) << cap;
          for (const char* p : phrases) EXPECT_EQ(cap.find(p), std::string::npos) << cap << " holds '" << p << "'";
        }
}

TEST(DatasetCaptions, SwapLeftRight) {
  const std::pair<const char*, const char*> cases[] = {
      {"a person waves with the left hand.", "a person waves with the right hand."},
      {"someone turns right, then left", "someone turns left, then right"},
      {"a man spins clockwise", "a man spins counterclockwise"},
      {"a man spins counterclockwise", "a man spins clockwise"},
      {"a man spins anticlockwise", "a man spins clockwise"},
      {"the person walks straight ahead", "the person walks straight ahead"},
      {"bright lights, lefty", "bright lights, lefty"},  // whole words only
      {"Left hand up", "Right hand up"},
      {"", ""},
  };
  for (const auto& [in, out] : cases) EXPECT_EQ(swap_left_right(in), out) << in;
  for (const auto& cap : generate_captions("wave-right-hand", "happy", 9)) EXPECT_EQ(swap_left_right(swap_left_right(cap)), cap);
}

TEST(DatasetWindows, Edges) {
  struct Case {
    int frames;
    std::vector<int> lengths;  // feature frames per window
  } cases[] = {{0, {}},         {1, {}},          {40, {}},        {41, {40}},      {100, {99}},
               {197, {196}},    {198, {99, 98}},  {393, {196, 196}}, {394, {131, 131, 131}},
               {1268, {181, 181, 181, 181, 181, 181, 181}}};
  for (const auto& c : cases) {
    const auto w = plan_windows(c.frames);
    ASSERT_EQ(w.size(), c.lengths.size()) << c.frames;
    int covered = 0;
    for (std::size_t i = 0; i < w.size(); ++i) {
      EXPECT_EQ(w[i].end - w[i].begin - 1, c.lengths[i]) << c.frames << " window " << i;
      EXPECT_EQ(w[i].begin, covered) << c.frames;  // windows share one joint frame
      covered = w[i].end - 1;
      EXPECT_LE(w[i].end, c.frames);
    }
    if (!w.empty()) {
      EXPECT_EQ(w.back().end, c.frames);
    }
  }
}

TEST(DatasetSplits, StratifiedDisjointAndSeeded) {
  std::vector<std::string> strata;
  for (int i = 0; i < 390; ++i) strata.push_back("raise-up-both-hands");
  for (int i = 0; i < 15; ++i) strata.push_back("walk-left");
  for (int i = 0; i < 2; ++i) strata.push_back("punch");
  strata.push_back("kick");
  const auto s = assign_splits(strata, 11);
  ASSERT_EQ(s.size(), strata.size());
  std::map<std::string, std::map<Split, int>> count;
  for (std::size_t i = 0; i < s.size(); ++i) count[strata[i]][s[i]]++;
  EXPECT_EQ(count["raise-up-both-hands"][Split::Test], 59);  // round(0.15 * 390)
  EXPECT_EQ(count["raise-up-both-hands"][Split::Val], 20);   // round(0.05 * 390)
  EXPECT_EQ(count["raise-up-both-hands"][Split::Train], 311);
  EXPECT_EQ(count["walk-left"][Split::Test], 2);
  EXPECT_EQ(count["walk-left"][Split::Val], 1);
  EXPECT_EQ(count["punch"][Split::Test], 1);
  EXPECT_EQ(count["punch"][Split::Train], 1);
  EXPECT_EQ(count["kick"][Split::Test], 1);  // a single take still appears in test
  EXPECT_EQ(assign_splits(strata, 11), s);
  EXPECT_NE(assign_splits(strata, 12), s);
  expect_error([&] {
    SplitConfig bad;
    bad.test_fraction = 0.99;
    assign_splits(strata, 1, bad);
  }, {"splits"});
}

TEST(DatasetStatistics, OfficialGroupedStd) {
  const int J = 22, D = 263;
  // Two clips with known values: per-dim mean/std computed directly, then grouped.
  t2m::FeatureMotion a(3, D), b(5, D);
  std::vector<std::vector<double>> all(D);
  for (int f = 0; f < a.num_frames; ++f)
    for (int d = 0; d < D; ++d) all[d].push_back(a.row(f)[d] = std::sin(0.37f * d + f) * (1 + d % 7));
  for (int f = 0; f < b.num_frames; ++f)
    for (int d = 0; d < D; ++d) all[d].push_back(b.row(f)[d] = std::cos(0.11f * d * f) + 0.5f * d);
  FeatureMoments m(D);
  m.add(a);
  FeatureMoments m2(D);
  m2.add(b);
  m.merge(m2);
  EXPECT_EQ(m.count, 8);
  const FeatureStatistics st = official_statistics(m, J);
  std::vector<double> sd(D);
  for (int d = 0; d < D; ++d) {
    double mean = 0, var = 0;
    for (double v : all[d]) mean += v;
    mean /= all[d].size();
    for (double v : all[d]) var += (v - mean) * (v - mean);
    sd[d] = std::sqrt(var / all[d].size());  // numpy's std: ddof 0
    EXPECT_NEAR(st.mean[d], mean, 1e-5) << d;
  }
  const auto groups = feature_groups(J);
  const std::vector<std::pair<int, int>> expected = {{0, 1}, {1, 3}, {3, 4}, {4, 67}, {67, 193}, {193, 259}, {259, 263}};
  EXPECT_EQ(groups, expected);
  for (const auto& [lo, hi] : groups) {
    double avg = 0;
    for (int d = lo; d < hi; ++d) avg += sd[d];
    avg /= hi - lo;
    for (int d = lo; d < hi; ++d) EXPECT_NEAR(st.std[d], avg, 1e-5 * std::max(1.0, avg)) << d;
  }
}

TEST(DatasetStatistics, HumanML3DStdHasThisGroupStructure) {
  // The official Std.npy is constant within exactly these groups (docs/official_t2m.md §5.5).
  T2M_REQUIRE_SHARED("data/humanml3d/Std.npy");
  std::ifstream in(t2m::test::shared_path("data/humanml3d/Std.npy"), std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_EQ(bytes.size(), 128u + 263 * 4);
  const float* std_ = reinterpret_cast<const float*>(bytes.data() + 128);
  for (const auto& [lo, hi] : feature_groups(22)) {
    for (int d = lo; d < hi; ++d) EXPECT_EQ(std_[d], std_[lo]) << d;
    if (lo > 0) {
      EXPECT_NE(std_[lo], std_[lo - 1]) << lo;
    }
  }
  EXPECT_NEAR(std_[0], 0.012825564f, 1e-8);
  EXPECT_NEAR(std_[259], 0.35593265f, 1e-7);
}

TEST(DatasetTextLines, RoundTrip) {
  TextLine t{"a man kicks something or someone with his left leg.", "a/DET man/NOUN kick/VERB", 0.0, 0.0};
  EXPECT_EQ(format_text_line(t), "a man kicks something or someone with his left leg.#a/DET man/NOUN kick/VERB#0.0#0.0");
  t.from = 1.5;
  t.to = 4.0;
  EXPECT_EQ(format_text_line(t), "a man kicks something or someone with his left leg.#a/DET man/NOUN kick/VERB#1.5#4.0");
  const TextLine p = parse_text_line(format_text_line(t), "x", 1);
  EXPECT_EQ(p.caption, t.caption);
  EXPECT_EQ(p.tokens, t.tokens);
  EXPECT_DOUBLE_EQ(p.from, 1.5);
  EXPECT_DOUBLE_EQ(p.to, 4.0);
  EXPECT_DOUBLE_EQ(parse_text_line("a#a/DET#nan#nan", "x", 1).to, 0.0);  // as the official loader
}

TEST(DatasetTextLines, ReadsHumanML3DTexts) {
  T2M_REQUIRE_SHARED("data/humanml3d/texts/000000.txt");
  const auto lines = read_text_file(t2m::test::shared_path("data/humanml3d/texts/000000.txt"));
  ASSERT_EQ(lines.size(), 4u);
  for (const auto& l : lines) EXPECT_NE(l.tokens.find("/"), std::string::npos);
}

TEST(DatasetSources, FileNames) {
  EXPECT_TRUE(is_bvh_name("a.bvh"));
  EXPECT_TRUE(is_bvh_name("a.BVH.GZ"));
  EXPECT_FALSE(is_bvh_name("a.json"));
  EXPECT_FALSE(is_bvh_name("a.bvh.zip"));
  EXPECT_EQ(bvh_stem("dataset-1_bow_active_001.bvh.gz"), "dataset-1_bow_active_001");
  EXPECT_EQ(bvh_stem("x.bvh"), "x");
}
