// model/bundle_metrics.h: recording `t2m eval` results in bundle.json. Invalid targets first (no
// bundle.json, a corrupt one), then the table → metrics mapping and a record that keeps the bundle
// loadable with its checksums.
#include "model/bundle_metrics.h"

#include <gtest/gtest.h>

#include <fstream>

#include "bundle_fixture.h"
#include "expect_error.h"

namespace t2m {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

metrics::EvalTable two_rows() {
  metrics::EvalTable t;
  t.dataset = "bandai test";
  metrics::EvalRow real;
  real.name = "Real motions";
  real.replications = 3;
  real.r_precision = {{{0.5, 0.01}, {0.7, 0.02}, {0.8, 0.03}}};
  real.fid = {0.002, 0.0001};
  real.matching_score = {3.1, 0.01};
  real.diversity = {9.5, 0.1};
  metrics::EvalRow gen = real;
  gen.name = "Generated";
  gen.fid = {0.4, 0.02};
  gen.multimodality = metrics::MeanInterval{2.5, 0.05};
  t.rows = {real, gen};
  return t;
}

TEST(BundleMetricsInvalid, NoBundleJson) {
  TempDir tmp;
  test::expect_error_with([&] { bundle::record_metrics(tmp.path, {}); }, {"bundle.json", "cannot read"});
}

TEST(BundleMetricsInvalid, CorruptBundleJson) {
  TempDir tmp;
  std::ofstream(tmp.path / "bundle.json") << "{\"format\": \"t2m-bundle\", \"format_version\": 7}";
  test::expect_error_with([&] { bundle::record_metrics(tmp.path, {}); }, {"bundle.json", "format_version"});
}

TEST(BundleMetrics, OneMetricPerCellNamedByRow) {
  const auto m = bundle::metrics_from_table(two_rows(), "test", "own evaluator");
  // Real: 3 R-precision + FID + MM-Dist + Diversity; Generated: the same + MultiModality.
  ASSERT_EQ(m.size(), 6u + 7u);
  EXPECT_EQ(m[2].name, "Real motions: R-precision top-3");
  EXPECT_DOUBLE_EQ(m[2].value, 0.8);
  EXPECT_DOUBLE_EQ(*m[2].conf95, 0.03);
  EXPECT_EQ(m[2].split, "test");
  EXPECT_EQ(m[2].note, "own evaluator; 3 replications");
  EXPECT_EQ(m.back().name, "Generated: MultiModality");
  EXPECT_DOUBLE_EQ(m.back().value, 2.5);
}

TEST(BundleMetrics, RecordKeepsTheBundleValid) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  TempDir tmp;
  auto fb = test::make_fixture_contents();
  const fs::path dir = tmp.path / "b";
  bundle::write_bundle(dir, fb->contents);
  bundle::record_metrics(dir, bundle::metrics_from_table(two_rows(), "test", ""));
  const bundle::Bundle b = bundle::load_bundle(dir);  // checksums verified
  ASSERT_EQ(b.info.metrics.size(), 13u);
  EXPECT_EQ(b.info.metrics[3].name, "Real motions: FID");
  EXPECT_DOUBLE_EQ(b.info.metrics[3].value, 0.002);
  EXPECT_EQ(b.info.provenance.source, fb->contents.info.provenance.source);
  // Replacing, not appending.
  bundle::record_metrics(dir, {});
  EXPECT_TRUE(bundle::load_bundle(dir).info.metrics.empty());
}

}  // namespace
}  // namespace t2m
