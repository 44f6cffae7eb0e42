// Train/val/test assignment by take: every window and mirror of one source file lands in the
// same split, and the takes of each content are split separately (stratified) so that every
// content appears in test. Ratios as HumanML3D's 0.8 : 0.05 : 0.15.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace t2m::dataset {

enum class Split { Train, Val, Test };
const char* split_name(Split s);  // "train", "val", "test"

struct SplitConfig {
  double val_fraction = 0.05;
  double test_fraction = 0.15;
};

// strata[i] is take i's content. Per content with n takes: test = max(1, round(0.15 n)),
// val = round(0.05 n) but never leaving train empty when n >= 2, the rest train; a content
// with a single take goes to test. The order within a content is a seeded shuffle of the
// takes in input order, so the result depends only on the inputs and the seed.
std::vector<Split> assign_splits(const std::vector<std::string>& strata, std::uint64_t seed,
                                 const SplitConfig& config = {});

}  // namespace t2m::dataset
