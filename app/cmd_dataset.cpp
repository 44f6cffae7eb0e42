// t2m dataset build|info: a HumanML3D-layout text-motion dataset from motion capture.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "app/commands.h"
#include "model/dataset/builder.h"
#include "model/dataset/info.h"

namespace t2m::app {

void add_dataset_commands(CLI::App& root) {
  auto* dataset = root.add_subcommand("dataset", "Build and inspect text-motion datasets (HumanML3D layout)");
  dataset->require_subcommand(1);

  struct BuildArgs {
    std::vector<std::string> sources;
    std::string out, labels;
    std::uint64_t seed = 2022;
    int threads = 0;
    int plain_captions = 0;
    bool force = false, no_mirror = false, quiet = false, varied_captions = false;
  };
  auto args = std::make_shared<BuildArgs>();
  auto* build = dataset->add_subcommand(
      "build", "Bandai-Namco BVH folders (or a BVH folder with a label table) -> new_joints/, new_joint_vecs/, "
               "texts/, splits, Mean/Std, index.csv");
  build->add_option("--source", args->sources,
                    "Bandai-Namco folder (dataset-1, dataset-2, or their parent); repeatable")
      ->check(CLI::ExistingDirectory);
  build->add_option("--labels", args->labels, "label table for a plain BVH folder: file,caption[,start,end]")
      ->check(CLI::ExistingFile);
  build->add_option("--out", args->out, "output folder (must not exist unless --force)")->required();
  build->add_option("--seed", args->seed, "seed of captions and splits")->capture_default_str();
  build->add_option("--threads", args->threads, "worker threads (0: all cores)")->capture_default_str();
  build->add_option("--plain-captions", args->plain_captions,
                    "of a styled clip's 3-5 captions, this many without the style (\"a person walks backwards\")")
      ->check(CLI::Range(0, 4))
      ->capture_default_str();
  build->add_flag("--varied-captions", args->varied_captions,
                  "wider phrasing: more verbs and subjects, and clauses of distance or purpose on about a third "
                  "of the captions");
  build->add_flag("--force", args->force, "replace an existing output folder");
  build->add_flag("--no-mirror", args->no_mirror, "skip the mirrored 'M' copies");
  build->add_flag("--quiet", args->quiet, "no progress bar");
  build->callback([args] {
    dataset::BuildConfig cfg;
    for (const auto& s : args->sources) cfg.sources.emplace_back(s);
    cfg.labels = args->labels;
    cfg.out = args->out;
    cfg.seed = args->seed;
    cfg.threads = args->threads;
    cfg.captions.plain_captions = args->plain_captions;
    cfg.captions.varied_captions = args->varied_captions;
    cfg.replace = args->force;
    cfg.mirror = !args->no_mirror;
    cfg.progress = !args->quiet;
    const dataset::BuildSummary summary = dataset::build_dataset(cfg);
    std::printf("%s", dataset::format_summary(summary).c_str());
    std::printf("written: %s\n", cfg.out.c_str());
  });

  auto dir = std::make_shared<std::string>();
  auto* info = dataset->add_subcommand("info", "Counts, frames, hours and words of a HumanML3D-layout folder");
  info->add_option("DIR", *dir, "dataset folder")->required()->check(CLI::ExistingDirectory);
  info->callback([dir] { std::printf("%s", dataset::format_info(dataset::read_dataset_info(*dir)).c_str()); });
}

}  // namespace t2m::app
