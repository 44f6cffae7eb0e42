#include "app/timeline_panel.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "skeleton/error.h"

namespace t2m::app {

TimelineRows::TimelineRows() { insert(0); }

TimelineRow& TimelineRows::row(std::size_t i) {
  if (i >= rows_.size()) fail("timeline", "", row_name(i) + ": there are " + std::to_string(rows_.size()) + " rows");
  return rows_[i];
}

const TimelineRow& TimelineRows::row(std::size_t i) const { return const_cast<TimelineRows*>(this)->row(i); }

bool TimelineRows::can_add() const { return rows_.size() < static_cast<std::size_t>(generation::kMaxSegments); }

bool TimelineRows::insert(std::size_t at) {
  if (at > rows_.size() || !can_add()) return false;
  TimelineRow r;
  r.id = next_id_++;
  rows_.insert(rows_.begin() + static_cast<std::ptrdiff_t>(at), std::move(r));
  return true;
}

bool TimelineRows::assign(const std::vector<timeline::SegmentSpec>& segments) {
  if (segments.empty() || segments.size() > static_cast<std::size_t>(generation::kMaxSegments)) return false;
  std::vector<TimelineRow> rows;
  for (const timeline::SegmentSpec& s : segments) {
    TimelineRow r;
    r.id = next_id_++;
    r.text = s.text;
    if (s.length && s.length->seconds) {
      r.length = RowLength::Seconds;
      r.seconds = s.length->value;
    } else if (s.length) {
      r.length = RowLength::Frames;
      r.frames = static_cast<int>(std::lround(s.length->value));
    }
    rows.push_back(std::move(r));
  }
  rows_ = std::move(rows);
  return true;
}

bool TimelineRows::remove(std::size_t i) {
  if (i >= rows_.size() || !can_remove()) return false;
  rows_.erase(rows_.begin() + static_cast<std::ptrdiff_t>(i));
  return true;
}

bool TimelineRows::move(std::size_t i, int delta) {
  if (i >= rows_.size() || (delta != -1 && delta != 1)) return false;
  if (delta < 0 && i == 0) return false;
  if (delta > 0 && i + 1 >= rows_.size()) return false;
  std::swap(rows_[i], rows_[static_cast<std::size_t>(static_cast<std::ptrdiff_t>(i) + delta)]);
  return true;
}

std::string row_name(std::size_t index) { return "row " + std::to_string(index + 1); }

std::string row_problem(const TimelineRow& row, std::size_t index, const TimelineTiming& timing) {
  const std::string where = row_name(index);
  if (row.text.find_first_not_of(" \t\r\n") == std::string::npos) return error_message(where, "", "the text is empty");
  if (row.length != RowLength::Automatic) {
    const timeline::SegmentSpec s = segment_of(row, index);
    if (!std::isfinite(s.length->value)) return error_message(where, "", "the length is not a number");
    try {
      // The pipeline's own check (model/generation.cpp). A transition's lead-in is shortened, never refused.
      generation::resolve_length_frames(*s.length, timing.fps, timing.unit_length, where);
    } catch (const std::exception& e) {
      return e.what();
    }
  }
  if (!row.text_error.empty()) return error_message(where, "", row.text_error);
  return "";
}

std::vector<std::string> row_problems(const TimelineRows& rows, const TimelineTiming& timing) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < rows.size(); ++i) out.push_back(row_problem(rows.rows()[i], i, timing));
  return out;
}

bool timeline_ok(const TimelineRows& rows, const TimelineTiming& timing) {
  const auto p = row_problems(rows, timing);
  return !p.empty() && std::all_of(p.begin(), p.end(), [](const std::string& s) { return s.empty(); });
}

timeline::SegmentSpec segment_of(const TimelineRow& row, std::size_t index) {
  timeline::SegmentSpec s;
  s.text = row.text;
  s.where = row_name(index);
  if (row.length == RowLength::Seconds) s.length = generation::LengthSpec{row.seconds, true};
  if (row.length == RowLength::Frames) s.length = generation::LengthSpec{static_cast<double>(row.frames), false};
  return s;
}

timeline::TimelineRequest timeline_request(const TimelineRows& rows, int num_samples, std::uint64_t seed,
                                           const std::string& transition) {
  timeline::TimelineRequest r;
  r.transition = timeline::transition_by_name(transition, "transition").name;
  for (std::size_t i = 0; i < rows.size(); ++i) r.segments.push_back(segment_of(rows.rows()[i], i));
  r.num_samples = num_samples;
  r.seed = seed;
  return r;
}

std::string timeline_file_text(const std::vector<timeline::SegmentSpec>& segments) {
  std::string out;
  for (const timeline::SegmentSpec& s : segments) {
    std::string len = "NA";
    if (s.length) {
      // The shortest digits that read back as the same double (3.2, not 3.2000000000000002).
      char buf[40];
      for (int digits = 6; digits <= 17; ++digits) {
        std::snprintf(buf, sizeof buf, "%.*g", digits, s.length->value);
        if (std::strtod(buf, nullptr) == s.length->value) break;
      }
      len = std::string(buf) + (s.length->seconds ? "s" : "");
    }
    out += s.text + "#" + len + "\n";
  }
  return out;
}

int segment_at(const std::vector<generation::SegmentResult>& segments, int frame) {
  if (segments.empty()) return -1;
  int at = 0;
  for (std::size_t j = 1; j < segments.size(); ++j)
    if (segments[j].start_frame <= frame) at = static_cast<int>(j);
  return at;
}

int segment_step(const generation::SegmentResult& segment, int frame, int unit_length) {
  if (segment.codes <= 0 || unit_length <= 0) return 0;
  const int local = frame - segment.start_frame;
  return std::clamp(local < 0 ? 0 : local / unit_length, 0, segment.codes - 1);
}

std::vector<float> segment_attention_row(const generation::SegmentResult& segment, int cap_len, int frame,
                                         int unit_length) {
  if (cap_len <= 0 || segment.codes <= 0 ||
      segment.attention.size() != static_cast<std::size_t>(segment.codes) * static_cast<std::size_t>(cap_len))
    return {};
  const int step = segment_step(segment, frame, unit_length);
  const auto first = segment.attention.begin() + static_cast<std::ptrdiff_t>(step) * cap_len;
  return std::vector<float>(first, first + cap_len);
}

}  // namespace t2m::app
