// `t2m dataset info DIR`: what a HumanML3D-layout folder holds (this builder's output, or
// HumanML3D itself): motions, frames, hours, captions, words, splits.
#pragma once

#include <filesystem>
#include <map>
#include <string>

namespace t2m::dataset {

struct DatasetInfo {
  int motions = 0;          // new_joint_vecs/*.npy
  int mirrored = 0;         // of which 'M' ids
  long long frames = 0;
  int min_frames = 0, max_frames = 0;
  double hours = 0;         // at 20 fps
  int feature_dim = 0;
  int text_files = 0, captions = 0;
  int vocabulary = 0;       // distinct token words
  double words_per_caption = 0;
  std::map<std::string, int> splits;  // list file -> ids
  bool mean_std = false;    // Mean.npy and Std.npy present
};

// Throws t2m::Error naming the file for a missing new_joint_vecs/ folder or a bad file.
DatasetInfo read_dataset_info(const std::filesystem::path& dir);
std::string format_info(const DatasetInfo& info);

}  // namespace t2m::dataset
