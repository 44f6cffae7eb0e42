#include "model/dataset/windows.h"

#include "skeleton/error.h"

namespace t2m::dataset {

std::vector<Window> plan_windows(int num_joint_frames, const WindowConfig& config) {
  if (config.min_feature_frames < 1 || config.max_feature_frames < config.min_feature_frames)
    fail("", "windows", "need 1 <= min_feature_frames <= max_feature_frames");
  const int features = num_joint_frames - 1;
  if (features < config.min_feature_frames) return {};
  const int count = (features + config.max_feature_frames - 1) / config.max_feature_frames;
  const int base = features / count, extra = features % count;
  std::vector<Window> out;
  int begin = 0;
  for (int i = 0; i < count; ++i) {
    const int length = base + (i < extra ? 1 : 0);
    out.push_back({begin, begin + length + 1});
    begin += length;
  }
  return out;
}

}  // namespace t2m::dataset
