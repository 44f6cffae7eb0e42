// Mean.npy / Std.npy as HumanML3D's cal_mean_variance computes them (docs/official_t2m.md §5.5): the per-dim
// mean and (population) standard deviation over every frame of every feature file, then the
// std replaced by its average within each of the 7 feature groups (root rotation velocity, root
// linear velocity, root height, ric positions, 6D rotations, local velocities, foot contacts).
#pragma once

#include <cstdint>
#include <vector>

#include "skeleton/motion.h"

namespace t2m::dataset {

// Running moments (Chan et al.'s pairwise update) in double, so that partial results from worker
// threads merge exactly in a fixed order.
struct FeatureMoments {
  int dim = 0;
  std::int64_t count = 0;
  std::vector<double> mean, m2;

  explicit FeatureMoments(int dim_ = 0) : dim(dim_), mean(dim_, 0.0), m2(dim_, 0.0) {}
  void add(const FeatureMotion& motion);  // throws t2m::Error if motion.dim != dim
  void merge(const FeatureMoments& other);
};

struct FeatureStatistics {
  std::vector<float> mean, std;
};

// The 7 groups as [begin, end) offsets for a skeleton of num_joints joints.
std::vector<std::pair<int, int>> feature_groups(int num_joints);

// Throws t2m::Error if there are no frames or the dimension does not match num_joints.
FeatureStatistics official_statistics(const FeatureMoments& moments, int num_joints);

}  // namespace t2m::dataset
