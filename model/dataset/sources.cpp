#include "model/dataset/sources.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <system_error>
#include <tuple>

#include "model/dataset/labels.h"
#include "skeleton/error.h"

namespace t2m::dataset {
namespace fs = std::filesystem;
namespace {

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

bool is_dataset_dir(const fs::path& dir) { return fs::is_directory(dir / "cfg"); }

std::vector<fs::path> bvh_files(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec), end;
       !ec && it != end; it.increment(ec)) {
    if (it->is_regular_file() && is_bvh_name(it->path().filename().string())) out.push_back(it->path());
  }
  if (ec) fail(dir.string(), "", "cannot list folder: " + ec.message());
  std::sort(out.begin(), out.end());
  return out;
}

void scan_dataset(const fs::path& dir, TakeList& list) {
  const LabelNames names = read_label_names(dir);  // missing or bad cfg: an error for the dataset
  const std::vector<fs::path> files = bvh_files(dir);
  if (files.empty()) fail(dir.string(), "", "no .bvh or .bvh.gz files");
  for (const auto& file : files) {
    const std::string stem = bvh_stem(file.filename().string());
    const fs::path json = file.parent_path() / (stem + ".json");
    try {
      const ClipLabel label = read_clip_label_json(json, names);
      if (const auto parsed = parse_clip_name(stem, names)) {
        if (parsed->content != label.content)
          fail(json.string(), "content", "'" + label.content + "' but the file name says '" + parsed->content + "'");
        if (parsed->style != label.style)
          fail(json.string(), "style", "'" + label.style + "' but the file name says '" + parsed->style + "'");
      }
      Take t;
      t.file = file;
      t.key = names.dataset + "/" + stem;
      t.content = label.content;
      t.style = label.style;
      list.takes.push_back(std::move(t));
    } catch (const Error& e) {
      list.skipped.push_back({file, e.what()});
    }
  }
}

}  // namespace

bool is_bvh_name(const std::string& name) {
  const std::string l = lower(name);
  return ends_with(l, ".bvh") || ends_with(l, ".bvh.gz");
}

std::string bvh_stem(const std::string& name) {
  const std::string l = lower(name);
  if (ends_with(l, ".bvh.gz")) return name.substr(0, name.size() - 7);
  if (ends_with(l, ".bvh")) return name.substr(0, name.size() - 4);
  return name;
}

TakeList scan_bandai_sources(const std::vector<fs::path>& sources) {
  if (sources.empty()) fail("", "--source", "no source folder given");
  TakeList list;
  for (const auto& src : sources) {
    if (!fs::is_directory(src)) fail(src.string(), "", "source folder does not exist");
    if (is_dataset_dir(src)) {
      scan_dataset(src, list);
      continue;
    }
    std::vector<fs::path> datasets;
    for (const auto& e : fs::directory_iterator(src))
      if (e.is_directory() && is_dataset_dir(e.path())) datasets.push_back(e.path());
    std::sort(datasets.begin(), datasets.end());
    if (datasets.empty()) {
      if (!bvh_files(src).empty())
        fail((src / "cfg" / "content_label.txt").string(), "",
             "label list missing (a BVH folder without Bandai-Namco labels needs --labels FILE.csv)");
      fail(src.string(), "", "no Bandai-Namco dataset (cfg/ and .bvh[.gz] files) in this folder");
    }
    for (const auto& d : datasets) scan_dataset(d, list);
  }
  std::sort(list.takes.begin(), list.takes.end(), [](const Take& a, const Take& b) { return a.key < b.key; });
  for (std::size_t i = 1; i < list.takes.size(); ++i)
    if (list.takes[i].key == list.takes[i - 1].key)
      fail(list.takes[i].file.string(), "", "the same take is also at " + list.takes[i - 1].file.string());
  return list;
}

TakeList scan_label_table(const fs::path& csv) {
  const std::vector<LabelTableRow> rows = read_label_table(csv);
  std::map<std::tuple<std::string, double, double>, std::size_t> index;
  TakeList list;
  for (const auto& row : rows) {
    std::error_code ec;  // a name the OS refuses (too long, ...) is "not found", not an exception
    if (!fs::is_regular_file(row.file, ec)) {
      list.skipped.push_back(
          {row.file, error_message(csv.string(), "line " + std::to_string(row.line) + ": file", "not found: " + row.file.string())});
      continue;
    }
    const auto k = std::make_tuple(row.file.string(), row.start, row.end);
    auto it = index.find(k);
    if (it == index.end()) {
      Take t;
      t.file = row.file;
      t.key = fs::relative(row.file, csv.parent_path()).generic_string();
      if (row.start != 0.0 || row.end != 0.0)
        t.key += "@" + std::to_string(row.start) + "-" + std::to_string(row.end);
      t.content = "custom";
      t.start_s = row.start;
      t.end_s = row.end;
      it = index.emplace(k, list.takes.size()).first;
      list.takes.push_back(std::move(t));
    }
    list.takes[it->second].captions.push_back(row.caption);
  }
  std::sort(list.takes.begin(), list.takes.end(), [](const Take& a, const Take& b) { return a.key < b.key; });
  return list;
}

}  // namespace t2m::dataset
