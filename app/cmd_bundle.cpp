// t2m bundle check DIR: validates a model bundle (assets_spec/bundle.md) and prints what it holds,
// or every problem found (exit status 1). t2m bundle caption-words DIR --data DATASET: adds the
// training captions' word counts (caption_words.json) to a bundle trained before t2m train wrote them.
#include <cstdio>
#include <string>

#include "app/bundle_option.h"
#include "app/commands.h"
#include "model/bundle.h"

namespace t2m::app {
namespace {

void print_summary(const bundle::Bundle& b) {
  const bundle::BundleInfo& i = b.info;
  std::printf("bundle %s: valid (format version %d)\n", b.dir.string().c_str(), i.format_version);
  std::printf("  skeleton %s, %d features, %g fps, %d frames per code, sampled lengths >= %d codes\n",
              i.skeleton.c_str(), i.feature_dim, i.fps, i.unit_length, i.min_sample_codes);
  std::string comps;
  for (bundle::Component c : i.components) comps += (comps.empty() ? "" : ", ") + std::string(bundle::component_name(c));
  std::size_t params = 0, bytes = 0;
  for (const auto& t : b.weights->tensors()) {
    params += static_cast<std::size_t>(t.numel());
    bytes += t.size;
  }
  std::printf("  components: %s\n", comps.c_str());
  std::printf("  weights: %zu tensors, %zu values, %s storage, %.1f MB\n", b.weights->tensors().size(), params,
              std::string(safetensors::dtype_name(i.weights_dtype)).c_str(), bytes / 1e6);
  const auto& n = i.network;
  std::printf("  network: text %lld, attention %lld, z %lld, codes %lld, prior/posterior/generator %lld/%lld/%lld, "
              "%lld layer(s), length classes %lld\n",
              static_cast<long long>(n.dim_text_hidden), static_cast<long long>(n.dim_att_vec),
              static_cast<long long>(n.dim_z), static_cast<long long>(n.dim_movement_latent),
              static_cast<long long>(n.dim_pri_hidden), static_cast<long long>(n.dim_pos_hidden),
              static_cast<long long>(n.dim_dec_hidden), static_cast<long long>(n.n_layers),
              static_cast<long long>(n.num_classes));
  std::printf("  vocabulary: %zu words x %d\n", b.vocabulary.words.size(), b.vocabulary.dim);
  if (b.caption_words)
    std::printf("  training captions: %lld (%s split), %zu distinct words (caption_words.json)\n",
                static_cast<long long>(b.caption_words->captions), b.caption_words->split.c_str(),
                b.caption_words->counts.size());
  else
    std::printf("  training captions: not recorded (no caption_words.json: untrained words cannot be marked)\n");
  const auto& p = i.provenance;
  std::printf("  source: %s\n  data: %s\n  code: %s\n  created: %s\n", p.source.c_str(), p.data.c_str(),
              p.code_version.c_str(), p.created.c_str());
  if (p.training_time_s) std::printf("  training time: %.0f s\n", *p.training_time_s);
  for (const std::string& c : p.commands) std::printf("  command: %s\n", c.c_str());
  if (i.metrics.empty()) {
    std::printf("  metrics: none recorded\n");
  } else {
    std::printf("  %-28s %12s %10s  %s\n", "metric", "value", "+-95%", "split");
    for (const auto& m : i.metrics) {
      std::string ci = m.conf95 ? std::to_string(*m.conf95) : "";
      std::printf("  %-28s %12.4f %10s  %s\n", m.name.c_str(), m.value, ci.c_str(), m.split.c_str());
    }
  }
}

}  // namespace

void add_bundle_commands(CLI::App& root) {
  auto* cmd = root.add_subcommand("bundle", "Inspect model bundles");
  cmd->require_subcommand(1);
  auto* check = cmd->add_subcommand("check", "Validate a model bundle and print a summary, or every problem found");
  auto dir = std::make_shared<std::string>();
  auto no_hash = std::make_shared<bool>(false);
  check->add_option("DIR", *dir, "Bundle folder (default: the bundled model)");
  check->add_flag("--no-checksums", *no_hash, "Skip the SHA-256 check of the files (sizes are still checked)");
  check->callback([dir, no_hash] {
    const std::filesystem::path path = resolve_bundle_dir(*dir);
    bundle::LoadOptions options;
    options.verify_checksums = !*no_hash;
    bundle::CheckReport r = bundle::check_bundle(path, options);
    if (!r.ok()) {
      std::fprintf(stderr, "bundle %s: %zu problem%s\n", path.string().c_str(), r.errors.size(),
                   r.errors.size() == 1 ? "" : "s");
      for (const std::string& e : r.errors) std::fprintf(stderr, "  %s\n", e.c_str());
      throw CLI::RuntimeError(1);
    }
    print_summary(*r.bundle);
  });
#ifdef T2M_HAVE_TRAIN
  auto* words = cmd->add_subcommand(
      "caption-words", "Count the training captions' words of a dataset split into a bundle (caption_words.json)");
  auto wdir = std::make_shared<std::string>();
  auto data = std::make_shared<std::string>();
  auto split = std::make_shared<std::string>("train");
  words->add_option("DIR", *wdir, "Bundle folder")->required();
  words->add_option("--data", *data, "The HumanML3D-layout dataset the bundle was trained on")->required();
  words->add_option("--split", *split, "The split it was trained on")->capture_default_str();
  words->callback([wdir, data, split] {
    const bundle::CaptionWords w = bundle::count_caption_words(*data, *split);
    bundle::add_caption_words(*wdir, w);
    std::printf("%s: %lld captions, %zu distinct words\n", (std::filesystem::path(*wdir) / bundle::kCaptionWordsFile).string().c_str(),
                static_cast<long long>(w.captions), w.counts.size());
  });
#endif
}

}  // namespace t2m::app
