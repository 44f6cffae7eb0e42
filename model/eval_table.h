// The result of `t2m eval`: one row per evaluated set ("Real motions", then the generated sets),
// each metric as mean ± 95% interval over the replications, printed in the layout of the paper's
// Tables 2–3 and written as JSON. Torch-free.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "model/metrics.h"

namespace t2m::metrics {

// One evaluated set's metrics in one replication.
struct ReplicationMetrics {
  std::array<double, kTopK> r_precision{};
  double fid = 0.0;
  double matching_score = 0.0;  // MM-Dist
  double diversity = 0.0;
  std::optional<double> multimodality;  // only for generated sets
};

struct EvalRow {
  std::string name;
  int replications = 0;
  std::array<MeanInterval, kTopK> r_precision{};
  MeanInterval fid;
  MeanInterval matching_score;
  MeanInterval diversity;
  std::optional<MeanInterval> multimodality;  // printed as "–" when absent
};

// Mean ± interval of each metric over `runs` (at least one; MultiModality in all runs or in none).
EvalRow summarize(const std::string& name, const std::vector<ReplicationMetrics>& runs);

struct EvalTable {
  std::string dataset;  // e.g. "HumanML3D test"
  std::vector<EvalRow> rows;
};

enum class TableStyle { kText, kMarkdown };

// Columns Methods | Top1 ↑ | Top2 ↑ | Top3 ↑ | FID ↓ | MM-Dist ↓ | Diversity → | MModality ↑, each
// cell "mean ± interval" with `decimals` digits, preceded by a title line naming the dataset and
// the replications. kMarkdown gives a GitHub table for the README.
std::string format_eval_table(const EvalTable& table, TableStyle style = TableStyle::kText, int decimals = 3);

// {"dataset", "interval", "rows": [{"name", "replications", "top1": {"mean", "interval"}, "top2",
// "top3", "fid", "mm_dist", "diversity", "multimodality" (null when absent)}]}; full precision.
std::string eval_table_json(const EvalTable& table);
void write_eval_table_json(const EvalTable& table, const std::filesystem::path& path);  // atomic

// Reads eval_table_json's output; errors name `source` and the field at fault.
EvalTable eval_table_from_json(const std::string& text, const std::string& source);

}  // namespace t2m::metrics
