// t2m train <stage>|all: the official T2M training recipe on the CPU (model/trainer.h).
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/torch_commands.h"
#include "model/trainer.h"
#include "skeleton/error.h"

namespace t2m::app {

void add_train_commands(CLI::App& root, int argc, char** argv) {
  struct Args {
    std::string stage, data, out, config, vectors, words;
    bool resume = false, quiet = false;
    int epochs = 0, threads = -1;
    long long seed = -1;
  };
  auto a = std::make_shared<Args>();
  std::vector<std::string> command(argv, argv + argc);
  auto* cmd = root.add_subcommand("train", kTrainSummary);
  cmd->add_option("STAGE", a->stage, "autoencoder | length | generator | evaluator | all")
      ->required()
      ->check(CLI::IsMember({"autoencoder", "length", "generator", "evaluator", "all"}));
  cmd->add_option("--data", a->data, "dataset folder (new_joint_vecs/, texts/, train/val.txt, Mean/Std.npy)")
      ->required();
  cmd->add_option("--out", a->out, "training folder: checkpoints, meta/ statistics and the bundle")->required();
  cmd->add_option("--config", a->config, "JSON file overriding the official recipe (model/train_config.h)");
  cmd->add_option("--vectors", a->vectors,
                  "word vectors: GloVe text (e.g. tools/train_word_vectors.sh) or a (N, 300) .npy with --words");
  cmd->add_option("--words", a->words, "words.txt for a .npy word vector matrix");
  cmd->add_flag("--resume", a->resume, "continue from the latest checkpoints in --out");
  cmd->add_option("--epochs", a->epochs, "override the epochs of the stage(s) (generator: passes per length)");
  cmd->add_option("--threads", a->threads, "intra-op threads (0: all cores; default from the config: 2)");
  cmd->add_option("--seed", a->seed, "seed of initialisation, batches and noise (default from the config: 0)");
  cmd->add_flag("--quiet", a->quiet, "no progress bar");
  cmd->callback([a, command] {
    train::TrainOptions o;
    o.data = a->data;
    o.out = a->out;
    o.vectors = a->vectors;
    o.words = a->words;
    o.resume = a->resume;
    o.progress = !a->quiet;
    o.command = {[&] {
      std::string s;
      for (const std::string& w : command) s += (s.empty() ? "" : " ") + w;
      return s;
    }()};
    if (!a->config.empty()) o.config = train::read_config(a->config);
    if (a->threads >= 0) o.config.threads = a->threads;
    if (a->seed >= 0) o.config.seed = static_cast<std::uint64_t>(a->seed);
    if (a->epochs > 0) {
      o.config.autoencoder.epochs = o.config.length.epochs = o.config.evaluator.epochs = a->epochs;
      o.config.generator.epochs = a->epochs;
    }
    o.config.validate(a->config.empty() ? "config" : a->config);
    std::vector<train::StageResult> results;
    if (a->stage == "all") {
      results = train::train_all(o);
    } else {
      const train::Stage stage = *train::parse_stage(a->stage);
      results.push_back(train::train_stage(stage, o));
      if (results.back().finished && (stage == train::Stage::Generator || stage == train::Stage::Length ||
                                      stage == train::Stage::Evaluator)) {
        try {
          std::printf("bundle: %s\n", train::write_trained_bundle(o).string().c_str());
        } catch (const Error& e) {
          if (stage != train::Stage::Generator && std::string(e.what()).find("no generator checkpoint") != std::string::npos)
            std::printf("no bundle yet (train the generator to make one)\n");
          else
            throw;
        }
      }
    }
    for (const train::StageResult& r : results) {
      std::printf("%s: %s, %lld steps, %zu epochs, best validation %.5f, %.0f s\n", train::stage_name(r.stage),
                  r.finished ? "finished" : "stopped", static_cast<long long>(r.steps), r.epochs.size(), r.best_val,
                  r.seconds);
    }
  });
}

}  // namespace t2m::app
