// Recording evaluation results in a bundle: `t2m eval --record` turns its table into bundle.json
// `metrics` entries (bundle.md), so a bundle carries the numbers it was measured at. bundle.json is not
// in the manifest, so the data files and their checksums stay as they are. Torch-free.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "model/bundle.h"
#include "model/eval_table.h"

namespace t2m::bundle {

// One Metric per row and column of the table: the name says the row ("Generated: R-precision top-3",
// "Real motions: FID"), the note the protocol (`note`), the split `split`.
std::vector<Metric> metrics_from_table(const metrics::EvalTable& table, const std::string& split,
                                       const std::string& note);

// Replaces the `metrics` of `dir`/bundle.json (atomically; every other field kept). Throws t2m::Error
// naming the file when bundle.json is missing or invalid.
void record_metrics(const std::filesystem::path& dir, const std::vector<Metric>& metrics);

}  // namespace t2m::bundle
