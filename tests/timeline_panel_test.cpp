// app/timeline_panel.h: the viewer's Timeline rows without ImGui. Invalid inputs first (operations
// that cannot apply change nothing; every row problem `t2m sample --timeline` would report), then
// table-driven edge cases (reordering, the request's segments, the timeline file round trip,
// frame -> playing segment and its attention step).
#include "app/timeline_panel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "bundle_fixture.h"  // TempDir
#include "expect_error.h"
#include "skeleton/atomic_file.h"
#include "skeleton/error.h"

namespace t2m {
namespace {

using app::RowLength;
using app::TimelineRow;
using app::TimelineRows;

std::vector<std::string> texts(const TimelineRows& rows) {
  std::vector<std::string> out;
  for (const auto& r : rows.rows()) out.push_back(r.text);
  return out;
}

TimelineRows rows_of(const std::vector<std::string>& t) {
  TimelineRows rows;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (i > 0) {
      EXPECT_TRUE(rows.insert(i));
    }
    rows.row(i).text = t[i];
  }
  return rows;
}

generation::SegmentResult segment(int start, int codes, int cap_len) {
  generation::SegmentResult s;
  s.start_frame = start;
  s.codes = codes;
  s.frames = codes * 4;
  for (int step = 0; step < codes; ++step)
    for (int t = 0; t < cap_len; ++t) s.attention.push_back(static_cast<float>(step * 100 + t));
  return s;
}

// ---- invalid inputs --------------------------------------------------------------------------------

TEST(TimelineRowsInvalid, OperationsThatCannotApplyChangeNothing) {
  TimelineRows rows;
  ASSERT_EQ(rows.size(), 1u);  // a new panel has one empty row
  EXPECT_FALSE(rows.remove(0)) << "the last row stays";
  EXPECT_FALSE(rows.remove(1));
  EXPECT_FALSE(rows.insert(2)) << "past the end";
  EXPECT_FALSE(rows.move(0, -1));
  EXPECT_FALSE(rows.move(0, 1));
  EXPECT_FALSE(rows.move(5, 1));
  EXPECT_THROW(rows.row(1), Error);
  rows = rows_of({"a", "b"});
  EXPECT_FALSE(rows.move(0, 2)) << "one place at a time";
  EXPECT_FALSE(rows.move(0, 0));
  EXPECT_FALSE(rows.move(1, 1));
  EXPECT_EQ(texts(rows), (std::vector<std::string>{"a", "b"}));
  // Full: generation::kMaxSegments rows.
  while (rows.can_add()) ASSERT_TRUE(rows.insert(rows.size()));
  EXPECT_EQ(rows.size(), static_cast<std::size_t>(generation::kMaxSegments));
  EXPECT_FALSE(rows.insert(0));
  EXPECT_EQ(rows.size(), static_cast<std::size_t>(generation::kMaxSegments));
  // assign: no segment, or more than the maximum, changes nothing.
  const std::vector<std::string> before = texts(rows);
  EXPECT_FALSE(rows.assign({}));
  EXPECT_FALSE(rows.assign(std::vector<timeline::SegmentSpec>(generation::kMaxSegments + 1, {"a", std::nullopt, ""})));
  EXPECT_EQ(texts(rows), before);
}

TEST(TimelineRowsInvalid, EveryProblemTheCliReportsIsOnItsRow) {
  const app::TimelineTiming t;
  struct Case {
    const char* name;
    std::string text;
    RowLength length;
    double seconds;
    int frames;
    std::size_t index;
    std::string error;  // "" = fine
    const char* expect;  // part of the problem ("" = none)
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<Case> cases = {
      {"empty", "", RowLength::Automatic, 3, 60, 0, "", "row 1: the text is empty"},
      {"blank", " \t ", RowLength::Seconds, 3, 60, 2, "", "row 3: the text is empty"},
      {"too short s", "walk", RowLength::Seconds, 0.1, 60, 0, "", "row 1: 0.1 s = 2 frames is outside 4..196 frames"},
      {"too long s", "walk", RowLength::Seconds, 10.0, 60, 1, "", "row 2: 10 s = 200 frames is outside 4..196 frames"},
      {"negative", "walk", RowLength::Seconds, -1.0, 60, 0, "", "outside 4..196"},
      {"nan", "walk", RowLength::Seconds, nan, 60, 0, "", "row 1: the length is not a number"},
      {"inf", "walk", RowLength::Seconds, inf, 60, 0, "", "row 1: the length is not a number"},
      {"frames 0", "walk", RowLength::Frames, 3, 0, 0, "", "row 1: 0 frames is outside 4..196 frames"},
      {"frames 197", "walk", RowLength::Frames, 3, 197, 0, "", "197 frames is outside"},
      // A transition's lead-in is shortened, so 196 frames fit every row.
      {"later row 196", "walk", RowLength::Frames, 3, 196, 1, "", ""},
      {"later row 9.8 s", "walk", RowLength::Seconds, 9.8, 60, 3, "", ""},
      {"worker", "zzzz", RowLength::Automatic, 3, 60, 1, "no word the model knows", "row 2: no word the model knows"},
      // Fine: a problem of the unused unit is none.
      {"automatic ignores lengths", "walk", RowLength::Automatic, nan, -5, 4, "", ""},
      {"seconds ignore frames", "walk", RowLength::Seconds, 3.2, 0, 0, "", ""},
      {"frames ignore seconds", "walk", RowLength::Frames, nan, 64, 0, "", ""},
      {"first row 196", "walk", RowLength::Frames, 3, 196, 0, "", ""},
      {"later row 188", "walk", RowLength::Frames, 3, 188, 1, "", ""},
      {"4 frames", "walk", RowLength::Frames, 3, 4, 1, "", ""},
      {"0.2 s", "walk", RowLength::Seconds, 0.2, 60, 1, "", ""},
  };
  for (const Case& c : cases) {
    TimelineRow r;
    r.text = c.text;
    r.length = c.length;
    r.seconds = c.seconds;
    r.frames = c.frames;
    r.text_error = c.error;
    const std::string p = app::row_problem(r, c.index, t);
    if (std::string(c.expect).empty())
      EXPECT_EQ(p, "") << c.name;
    else
      EXPECT_NE(p.find(c.expect), std::string::npos) << c.name << ": " << p;
  }
}

TEST(TimelineRowsInvalid, OneBadRowMakesTheTimelineNotOk) {
  const app::TimelineTiming t;
  TimelineRows rows = rows_of({"a man walks", "a man waves"});
  EXPECT_TRUE(app::timeline_ok(rows, t));
  rows.row(1).text = "";
  EXPECT_FALSE(app::timeline_ok(rows, t));
  const auto p = app::row_problems(rows, t);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0], "");
  EXPECT_EQ(p[1], "row 2: the text is empty");
  // The problem follows the row when it moves, named for its new place.
  ASSERT_TRUE(rows.move(1, -1));
  EXPECT_EQ(app::row_problems(rows, t)[0], "row 1: the text is empty");
}

// ---- edge cases ------------------------------------------------------------------------------------

TEST(TimelineRows, InsertRemoveMoveTable) {
  struct Case {
    const char* name;
    std::vector<std::string> start;
    char op;  // i insert, r remove, m move
    std::size_t at;
    int delta;
    std::vector<std::string> want;
  };
  const std::vector<Case> cases = {
      {"insert at the end", {"a", "b"}, 'i', 2, 0, {"a", "b", ""}},
      {"insert at the front", {"a", "b"}, 'i', 0, 0, {"", "a", "b"}},
      {"insert between", {"a", "b"}, 'i', 1, 0, {"a", "", "b"}},
      {"remove first", {"a", "b", "c"}, 'r', 0, 0, {"b", "c"}},
      {"remove last", {"a", "b", "c"}, 'r', 2, 0, {"a", "b"}},
      {"up", {"a", "b", "c"}, 'm', 2, -1, {"a", "c", "b"}},
      {"down", {"a", "b", "c"}, 'm', 0, 1, {"b", "a", "c"}},
      {"down the middle", {"a", "b", "c"}, 'm', 1, 1, {"a", "c", "b"}},
  };
  for (const Case& c : cases) {
    TimelineRows rows = rows_of(c.start);
    std::vector<std::uint64_t> ids;
    for (const auto& r : rows.rows()) ids.push_back(r.id);
    bool ok = false;
    if (c.op == 'i') ok = rows.insert(c.at);
    if (c.op == 'r') ok = rows.remove(c.at);
    if (c.op == 'm') ok = rows.move(c.at, c.delta);
    EXPECT_TRUE(ok) << c.name;
    EXPECT_EQ(texts(rows), c.want) << c.name;
    // Ids are unique and stay with their rows (a row's estimate and ImGui state follow it).
    for (const auto& r : rows.rows()) {
      int same = 0;
      for (const auto& q : rows.rows()) same += q.id == r.id;
      EXPECT_EQ(same, 1) << c.name;
      if (!r.text.empty()) {
        EXPECT_EQ(r.id, ids[static_cast<std::size_t>(r.text[0] - 'a')]) << c.name;
      }
    }
  }
}

TEST(TimelineRows, RequestHasTheSegmentsATimelineFileWouldGive) {
  TimelineRows rows = rows_of({"a man walks", "a man waves#2", "a man kicks"});
  rows.row(1).length = RowLength::Seconds;
  rows.row(1).seconds = 3.2;
  rows.row(2).length = RowLength::Frames;
  rows.row(2).frames = 64;
  const timeline::TimelineRequest r = app::timeline_request(rows, 3, 77);
  EXPECT_EQ(r.num_samples, 3);
  EXPECT_EQ(r.seed, 77u);
  EXPECT_EQ(r.transition, timeline::kDefaultTransition);
  EXPECT_EQ(app::timeline_request(rows, 1, 0, "naive").transition, "naive");
  t2m::test::expect_error_with([&] { app::timeline_request(rows, 1, 0, "blend"); }, {"transition", "blend"});
  ASSERT_EQ(r.segments.size(), 3u);
  EXPECT_FALSE(r.segments[0].length);
  ASSERT_TRUE(r.segments[1].length && r.segments[2].length);
  EXPECT_TRUE(r.segments[1].length->seconds);
  EXPECT_EQ(r.segments[1].length->value, 3.2);
  EXPECT_FALSE(r.segments[2].length->seconds);
  EXPECT_EQ(r.segments[2].length->value, 64.0);
  EXPECT_EQ(r.segments[1].where, "row 2");
  // Written as a timeline file and read back by the CLI's reader: the same segments, exactly.
  test::TempDir tmp;
  const auto file = tmp.path / "timeline.txt";
  const std::string text = app::timeline_file_text(r.segments);
  EXPECT_EQ(text, "a man walks#NA\na man waves#2#3.2s\na man kicks#64\n");
  write_file_atomic(file, text);
  // A history entry reopened: the request's segments back as rows give the same request, new ids.
  TimelineRows again;
  ASSERT_TRUE(again.assign(r.segments));
  ASSERT_EQ(again.size(), 3u);
  EXPECT_EQ(again.row(1).length, RowLength::Seconds);
  EXPECT_EQ(again.row(1).seconds, 3.2);
  EXPECT_EQ(again.row(2).length, RowLength::Frames);
  EXPECT_EQ(again.row(2).frames, 64);
  EXPECT_EQ(again.row(0).length, RowLength::Automatic);
  EXPECT_EQ(app::timeline_file_text(app::timeline_request(again, 3, 77).segments), app::timeline_file_text(r.segments));
  EXPECT_NE(again.row(0).id, again.row(1).id);
  const std::vector<timeline::SegmentSpec> back = timeline::read_timeline(file);
  ASSERT_EQ(back.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back[i].text, r.segments[i].text) << i;
    ASSERT_EQ(back[i].length.has_value(), r.segments[i].length.has_value()) << i;
    if (back[i].length) {
      EXPECT_EQ(back[i].length->value, r.segments[i].length->value) << i;
      EXPECT_EQ(back[i].length->seconds, r.segments[i].length->seconds) << i;
    }
  }
}

TEST(TimelineRows, PlayingSegmentOfAFrame) {
  EXPECT_EQ(app::segment_at({}, 0), -1);
  const std::vector<generation::SegmentResult> segs = {segment(0, 10, 5), segment(40, 3, 6), segment(52, 5, 4)};
  struct Case {
    int frame, segment;
  };
  const std::vector<Case> cases = {{-3, 0}, {0, 0}, {39, 0}, {40, 1}, {51, 1}, {52, 2}, {71, 2}, {500, 2}};
  for (const Case& c : cases) EXPECT_EQ(app::segment_at(segs, c.frame), c.segment) << "frame " << c.frame;
  EXPECT_EQ(app::segment_at({segment(0, 2, 3)}, 1000), 0);
}

TEST(TimelineRows, AttentionStepWithinTheSegment) {
  const generation::SegmentResult s = segment(40, 3, 6);
  struct Case {
    int frame, step;
  };
  const std::vector<Case> cases = {{40, 0}, {43, 0}, {44, 1}, {48, 2}, {51, 2}, {90, 2}, {10, 0}};
  for (const Case& c : cases) {
    EXPECT_EQ(app::segment_step(s, c.frame, 4), c.step) << "frame " << c.frame;
    const std::vector<float> row = app::segment_attention_row(s, 6, c.frame, 4);
    ASSERT_EQ(row.size(), 6u);
    EXPECT_EQ(row[0], static_cast<float>(c.step * 100));
    EXPECT_EQ(row[5], static_cast<float>(c.step * 100 + 5));
  }
  EXPECT_TRUE(app::segment_attention_row(s, 5, 40, 4).empty()) << "weights that do not match cap_len";
  EXPECT_TRUE(app::segment_attention_row(generation::SegmentResult{}, 6, 0, 4).empty());
  EXPECT_EQ(app::segment_step(s, 44, 0), 0);
}

}  // namespace
}  // namespace t2m
