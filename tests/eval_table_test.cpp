// The evaluation table: invalid summaries and JSON first, then the summary over replications, the
// paper-style printout and the JSON round trip through an atomically written file.
#include "model/eval_table.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

#include "skeleton/error.h"

namespace t2m::metrics {
namespace {

void expect_error(const std::function<void()>& call, const std::string& needle) {
  try {
    call();
    ADD_FAILURE() << "no error; expected one mentioning \"" << needle << "\"";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << "message: " << e.what();
  }
}

ReplicationMetrics run(double base, std::optional<double> mm) {
  ReplicationMetrics m;
  m.r_precision = {0.5 + base, 0.7 + base, 0.8 + base};
  m.fid = 1.0 + base;
  m.matching_score = 3.0 + base;
  m.diversity = 9.0 + base;
  m.multimodality = mm;
  return m;
}

// The paper's HumanML3D rows with made-up intervals.
EvalTable paper_table() {
  EvalTable t;
  t.dataset = "HumanML3D test";
  EvalRow real;
  real.name = "Real motions";
  real.replications = 20;
  real.r_precision = {MeanInterval{0.511, 0.003}, MeanInterval{0.703, 0.003}, MeanInterval{0.797, 0.002}};
  real.fid = {0.002, 0.0};
  real.matching_score = {2.974, 0.008};
  real.diversity = {9.503, 0.065};
  EvalRow ours = real;
  ours.name = "Ours";
  ours.r_precision = {MeanInterval{0.455, 0.003}, MeanInterval{0.636, 0.003}, MeanInterval{0.736, 0.002}};
  ours.fid = {1.087, 0.021};
  ours.matching_score = {3.347, 0.008};
  ours.diversity = {9.175, 0.083};
  ours.multimodality = MeanInterval{2.219, 0.074};
  t.rows = {real, ours};
  return t;
}

TEST(EvalTableInvalid, Summaries) {
  expect_error([] { summarize("Ours", {}); }, "Ours: no replications");
  expect_error([] { summarize("Ours", {run(0, 2.0), run(0, std::nullopt)}); },
               "replication 1 lacks MultiModality");
  expect_error([] { summarize("Real", {run(0, std::nullopt), run(0, 1.0)}); }, "replication 1 has MultiModality");
  ReplicationMetrics nan = run(0, std::nullopt);
  nan.fid = NAN;
  expect_error([&] { summarize("Real", {nan}); }, "NaN");
}

TEST(EvalTableInvalid, Json) {
  expect_error([] { eval_table_from_json("{", "t.json"); }, "t.json: not valid JSON");
  expect_error([] { eval_table_from_json("[]", "t.json"); }, "expected a JSON object");
  expect_error([] { eval_table_from_json("{}", "t.json"); }, "t.json: rows: missing or not an array");
  expect_error([] { eval_table_from_json(R"({"rows":[{"replications":2}]})", "t.json"); },
               "rows[0].name: missing");
  expect_error([] { eval_table_from_json(R"({"rows":[{"name":"a","replications":0}]})", "t.json"); },
               "rows[0].replications: missing or not a positive integer");
  std::string text = eval_table_json(paper_table());
  text.replace(text.find("\"fid\""), 5, "\"fix\"");
  expect_error([&] { eval_table_from_json(text, "t.json"); }, "rows[0].fid: missing");
  std::string bad_mean = eval_table_json(paper_table());
  bad_mean.replace(bad_mean.find("\"mean\": 0.511"), 13, "\"mean\": \"x\"");
  expect_error([&] { eval_table_from_json(bad_mean, "t.json"); }, "rows[0].top1.mean: missing or not a number");
  expect_error([] { write_eval_table_json(paper_table(), "/nonexistent-folder/t.json"); },
               "output folder does not exist");
}

TEST(EvalTable, SummarizeOverReplications) {
  const EvalRow row = summarize("Ours", {run(0.0, 1.0), run(0.1, 3.0)});
  EXPECT_EQ(row.replications, 2);
  EXPECT_NEAR(row.r_precision[0].mean, 0.55, 1e-15);
  EXPECT_NEAR(row.r_precision[2].mean, 0.85, 1e-15);
  EXPECT_NEAR(row.fid.mean, 1.05, 1e-15);
  EXPECT_NEAR(row.matching_score.mean, 3.05, 1e-15);
  EXPECT_NEAR(row.diversity.mean, 9.05, 1e-15);
  // Population std of {0, 0.1} is 0.05: interval 1.96·0.05/√2.
  EXPECT_NEAR(row.fid.interval, 1.96 * 0.05 / std::sqrt(2.0), 1e-12);
  ASSERT_TRUE(row.multimodality.has_value());
  EXPECT_DOUBLE_EQ(row.multimodality->mean, 2.0);
  EXPECT_NEAR(row.multimodality->interval, 1.96 * 1.0 / std::sqrt(2.0), 1e-12);
  EXPECT_FALSE(summarize("Real motions", {run(0, std::nullopt)}).multimodality.has_value());
}

TEST(EvalTable, PaperStylePrintout) {
  const std::string text = format_eval_table(paper_table());
  std::istringstream lines(text);
  std::string title, header, rule, real, ours;
  std::getline(lines, title);
  std::getline(lines, header);
  std::getline(lines, rule);
  std::getline(lines, real);
  std::getline(lines, ours);
  EXPECT_EQ(title, "HumanML3D test (mean ± 95% interval over 20 replications)");
  EXPECT_EQ(header.rfind("Methods", 0), 0u);
  for (const char* h : {"Top1 ↑", "Top2 ↑", "Top3 ↑", "FID ↓", "MM-Dist ↓", "Diversity →", "MModality ↑"})
    EXPECT_NE(header.find(h), std::string::npos) << h;
  EXPECT_EQ(rule.find_first_not_of("- "), std::string::npos);
  EXPECT_EQ(real.rfind("Real motions", 0), 0u);
  EXPECT_NE(real.find("0.511 ± 0.003"), std::string::npos);
  EXPECT_EQ(real.substr(real.size() - 3), "–");  // no MultiModality for real motions
  EXPECT_NE(ours.find("1.087 ± 0.021"), std::string::npos);
  EXPECT_NE(ours.find("2.219 ± 0.074"), std::string::npos);
  // Columns line up: every line has the same display width (count code points, not bytes).
  auto width = [](const std::string& s) {
    std::size_t n = 0;
    for (char c : s) n += (static_cast<unsigned char>(c) & 0xC0) != 0x80;
    return n;
  };
  EXPECT_EQ(width(header), width(rule));
  EXPECT_EQ(width(header), width(real));
  EXPECT_EQ(width(header), width(ours));

  const std::string md = format_eval_table(paper_table(), TableStyle::kMarkdown, 2);
  EXPECT_NE(md.find("**HumanML3D test"), std::string::npos);
  EXPECT_NE(md.find("| Methods"), std::string::npos);
  EXPECT_NE(md.find("|:"), std::string::npos);
  EXPECT_NE(md.find("| Ours"), std::string::npos);
  EXPECT_NE(md.find("2.22 ± 0.07 |"), std::string::npos);
}

TEST(EvalTable, JsonRoundTripThroughAFile) {
  const auto dir = std::filesystem::temp_directory_path() / ("t2m_eval_table_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto path = dir / "eval.json";
  EvalTable table = paper_table();
  table.rows[1].fid.mean = 1.0 / 3.0;  // full precision survives
  write_eval_table_json(table, path);
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\"multimodality\": null"), std::string::npos);
  EXPECT_NE(text.find("\"mm_dist\""), std::string::npos);
  const EvalTable back = eval_table_from_json(text, path.string());
  EXPECT_EQ(back.dataset, "HumanML3D test");
  ASSERT_EQ(back.rows.size(), 2u);
  EXPECT_EQ(back.rows[0].name, "Real motions");
  EXPECT_FALSE(back.rows[0].multimodality.has_value());
  EXPECT_EQ(back.rows[1].fid.mean, 1.0 / 3.0);
  EXPECT_EQ(back.rows[1].r_precision[2].interval, 0.002);
  ASSERT_TRUE(back.rows[1].multimodality.has_value());
  EXPECT_EQ(back.rows[1].multimodality->mean, 2.219);
  EXPECT_EQ(format_eval_table(back), format_eval_table(table));
  std::size_t leftovers = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) leftovers += entry.path() != path;
  EXPECT_EQ(leftovers, 0u);  // no temporary file left behind
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace t2m::metrics
