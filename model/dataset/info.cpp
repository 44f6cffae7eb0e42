#include "model/dataset/info.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include "model/dataset/text_lines.h"
#include "skeleton/error.h"
#include "skeleton/npy.h"

namespace t2m::dataset {
namespace fs = std::filesystem;

DatasetInfo read_dataset_info(const fs::path& dir) {
  const fs::path vecs = dir / "new_joint_vecs";
  if (!fs::is_directory(vecs)) fail(vecs.string(), "", "folder missing (not a HumanML3D-layout dataset)");
  DatasetInfo info;
  bool first = true;
  for (const auto& e : fs::directory_iterator(vecs)) {
    if (e.path().extension() != ".npy") continue;
    const NpyArray a = read_npy(e.path());
    if (a.ndim() != 2) fail(e.path().string(), "shape", "expected (frames, dim)");
    const int frames = static_cast<int>(a.shape[0]);
    if (first) {
      info.feature_dim = static_cast<int>(a.shape[1]);
      info.min_frames = info.max_frames = frames;
      first = false;
    }
    info.min_frames = std::min(info.min_frames, frames);
    info.max_frames = std::max(info.max_frames, frames);
    info.frames += frames;
    info.motions++;
    if (e.path().filename().string()[0] == 'M') info.mirrored++;
  }
  info.hours = info.frames / 20.0 / 3600.0;
  std::set<std::string> words;
  long long caption_words = 0;
  if (fs::is_directory(dir / "texts")) {
    for (const auto& e : fs::directory_iterator(dir / "texts")) {
      if (e.path().extension() != ".txt") continue;
      info.text_files++;
      for (const auto& line : read_text_file(e.path())) {
        info.captions++;
        std::istringstream ss(line.tokens);
        std::string tok;
        while (ss >> tok) {
          words.insert(tok.substr(0, tok.find('/')));
          caption_words++;
        }
      }
    }
  }
  info.vocabulary = static_cast<int>(words.size());
  info.words_per_caption = info.captions ? static_cast<double>(caption_words) / info.captions : 0.0;
  for (const char* list : {"train.txt", "val.txt", "test.txt", "train_val.txt", "all.txt"}) {
    std::ifstream in(dir / list);
    if (!in) continue;
    int n = 0;
    std::string line;
    while (std::getline(in, line))
      if (!line.empty()) n++;
    info.splits[list] = n;
  }
  info.mean_std = fs::exists(dir / "Mean.npy") && fs::exists(dir / "Std.npy");
  return info;
}

std::string format_info(const DatasetInfo& i) {
  char buf[256];
  std::ostringstream o;
  std::snprintf(buf, sizeof buf, "motions: %d (%d mirrored), feature dim %d\n", i.motions, i.mirrored, i.feature_dim);
  o << buf;
  std::snprintf(buf, sizeof buf, "frames: %lld (%d..%d per motion), %.2f h at 20 fps\n", i.frames, i.min_frames,
                i.max_frames, i.hours);
  o << buf;
  std::snprintf(buf, sizeof buf, "texts: %d files, %d captions, %.1f tokens per caption, %d distinct words\n",
                i.text_files, i.captions, i.words_per_caption, i.vocabulary);
  o << buf;
  o << "splits:";
  for (const auto& [name, n] : i.splits) o << " " << name << " " << n;
  o << "\nMean.npy/Std.npy: " << (i.mean_std ? "present" : "missing") << "\n";
  return o.str();
}

}  // namespace t2m::dataset
