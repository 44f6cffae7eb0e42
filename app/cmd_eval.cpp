// t2m eval: the paper's metrics (R-precision, FID, MM-Dist, Diversity, MultiModality) of a bundle on a
// dataset folder's test split, by the official protocol (model/evaluation.h); the table on stdout in
// the layout of the paper's Tables 2-3, and optionally as JSON.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "app/bundle_option.h"
#include "app/commands.h"
#include "app/torch_commands.h"
#include "model/bundle.h"
#include "model/bundle_metrics.h"
#include "model/eval_table.h"
#include "model/evaluation.h"
#include "skeleton/error.h"
#include "skeleton/progress.h"

namespace t2m::app {
namespace {

namespace fs = std::filesystem;

struct EvalOptions {
  std::string data;
  std::string bundle;
  std::string json;
  bool real_length = false;
  bool markdown = false;
  bool record = false;
  int generation_batch = eval::kDefaultGenerationBatch;
  std::string precision = "auto";
  eval::EvalSettings settings;
};

// "HumanML3D test" style: the data folder's name and the split.
std::string dataset_label(const fs::path& data) {
  fs::path p = fs::absolute(data).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p.filename().string() + " " + eval::kTestSplit;
}

void run_eval(const EvalOptions& o) {
  // Refuse an unwritable --json before hours of work, not after.
  if (!o.json.empty()) {
    const fs::path parent = fs::absolute(o.json).parent_path();
    if (!fs::is_directory(parent)) fail(o.json, "", "the folder " + parent.string() + " does not exist");
  }
  if (!o.settings.motions_log.empty()) {
    const fs::path parent = fs::absolute(o.settings.motions_log).parent_path();
    if (!fs::is_directory(parent))
      fail(o.settings.motions_log.string(), "", "the folder " + parent.string() + " does not exist");
  }
  if (!fs::is_directory(o.data)) fail(o.data, "", "no such dataset folder");
  const bundle::Bundle b = bundle::load_bundle(resolve_bundle_dir(o.bundle));
  eval::Evaluator evaluator(b, o.data, o.settings);
  eval::GeneratorOptions g;
  g.real_length = o.real_length;
  g.batch = o.generation_batch;
  g.threads = o.settings.threads;
  g.precision = generation::parse_precision(o.precision, "--precision");
  eval::GeneratorSource source(b, g);
  const std::string name = o.real_length ? "Generated w/ real length" : "Generated";
  std::fprintf(stderr, "t2m eval: %d test items (%d in whole batches of %d), %d replications, %d threads, %s\n",
               evaluator.items(), evaluator.evaluated_items(), o.settings.batch_size, o.settings.replications,
               o.settings.threads, generation::precision_name(source.precision()));
  const eval::EvalResult r = evaluator.run({{name, &source}}, dataset_label(o.data));
  double seconds = 0;
  for (double s : r.replication_seconds) seconds += s;
  std::fprintf(stderr, "t2m eval: %s per replication, %s in all\n",
               format_duration(seconds / static_cast<double>(r.replication_seconds.size())).c_str(),
               format_duration(seconds).c_str());
  const std::string table = metrics::format_eval_table(
      r.table, o.markdown ? metrics::TableStyle::kMarkdown : metrics::TableStyle::kText);
  std::fputs(table.c_str(), stdout);
  if (!table.empty() && table.back() != '\n') std::fputc('\n', stdout);
  if (!o.json.empty()) {
    metrics::write_eval_table_json(r.table, o.json);
    std::fprintf(stderr, "t2m eval: wrote %s\n", o.json.c_str());
  }
  if (o.record) {
    const std::string note = "t2m eval on " + r.table.dataset + ", the bundle's own evaluator, seed " +
                             std::to_string(o.settings.seed) + ", " + std::to_string(o.settings.threads) + " threads" +
                             (o.real_length ? ", real lengths" : ", sampled lengths");
    const std::vector<bundle::Metric> recorded = bundle::metrics_from_table(r.table, eval::kTestSplit, note);
    bundle::record_metrics(b.dir, recorded);
    std::fprintf(stderr, "t2m eval: recorded %zu metrics in %s\n", recorded.size(), (b.dir / bundle::kJsonFile).c_str());
  }
}

}  // namespace

void add_eval_command(CLI::App& root) {
  auto o = std::make_shared<EvalOptions>();
  o->settings.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  CLI::App* cmd = root.add_subcommand("eval", kEvalSummary);
  cmd->add_option("--data", o->data, "Dataset folder in the HumanML3D layout (test.txt, new_joint_vecs/, texts/)")
      ->required();
  add_bundle_option(cmd, o->bundle);
  cmd->add_option("--replications", o->settings.replications, "Replications (official: 20)")
      ->capture_default_str();
  cmd->add_option("--json", o->json, "Also write the table as JSON to this file");
  cmd->add_flag("--real-length", o->real_length, "Generate with the test motions' lengths instead of sampled ones");
  cmd->add_option("--threads", o->settings.threads, "Threads for the networks (motions and embeddings do not depend on it; FID may in its 7th digit)")
      ->capture_default_str();
  cmd->add_option("--seed", o->settings.seed, "Seed of every random draw")->capture_default_str();
  cmd->add_flag("--markdown", o->markdown, "Print the table as GitHub Markdown (for a README)");
  cmd->add_flag("--record", o->record, "Write the table into the bundle's bundle.json metrics (replacing them)");
  // The protocol's sizes, for test sets too small for them (the defaults are the official ones).
  cmd->add_option("--diversity-times", o->settings.diversity_times, "Pairs for Diversity")->capture_default_str();
  cmd->add_option("--mm-samples", o->settings.mm_samples, "Texts for MultiModality")->capture_default_str();
  cmd->add_option("--mm-repeats", o->settings.mm_repeats, "Motions per MultiModality text")->capture_default_str();
  cmd->add_option("--mm-times", o->settings.mm_times, "Pairs per MultiModality text")->capture_default_str();
  cmd->add_option("--generation-batch", o->generation_batch, "Motions per generator call (results do not change)")
      ->capture_default_str();
  cmd->add_option("--precision", o->precision, "Generator arithmetic, as t2m sample --precision")->capture_default_str();
  cmd->add_option("--motions-log", o->settings.motions_log,
                  "Also write every generated motion's caption, seed and length as JSON (t2m sample --text CAPTION "
                  "--seed SEED makes it again)");
  cmd->callback([o] { run_eval(*o); });
}

}  // namespace t2m::app
