// The viewer's Timeline panel without ImGui (the drawing is in viewer.cpp): its rows (a text and a
// length each: automatic = drawn from the text's length distribution, or seconds or frames given),
// adding, removing and reordering them, the checks `t2m sample --timeline` makes of each segment, the
// request the panel sends (the same model/timeline request the CLI builds from a file, so a seed
// gives the same motions), and which segment plays at a frame of a generated sample.
// Torch-free; unit-tested in tests/timeline_panel_test.cpp.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "model/timeline.h"

namespace t2m::app {

enum class RowLength { Automatic, Seconds, Frames };

struct TimelineRow {
  std::uint64_t id = 0;  // stable across reorders: the row's ImGui ids and its length estimate's key
  std::string text;
  RowLength length = RowLength::Automatic;
  double seconds = 3.0;  // when Seconds
  int frames = 60;       // when Frames
  // What the worker found reading `text` (e.g. no word the model knows): "" when fine or not known yet.
  std::string text_error;
};

// The bundle's frame rate and snippet length (4 frames a code), which the length checks use.
struct TimelineTiming {
  double fps = 20.0;
  int unit_length = 4;
};

class TimelineRows {
 public:
  TimelineRows();  // one empty row, as a new panel shows
  const std::vector<TimelineRow>& rows() const { return rows_; }
  std::size_t size() const { return rows_.size(); }
  // The row at `i` (t2m::Error past the end).
  TimelineRow& row(std::size_t i);
  const TimelineRow& row(std::size_t i) const;

  // Each returns false and changes nothing when it cannot: `at` past size(), a full timeline
  // (generation::kMaxSegments rows), the last remaining row, a move past either end.
  bool insert(std::size_t at);  // an empty automatic row at index `at` (size(): at the end)
  bool remove(std::size_t i);
  bool move(std::size_t i, int delta);  // -1: up, +1: down
  bool can_add() const;
  bool can_remove() const { return rows_.size() > 1; }
  // The rows of a request's segments (a history entry reopened): each segment's text and its
  // length, seconds, frames or automatic, as timeline_request made them; new ids. False and
  // nothing changed for no segment or more than generation::kMaxSegments.
  bool assign(const std::vector<timeline::SegmentSpec>& segments);

 private:
  std::vector<TimelineRow> rows_;
  std::uint64_t next_id_ = 1;
};

// What `t2m sample --timeline` would say of row `index` ("" when nothing): an empty text; a given
// length that is not a finite number or lies outside 4..196 frames (generation::resolve_length_frames'
// message); a later row's given length that the cross-fade's lead-in takes past 196 frames; the
// worker's message for its text.
std::string row_problem(const TimelineRow& row, std::size_t index, const TimelineTiming& timing);
// One entry per row.
std::vector<std::string> row_problems(const TimelineRows& rows, const TimelineTiming& timing);
bool timeline_ok(const TimelineRows& rows, const TimelineTiming& timing);
// How rows are named in messages: "row 1", "row 2", ...
std::string row_name(std::size_t index);

// The segment of a row as the timeline file's line `text#3.2s` / `text#64` / `text#NA` reads.
timeline::SegmentSpec segment_of(const TimelineRow& row, std::size_t index);
// The request Generate sends: the rows' segments, `num_samples`, `seed`, the default boundary.
// `transition`: a name of timeline::transitions() (t2m::Error otherwise).
timeline::TimelineRequest timeline_request(const TimelineRows& rows, int num_samples, std::uint64_t seed,
                                           const std::string& transition = timeline::kDefaultTransition);
// Segments as a timeline file says them, one `text#3.2s` / `text#64` / `text#NA` line each, which
// timeline::read_timeline reads back as the same segments (the viewer's export writes it, so
// `t2m sample --timeline` can regenerate what was exported).
std::string timeline_file_text(const std::vector<timeline::SegmentSpec>& segments);

// The segment playing at `frame` of a sample: the last one starting at or before it (frames before
// 0: the first; past the end: the last); -1 without segments.
int segment_at(const std::vector<generation::SegmentResult>& segments, int frame);
// The generator step of `segment` at motion frame `frame`: (frame - start) / unit_length, clamped to
// its codes.
int segment_step(const generation::SegmentResult& segment, int frame, int unit_length);
// That step's attention weights over the segment text's cap_len tokens (empty when they do not match).
std::vector<float> segment_attention_row(const generation::SegmentResult& segment, int cap_len, int frame,
                                         int unit_length);

}  // namespace t2m::app
