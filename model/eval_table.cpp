#include "model/eval_table.h"

#include <algorithm>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "skeleton/atomic_file.h"
#include "skeleton/error.h"

namespace t2m::metrics {
namespace {

using nlohmann::json;

constexpr const char* kIntervalNote = "95% interval: 1.96 * std / sqrt(replications), population std";

// The JSON keys of the metric columns, in table order.
constexpr std::array<const char*, 7> kKeys = {"top1", "top2", "top3", "fid", "mm_dist", "diversity",
                                              "multimodality"};
constexpr std::array<const char*, 7> kHeaders = {"Top1 ↑", "Top2 ↑", "Top3 ↑", "FID ↓",
                                                 "MM-Dist ↓", "Diversity →", "MModality ↑"};

std::array<std::optional<MeanInterval>, 7> cells(const EvalRow& row) {
  return {row.r_precision[0], row.r_precision[1], row.r_precision[2], row.fid, row.matching_score,
          row.diversity, row.multimodality};
}

// Terminal columns of a UTF-8 string (the arrows are one column, three bytes).
std::size_t display_width(const std::string& s) {
  return static_cast<std::size_t>(
      std::count_if(s.begin(), s.end(), [](char c) { return (static_cast<unsigned char>(c) & 0xC0) != 0x80; }));
}

std::string pad(const std::string& s, std::size_t width, bool right_align) {
  const std::string fill(width > display_width(s) ? width - display_width(s) : 0, ' ');
  return right_align ? fill + s : s + fill;
}

std::string format_cell(const std::optional<MeanInterval>& v, int decimals) {
  if (!v) return "–";
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.*f ± %.*f", decimals, v->mean, decimals, v->interval);
  return buf;
}

json to_json(const MeanInterval& v) { return json{{"mean", v.mean}, {"interval", v.interval}}; }

MeanInterval read_interval(const json& j, const std::string& source, const std::string& field) {
  if (!j.is_object()) fail(source, field, "expected an object {\"mean\", \"interval\"}");
  MeanInterval v;
  for (const char* key : {"mean", "interval"}) {
    const auto it = j.find(key);
    if (it == j.end() || !it->is_number()) fail(source, field + "." + key, "missing or not a number");
    (std::string(key) == "mean" ? v.mean : v.interval) = it->get<double>();
  }
  return v;
}

}  // namespace

EvalRow summarize(const std::string& name, const std::vector<ReplicationMetrics>& runs) {
  if (runs.empty()) fail("", name, "no replications to summarize");
  const bool has_mm = runs.front().multimodality.has_value();
  std::array<std::vector<double>, 7> columns;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const ReplicationMetrics& m = runs[r];
    if (m.multimodality.has_value() != has_mm) {
      fail("", name, "replication " + std::to_string(r) + (has_mm ? " lacks" : " has") +
                         " MultiModality unlike replication 0");
    }
    const std::array<double, 6> values = {m.r_precision[0], m.r_precision[1], m.r_precision[2],
                                          m.fid, m.matching_score, m.diversity};
    for (std::size_t c = 0; c < values.size(); ++c) columns[c].push_back(values[c]);
    if (has_mm) columns[6].push_back(*m.multimodality);
  }
  EvalRow row;
  row.name = name;
  row.replications = static_cast<int>(runs.size());
  for (int k = 0; k < kTopK; ++k) row.r_precision[k] = mean_interval(columns[k]);
  row.fid = mean_interval(columns[3]);
  row.matching_score = mean_interval(columns[4]);
  row.diversity = mean_interval(columns[5]);
  if (has_mm) row.multimodality = mean_interval(columns[6]);
  return row;
}

std::string format_eval_table(const EvalTable& table, TableStyle style, int decimals) {
  const bool markdown = style == TableStyle::kMarkdown;
  std::vector<std::vector<std::string>> grid;
  grid.push_back({"Methods"});
  grid.back().insert(grid.back().end(), kHeaders.begin(), kHeaders.end());
  for (const EvalRow& row : table.rows) {
    std::vector<std::string> line = {row.name};
    for (const auto& cell : cells(row)) line.push_back(format_cell(cell, decimals));
    grid.push_back(std::move(line));
  }
  std::vector<std::size_t> widths(grid.front().size(), 0);
  for (const auto& line : grid)
    for (std::size_t c = 0; c < line.size(); ++c) widths[c] = std::max(widths[c], display_width(line[c]));

  std::string out;
  std::string title = table.dataset.empty() ? std::string("Evaluation") : table.dataset;
  if (!table.rows.empty()) {
    title += " (mean ± 95% interval over " + std::to_string(table.rows.front().replications) + " replications)";
  }
  out += (markdown ? "**" + title + "**\n\n" : title + "\n");
  const std::string sep = markdown ? " | " : "  ";
  for (std::size_t r = 0; r < grid.size(); ++r) {
    std::string line = markdown ? "| " : "";
    for (std::size_t c = 0; c < grid[r].size(); ++c) {
      if (c > 0) line += sep;
      line += pad(grid[r][c], widths[c], /*right_align=*/c > 0);
    }
    out += line + (markdown ? " |\n" : "\n");
    if (r == 0) {
      std::string rule = markdown ? "|" : "";
      for (std::size_t c = 0; c < widths.size(); ++c) {
        if (markdown) {
          rule += (c == 0 ? ":" : "") + std::string(widths[c] + 1, '-') + (c > 0 ? ":|" : "|");
        } else {
          rule += (c > 0 ? sep : "") + std::string(widths[c], '-');
        }
      }
      out += rule + "\n";
    }
  }
  return out;
}

std::string eval_table_json(const EvalTable& table) {
  json rows = json::array();
  for (const EvalRow& row : table.rows) {
    json j = {{"name", row.name}, {"replications", row.replications}};
    const auto values = cells(row);
    for (std::size_t c = 0; c < values.size(); ++c) j[kKeys[c]] = values[c] ? to_json(*values[c]) : json(nullptr);
    rows.push_back(std::move(j));
  }
  const json doc = {{"dataset", table.dataset}, {"interval", kIntervalNote}, {"rows", std::move(rows)}};
  return doc.dump(2) + "\n";
}

void write_eval_table_json(const EvalTable& table, const std::filesystem::path& path) {
  write_file_atomic(path, eval_table_json(table));
}

EvalTable eval_table_from_json(const std::string& text, const std::string& source) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception& e) {
    fail(source, "", std::string("not valid JSON: ") + e.what());
  }
  if (!doc.is_object()) fail(source, "", "expected a JSON object");
  EvalTable table;
  if (const auto it = doc.find("dataset"); it != doc.end()) {
    if (!it->is_string()) fail(source, "dataset", "not a string");
    table.dataset = it->get<std::string>();
  }
  const auto rows = doc.find("rows");
  if (rows == doc.end() || !rows->is_array()) fail(source, "rows", "missing or not an array");
  for (std::size_t r = 0; r < rows->size(); ++r) {
    const json& j = (*rows)[r];
    const std::string at = "rows[" + std::to_string(r) + "]";
    if (!j.is_object()) fail(source, at, "expected an object");
    EvalRow row;
    const auto name = j.find("name");
    if (name == j.end() || !name->is_string()) fail(source, at + ".name", "missing or not a string");
    row.name = name->get<std::string>();
    const auto reps = j.find("replications");
    if (reps == j.end() || !reps->is_number_integer() || reps->get<int>() < 1)
      fail(source, at + ".replications", "missing or not a positive integer");
    row.replications = reps->get<int>();
    std::array<MeanInterval, 6> v;
    for (std::size_t c = 0; c < v.size(); ++c) {
      const auto it = j.find(kKeys[c]);
      if (it == j.end()) fail(source, at + "." + kKeys[c], "missing");
      v[c] = read_interval(*it, source, at + "." + kKeys[c]);
    }
    row.r_precision = {v[0], v[1], v[2]};
    row.fid = v[3];
    row.matching_score = v[4];
    row.diversity = v[5];
    const auto mm = j.find(kKeys[6]);
    if (mm != j.end() && !mm->is_null()) row.multimodality = read_interval(*mm, source, at + "." + kKeys[6]);
    table.rows.push_back(std::move(row));
  }
  return table;
}

}  // namespace t2m::metrics
