#include "model/dataset/statistics.h"

#include <cmath>
#include <string>

#include "skeleton/error.h"
#include "skeleton/skeleton_def.h"

namespace t2m::dataset {

void FeatureMoments::add(const FeatureMotion& motion) {
  if (motion.dim != dim)
    fail("", "features", "dimension " + std::to_string(motion.dim) + " != " + std::to_string(dim));
  if (motion.num_frames == 0) return;
  // The clip's own moments first, then one merge: keeps the sums well conditioned.
  FeatureMoments clip(dim);
  clip.count = motion.num_frames;
  for (int f = 0; f < motion.num_frames; ++f) {
    const float* row = motion.row(f);
    for (int d = 0; d < dim; ++d) clip.mean[d] += row[d];
  }
  for (int d = 0; d < dim; ++d) clip.mean[d] /= static_cast<double>(clip.count);
  for (int f = 0; f < motion.num_frames; ++f) {
    const float* row = motion.row(f);
    for (int d = 0; d < dim; ++d) {
      const double e = row[d] - clip.mean[d];
      clip.m2[d] += e * e;
    }
  }
  merge(clip);
}

void FeatureMoments::merge(const FeatureMoments& other) {
  if (other.count == 0) return;
  if (count == 0) {
    *this = other;
    return;
  }
  if (other.dim != dim)
    fail("", "features", "dimension " + std::to_string(other.dim) + " != " + std::to_string(dim));
  const double n1 = static_cast<double>(count), n2 = static_cast<double>(other.count), n = n1 + n2;
  for (int d = 0; d < dim; ++d) {
    const double delta = other.mean[d] - mean[d];
    mean[d] += delta * n2 / n;
    m2[d] += other.m2[d] + delta * delta * n1 * n2 / n;
  }
  count += other.count;
}

std::vector<std::pair<int, int>> feature_groups(int num_joints) {
  const FeatureLayout l(num_joints);
  return {{l.root_rot_vel, l.root_lin_vel}, {l.root_lin_vel, l.root_y}, {l.root_y, l.ric},
          {l.ric, l.rot6d},                 {l.rot6d, l.local_vel},     {l.local_vel, l.contacts},
          {l.contacts, l.dim}};
}

FeatureStatistics official_statistics(const FeatureMoments& moments, int num_joints) {
  const FeatureLayout layout(num_joints);
  if (moments.dim != layout.dim)
    fail("", "features",
         "dimension " + std::to_string(moments.dim) + " does not fit " + std::to_string(num_joints) + " joints");
  if (moments.count == 0) fail("", "features", "no frames to compute statistics over");
  FeatureStatistics out;
  out.mean.resize(moments.dim);
  out.std.resize(moments.dim);
  std::vector<double> stdev(moments.dim);
  for (int d = 0; d < moments.dim; ++d) {
    out.mean[d] = static_cast<float>(moments.mean[d]);
    stdev[d] = std::sqrt(moments.m2[d] / static_cast<double>(moments.count));
  }
  for (const auto& [b, e] : feature_groups(num_joints)) {
    double sum = 0;
    for (int d = b; d < e; ++d) sum += stdev[d];
    const float avg = static_cast<float>(sum / (e - b));
    for (int d = b; d < e; ++d) out.std[d] = avg;
  }
  return out;
}

}  // namespace t2m::dataset
