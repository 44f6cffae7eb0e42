#include "model/dataset/splits.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "model/dataset/captions.h"
#include "skeleton/error.h"

namespace t2m::dataset {

const char* split_name(Split s) {
  switch (s) {
    case Split::Train: return "train";
    case Split::Val: return "val";
    case Split::Test: return "test";
  }
  return "?";
}

std::vector<Split> assign_splits(const std::vector<std::string>& strata, std::uint64_t seed,
                                 const SplitConfig& config) {
  if (!(config.val_fraction >= 0 && config.test_fraction > 0 && config.val_fraction + config.test_fraction < 1))
    fail("", "splits", "need val >= 0, test > 0 and val + test < 1");
  std::map<std::string, std::vector<std::size_t>> groups;
  for (std::size_t i = 0; i < strata.size(); ++i) groups[strata[i]].push_back(i);
  std::vector<Split> out(strata.size(), Split::Train);
  for (auto& [name, takes] : groups) {
    std::mt19937_64 rng(clip_seed(seed, "split:" + name));
    for (std::size_t i = takes.size(); i > 1; --i) std::swap(takes[i - 1], takes[rng() % i]);
    const int n = static_cast<int>(takes.size());
    const int test = std::max(1, static_cast<int>(std::lround(config.test_fraction * n)));
    int val = static_cast<int>(std::lround(config.val_fraction * n));
    if (n >= 2) val = std::min(val, n - test - 1);
    val = std::max(0, std::min(val, n - test));
    for (int k = 0; k < n; ++k)
      out[takes[k]] = k < test ? Split::Test : (k < test + val ? Split::Val : Split::Train);
  }
  return out;
}

}  // namespace t2m::dataset
