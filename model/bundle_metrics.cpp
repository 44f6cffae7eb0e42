#include "model/bundle_metrics.h"

#include <fstream>
#include <sstream>

#include "skeleton/atomic_file.h"
#include "skeleton/error.h"

namespace t2m::bundle {

namespace {

Metric metric(const std::string& row, const std::string& column, const metrics::MeanInterval& v,
              const std::string& split, const std::string& note) {
  return Metric{row + ": " + column, v.mean, v.interval, split, note};
}

}  // namespace

std::vector<Metric> metrics_from_table(const metrics::EvalTable& table, const std::string& split,
                                       const std::string& note) {
  std::vector<Metric> out;
  for (const metrics::EvalRow& r : table.rows) {
    const std::string n = note + (note.empty() ? "" : "; ") + std::to_string(r.replications) + " replications";
    for (int k = 0; k < metrics::kTopK; ++k)
      out.push_back(metric(r.name, "R-precision top-" + std::to_string(k + 1), r.r_precision[k], split, n));
    out.push_back(metric(r.name, "FID", r.fid, split, n));
    out.push_back(metric(r.name, "Matching score", r.matching_score, split, n));
    out.push_back(metric(r.name, "Diversity", r.diversity, split, n));
    if (r.multimodality) out.push_back(metric(r.name, "MultiModality", *r.multimodality, split, n));
  }
  return out;
}

void record_metrics(const std::filesystem::path& dir, const std::vector<Metric>& metrics) {
  const std::filesystem::path path = dir / kJsonFile;
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path.string(), "", "cannot read (is this a bundle folder?)");
  std::ostringstream text;
  text << in.rdbuf();
  std::vector<std::string> errors;
  BundleInfo info = info_from_json(text.str(), path.string(), errors);
  if (!errors.empty()) {
    std::string msg;
    for (const std::string& e : errors) msg += (msg.empty() ? "" : "; ") + e;
    throw Error(msg);
  }
  info.metrics = metrics;
  write_file_atomic(path, info_to_json(info));
}

}  // namespace t2m::bundle
