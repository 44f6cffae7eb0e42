// The prompt file of `t2m sample --prompts` (model/text/prompt_file): every invalid input gives an
// error naming the file and the line, then the edges of the format (NA, '#' inside captions,
// CRLF, blank lines, seconds, spaces) on files written here.
#include "model/text/prompt_file.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "expect_error.h"

namespace fs = std::filesystem;
using t2m::test::expect_error_with;
using t2m::text::parse_prompt_length;
using t2m::text::read_prompt_file;

namespace {

class PromptFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("t2m_prompt_file_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path file(const std::string& name, const std::string& bytes) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  fs::path dir_;
};

TEST_F(PromptFile, MissingFileOrFolderIsRefusedNamingIt) {
  const fs::path missing = dir_ / "missing.txt";
  expect_error_with([&] { read_prompt_file(missing); }, {missing.string(), "cannot open the prompt file"});
  // A folder opens on Linux but holds no lines.
  expect_error_with([&] { read_prompt_file(dir_); }, {dir_.string(), "no prompts in the file"});
}

TEST_F(PromptFile, InvalidFilesNameTheFileAndLine) {
  struct Case {
    const char* name;
    std::string bytes;
    std::string where;  // "" = the file only, else ": line N"
    std::string problem;
  };
  const std::vector<Case> cases = {
      {"empty", "", "", "no prompts in the file"},
      {"blank_lines_only", "\n  \t\n\r\n", "", "no prompts in the file"},
      {"hash_only", "#\n", ": line 1", "the prompt has no text"},
      {"no_text_before_length", "a person walks#40\n  \t#60\n", ": line 2", "the prompt has no text"},
      {"no_text_before_na", "\n\n #NA\n", ": line 3", "the prompt has no text"},
      {"word_length", "a person walks#forty\n", ": line 1",
       "\"forty\" is not a length: give frames (\"64\") or seconds (\"3.2s\")"},
      {"fractional_frames", "run#12.5\n", ": line 1",
       "\"12.5\": a length in frames must be a whole number (or add 's' for seconds)"},
      {"trailing_junk", "run#64x\n", ": line 1", "\"64x\" is not a length"},
      {"seconds_without_number", "run#s\n", ": line 1", "\"s\" is not a length"},
      {"infinite", "run#inf\n", ": line 1", "\"inf\" is not a length"},
      {"nan", "run#nan\n", ": line 1", "\"nan\" is not a length"},
      {"beyond_double", "run#1e999\n", ": line 1", "\"1e999\" is not a length"},
      {"NA_in_other_case", "run#Na\n", ": line 1", "\"Na\" is not a length"},
      {"bad_line_after_good", "walk#40\nrun#40\r\njump#4 0 x\n", ": line 3", "\"4 0 x\" is not a length"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path p = file(std::string(c.name) + ".txt", c.bytes);
    expect_error_with([&] { read_prompt_file(p); }, {p.string() + c.where + ": " + c.problem});
  }
}

TEST(PromptLength, InvalidLengthsNameTheSource) {
  for (const char* bad : {"", " ", "s", "S", "abc", "1.5", "-0.5", "64frames", "3.2ss", "inf", "-inf", "nan", "1e400"}) {
    SCOPED_TRACE(bad);
    expect_error_with([&] { parse_prompt_length(bad, "--length"); }, {"--length: ", "\"" + std::string(bad) + "\""});
  }
}

TEST(PromptLength, FramesAndSecondsAtTheEdges) {
  // The range (4..196 frames at the bundle's fps) is the sampler's check, not the grammar's.
  struct Case {
    const char* text;
    double value;
    bool seconds;
  };
  const std::vector<Case> cases = {
      {"64", 64, false},   {" 6 4 ", 64, false}, {"0", 0, false},       {"-8", -8, false},
      {"196.0", 196, false}, {"1e2", 100, false}, {"3.2s", 3.2, true},   {"3.2 s", 3.2, true},
      {"9.8S", 9.8, true}, {".5s", 0.5, true},   {"1e308", 1e308, false},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text);
    const auto l = parse_prompt_length(c.text, "x");
    EXPECT_DOUBLE_EQ(l.value, c.value);
    EXPECT_EQ(l.seconds, c.seconds);
  }
}

TEST_F(PromptFile, LinesSplitAtTheLastHash) {
  const fs::path p = file("prompts.txt",
                          "a person walks forward#40\n"
                          "\n"
                          "   \t\n"
                          "a person jumps#NA\n"
                          "someone waves#na\r\n"
                          "a #1 fan cheers#3.2s\n"
                          "no length at all\n"
                          "empty length#\n"
                          "spaced length#  64 \t\n"
                          "last line without newline#8");
  const auto prompts = read_prompt_file(p);
  ASSERT_EQ(prompts.size(), 8u);
  struct Want {
    const char* text;
    int line;
    double frames_or_seconds;  // < 0: no length
    bool seconds;
  };
  const std::vector<Want> want = {
      {"a person walks forward", 1, 40, false}, {"a person jumps", 4, -1, false},
      {"someone waves", 5, -1, false},          {"a #1 fan cheers", 6, 3.2, true},
      {"no length at all", 7, -1, false},       {"empty length", 8, -1, false},
      {"spaced length", 9, 64, false},          {"last line without newline", 10, 8, false},
  };
  for (std::size_t i = 0; i < want.size(); ++i) {
    SCOPED_TRACE(want[i].text);
    EXPECT_EQ(prompts[i].text, want[i].text);
    EXPECT_EQ(prompts[i].where, p.string() + ": line " + std::to_string(want[i].line));
    if (want[i].frames_or_seconds < 0) {
      EXPECT_FALSE(prompts[i].length.has_value());
    } else {
      ASSERT_TRUE(prompts[i].length.has_value());
      EXPECT_DOUBLE_EQ(prompts[i].length->value, want[i].frames_or_seconds);
      EXPECT_EQ(prompts[i].length->seconds, want[i].seconds);
    }
  }
}

TEST_F(PromptFile, TextKeepsItsSpacesAndBytes) {
  // The caption goes to the tokenizer as written (it trims and lowercases), including UTF-8 and
  // a NUL byte; only the length part is trimmed.
  const std::string caption = std::string("  Ein Mensch ge\xC3\xA4ht  \0x", 23);
  const auto prompts = read_prompt_file(file("bytes.txt", caption + "#12\n"));
  ASSERT_EQ(prompts.size(), 1u);
  EXPECT_EQ(prompts[0].text, caption);
  ASSERT_TRUE(prompts[0].length.has_value());
  EXPECT_EQ(prompts[0].length->value, 12);
}

TEST_F(PromptFile, LongFileKeepsEveryLineNumber) {
  std::string bytes;
  for (int i = 0; i < 5000; ++i) bytes += i % 2 ? "\n" : "walk " + std::to_string(i) + "#" + std::to_string(4 + i % 190) + "\n";
  const auto prompts = read_prompt_file(file("long.txt", bytes));
  ASSERT_EQ(prompts.size(), 2500u);
  EXPECT_EQ(prompts.back().text, "walk 4998");
  EXPECT_NE(prompts.back().where.find(": line 4999"), std::string::npos) << prompts.back().where;
}

}  // namespace

// Timelines (`t2m sample|render --timeline`): the same grammar, their own messages, segments in order.
namespace timeline_files {

using t2m::text::read_timeline_file;

class TimelineFile : public PromptFile {};

TEST_F(TimelineFile, InvalidTimelinesNameTheFileAndLine) {
  const fs::path missing = dir_ / "missing.txt";
  expect_error_with([&] { read_timeline_file(missing); }, {missing.string(), "cannot open the timeline file"});
  struct Case {
    const char* name;
    std::string bytes;
    std::string where;
    std::string problem;
  };
  const std::vector<Case> cases = {
      {"empty", "", "", "the timeline has no segment"},
      {"blank", " \n\t\n", "", "the timeline has no segment"},
      {"empty_text", "a person walks#3s\n#2s\n", ": line 2", "the segment has no text"},
      {"bad_length", "walk#3s\nwave#three\n", ": line 2", "\"three\" is not a length"},
      {"fractional_frames", "walk#40.5\n", ": line 1", "\"40.5\": a length in frames must be a whole number"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path p = file(std::string(c.name) + ".txt", c.bytes);
    expect_error_with([&] { read_timeline_file(p); }, {p.string() + c.where + ": " + c.problem});
  }
}

TEST_F(TimelineFile, SegmentsInOrderWithTheirLengths) {
  const fs::path p = file("tl.txt", "a person walks forward#3.2s\r\n\nturns left#64\nwaves with the right hand#NA\nruns\n");
  const auto s = read_timeline_file(p);
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s[0].text, "a person walks forward");
  ASSERT_TRUE(s[0].length);
  EXPECT_TRUE(s[0].length->seconds);
  EXPECT_DOUBLE_EQ(s[0].length->value, 3.2);
  EXPECT_EQ(s[1].where, p.string() + ": line 3");
  EXPECT_FALSE(s[1].length->seconds);
  EXPECT_DOUBLE_EQ(s[1].length->value, 64);
  EXPECT_FALSE(s[2].length);
  EXPECT_FALSE(s[3].length);
  EXPECT_EQ(s[3].text, "runs");
}

}  // namespace timeline_files
