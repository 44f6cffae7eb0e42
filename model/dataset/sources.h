// Finding the takes of a build: Bandai-Namco dataset folders (cfg/ label lists, data/ with
// <stem>.bvh or <stem>.bvh.gz and <stem>.json), or any BVH folder described by a label table.
// A take whose own label is unusable is skipped with the reason (file and field) so the build
// can report it; a dataset without its cfg lists, or a folder without any BVH, is an error.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace t2m::dataset {

struct Take {
  std::filesystem::path file;         // the BVH (.bvh or .bvh.gz)
  std::string key;                    // unique, stable: "dataset-1/dataset-1_walk_normal_001"
  std::string content;                // content label ("walk-left"); "custom" for label tables
  std::string style;                  // style label ("old"); "" for label tables
  std::vector<std::string> captions;  // given captions (label tables); empty: generated
  double start_s = 0.0, end_s = 0.0;  // part of the file (label tables); both 0: whole file
};

struct SkippedTake {
  std::filesystem::path file;
  std::string reason;  // "path: field: problem"
};

struct TakeList {
  std::vector<Take> takes;  // sorted by key
  std::vector<SkippedTake> skipped;
};

// True for names ending in .bvh or .bvh.gz (case-insensitive).
bool is_bvh_name(const std::string& name);
// "x.bvh.gz" / "x.bvh" -> "x".
std::string bvh_stem(const std::string& name);

// A source folder is a Bandai-Namco dataset (it has cfg/) or contains such datasets (its
// subfolders have cfg/, e.g. the repository root with dataset-1 and dataset-2).
TakeList scan_bandai_sources(const std::vector<std::filesystem::path>& sources);

// Takes from a label table (labels.h): rows naming the same file and time span form one take
// with several captions. Rows whose file is missing are skipped with a reason.
TakeList scan_label_table(const std::filesystem::path& csv);

}  // namespace t2m::dataset
