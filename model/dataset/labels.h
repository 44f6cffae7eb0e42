// Labels of a motion clip: Bandai-Namco's per-clip JSON ({"content": i, "style": j}, 0-based
// into cfg/content_label.txt and cfg/style_label.txt, also spelled out in the file name
// "dataset-1_{content}_{style}_{take}"), and a generic CSV label table for any BVH folder.
// Every bad input is a t2m::Error naming the file and the field.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace t2m::dataset {

// The two label lists of one Bandai-Namco dataset, with the "dataset-N_" prefix removed.
struct LabelNames {
  std::string dataset;               // "dataset-1" (the prefix shared by the cfg lines)
  std::vector<std::string> content;  // "walk", "walk-left", ...
  std::vector<std::string> style;    // "normal", "happy", ...
};

// Reads <dataset_dir>/cfg/content_label.txt and style_label.txt.
LabelNames read_label_names(const std::filesystem::path& dataset_dir);

struct ClipLabel {
  std::string content;
  std::string style;
};

// Parses one label file. The indices must be integers inside the cfg lists.
ClipLabel parse_clip_label_json(const std::string& text, const LabelNames& names,
                                const std::filesystem::path& path_for_errors);
ClipLabel read_clip_label_json(const std::filesystem::path& path, const LabelNames& names);

// "dataset-1_walk-left_normal_001" -> dataset, content, style, take; nullopt when the stem does
// not follow the pattern or names a label missing from `names`.
struct ClipName {
  std::string dataset, content, style, take;
};
std::optional<ClipName> parse_clip_name(const std::string& stem, const LabelNames& names);

// Generic label table: CSV rows `file,caption[,start,end]` (an optional header row starting
// with "file"; fields may be double-quoted with "" for a quote). file is relative to the table's
// folder unless absolute; start/end are seconds in the source file (empty or both 0: whole clip).
struct LabelTableRow {
  std::filesystem::path file;
  std::string caption;
  double start = 0.0, end = 0.0;
  int line = 0;  // 1-based line in the table, for messages
};
std::vector<LabelTableRow> read_label_table(const std::filesystem::path& csv);

// Splits one CSV record (no embedded newlines); throws for an unterminated quote.
std::vector<std::string> split_csv_line(const std::string& line, const std::filesystem::path& path, int line_no);

}  // namespace t2m::dataset
