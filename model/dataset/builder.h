// `t2m dataset build`: takes (Bandai-Namco folders or a BVH folder with a label table) ->
// a HumanML3D-layout dataset. Per take, on a small pool of threads: BVH -> 22 SMPL joints at
// 20 fps (rig_map) -> windows of <= 196 feature frames -> process_file -> new_joint_vecs, and
// new_joints = recover_from_ric(new_joint_vecs) as HumanML3D does; the mirror 'M<id>' from the
// mirrored joints; 3-5 captions whose direction words are checked against the motion, tagged
// by the text front end. Then ids in take order, stratified take-level splits, official
// Mean/Std, index.csv and summary.txt, and one rename that publishes the folder.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "model/dataset/captions.h"
#include "model/dataset/splits.h"
#include "model/dataset/windows.h"

namespace t2m::dataset {

// Caption -> space-separated `word/UPOS` tokens. Called from several threads at once.
using Tokenize = std::function<std::string(const std::string& caption)>;

struct BuildConfig {
  std::vector<std::filesystem::path> sources;  // Bandai-Namco folders
  std::filesystem::path labels;                // optional label table (file,caption[,start,end])
  std::filesystem::path out;
  std::uint64_t seed = 2022;
  int threads = 0;        // 0: all cores
  bool replace = false;   // replace an existing <out>
  bool mirror = true;     // also write the 'M' mirrored copies
  bool progress = true;   // progress bar on stderr
  WindowConfig windows;
  CaptionConfig captions;
  SplitConfig splits;
  Tokenize tokenize;      // empty: the t2m_text front end (WordNet from /usr/share/wordnet)
  std::FILE* log = stderr;  // warnings for skipped takes; null: silent
};

struct BuildSummary {
  int takes_found = 0;    // BVH files with a label (plus label-table takes)
  int takes_kept = 0;     // takes that gave at least one motion
  std::map<std::string, int> dropped;    // why takes were not used -> count
  std::vector<std::string> warnings;     // each skipped take with its reason
  int motions = 0;        // ids without mirrors (windows of kept takes)
  int motions_total = 0;  // with mirrors
  int captions = 0;       // caption lines, mirrors included
  long long frames = 0;   // feature frames, mirrors included
  double hours = 0;       // frames / 20 fps / 3600
  int vocabulary = 0;     // distinct token words
  std::map<std::string, int> per_content, per_style;  // motions (without mirrors) per label
  std::map<std::string, int> corrected;  // "label -> described" for direction words the motion overrode
  std::map<std::string, int> split_ids;  // ids per split, mirrors included
  double seconds = 0;
  int threads = 0;
};

// Throws t2m::Error for unusable inputs as a whole (no takes, missing cfg, unwritable output);
// single unusable takes are skipped and reported in the summary.
BuildSummary build_dataset(const BuildConfig& config);

std::string format_summary(const BuildSummary& summary);

}  // namespace t2m::dataset
