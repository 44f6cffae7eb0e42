#include "model/dataset/labels.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "skeleton/error.h"

namespace t2m::dataset {
namespace fs = std::filesystem;

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::string read_text(const fs::path& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path.string(), "", "cannot open " + what);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// One cfg list: non-empty lines "dataset-N_label"; returns labels and the shared prefix.
std::vector<std::string> read_cfg_list(const fs::path& path, std::string& prefix) {
  if (!fs::exists(path)) fail(path.string(), "", "label list missing");
  std::istringstream lines(read_text(path, "label list"));
  std::vector<std::string> out;
  std::string line;
  int line_no = 0;
  while (std::getline(lines, line)) {
    ++line_no;
    line = trim(line);
    if (line.empty()) continue;
    const auto us = line.find('_');
    if (us == std::string::npos || us == 0 || us + 1 == line.size())
      fail(path.string(), "line " + std::to_string(line_no), "expected '<dataset>_<label>', got '" + line + "'");
    const std::string p = line.substr(0, us);
    if (prefix.empty()) prefix = p;
    if (p != prefix)
      fail(path.string(), "line " + std::to_string(line_no), "prefix '" + p + "' differs from '" + prefix + "'");
    out.push_back(line.substr(us + 1));
  }
  if (out.empty()) fail(path.string(), "", "label list is empty");
  return out;
}

int label_index(const nlohmann::json& j, const char* field, std::size_t count, const fs::path& path) {
  if (!j.contains(field)) fail(path.string(), field, "missing");
  const auto& v = j.at(field);
  if (!v.is_number_integer()) fail(path.string(), field, "expected an integer, got " + v.dump());
  const long long i = v.get<long long>();
  if (i < 0 || i >= static_cast<long long>(count))
    fail(path.string(), field,
         "index " + std::to_string(i) + " out of range [0, " + std::to_string(count) + ")");
  return static_cast<int>(i);
}

}  // namespace

LabelNames read_label_names(const fs::path& dataset_dir) {
  LabelNames names;
  std::string prefix;
  names.content = read_cfg_list(dataset_dir / "cfg" / "content_label.txt", prefix);
  std::string style_prefix;
  names.style = read_cfg_list(dataset_dir / "cfg" / "style_label.txt", style_prefix);
  if (style_prefix != prefix)
    fail((dataset_dir / "cfg" / "style_label.txt").string(), "",
         "prefix '" + style_prefix + "' differs from content_label.txt's '" + prefix + "'");
  names.dataset = prefix;
  return names;
}

ClipLabel parse_clip_label_json(const std::string& text, const LabelNames& names, const fs::path& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    fail(path.string(), "", std::string("bad JSON: ") + e.what());
  }
  if (!j.is_object()) fail(path.string(), "", "expected a JSON object {\"content\": i, \"style\": j}");
  ClipLabel label;
  label.content = names.content[label_index(j, "content", names.content.size(), path)];
  label.style = names.style[label_index(j, "style", names.style.size(), path)];
  return label;
}

ClipLabel read_clip_label_json(const fs::path& path, const LabelNames& names) {
  if (!fs::exists(path)) fail(path.string(), "", "label file missing");
  return parse_clip_label_json(read_text(path, "label file"), names, path);
}

std::optional<ClipName> parse_clip_name(const std::string& stem, const LabelNames& names) {
  // Labels contain '-' but never '_', so the fields are the '_'-separated parts.
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const auto us = stem.find('_', start);
    parts.push_back(stem.substr(start, us - start));
    if (us == std::string::npos) break;
    start = us + 1;
  }
  if (parts.size() != 4 || parts[0] != names.dataset) return std::nullopt;
  const auto has = [](const std::vector<std::string>& v, const std::string& s) {
    return std::find(v.begin(), v.end(), s) != v.end();
  };
  if (!has(names.content, parts[1]) || !has(names.style, parts[2]) || parts[3].empty()) return std::nullopt;
  return ClipName{parts[0], parts[1], parts[2], parts[3]};
}

std::vector<std::string> split_csv_line(const std::string& line, const fs::path& path, int line_no) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          fields.back() += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        fields.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else if (c != '\r') {
      fields.back() += c;
    }
  }
  if (quoted) fail(path.string(), "line " + std::to_string(line_no), "unterminated quote");
  return fields;
}

std::vector<LabelTableRow> read_label_table(const fs::path& csv) {
  if (!fs::exists(csv)) fail(csv.string(), "", "label table missing");
  std::istringstream lines(read_text(csv, "label table"));
  std::vector<LabelTableRow> rows;
  std::string line;
  int line_no = 0;
  const fs::path base = csv.parent_path();
  while (std::getline(lines, line)) {
    ++line_no;
    if (trim(line).empty()) continue;
    auto f = split_csv_line(line, csv, line_no);
    for (auto& s : f) s = trim(s);
    if (rows.empty() && line_no == 1 && f[0] == "file") continue;  // header
    const std::string where = "line " + std::to_string(line_no);
    if (f.size() != 2 && f.size() != 4)
      fail(csv.string(), where, "expected file,caption[,start,end], got " + std::to_string(f.size()) + " fields");
    if (f[0].empty()) fail(csv.string(), where + ": file", "empty");
    if (f[1].empty()) fail(csv.string(), where + ": caption", "empty");
    if (f[1].find('#') != std::string::npos)
      fail(csv.string(), where + ": caption", "contains '#', the field separator of HumanML3D's text files");
    LabelTableRow row;
    row.line = line_no;
    row.file = fs::path(f[0]).is_absolute() ? fs::path(f[0]) : base / f[0];
    row.caption = f[1];
    if (f.size() == 4) {
      const auto number = [&](const std::string& s, const char* field) {
        if (s.empty()) return 0.0;
        char* end = nullptr;
        const double v = std::strtod(s.c_str(), &end);
        if (end != s.c_str() + s.size() || !(v >= 0.0))
          fail(csv.string(), where + ": " + field, "expected seconds >= 0, got '" + s + "'");
        return v;
      };
      row.start = number(f[2], "start");
      row.end = number(f[3], "end");
      if (!(row.start == 0.0 && row.end == 0.0) && row.end <= row.start)
        fail(csv.string(), where + ": end", "must be after start");
    }
    rows.push_back(std::move(row));
  }
  if (rows.empty()) fail(csv.string(), "", "label table has no rows");
  return rows;
}

}  // namespace t2m::dataset
