// model/trainer.h, model/train_config.h, model/train_losses.h: the four training stages on a tiny
// synthetic dataset with a tiny network (a few seconds each on 2 cores).
#include "model/trainer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>

#include <unistd.h>

#include "model/bundle.h"
#include "model/train_data.h"
#include "model/train_losses.h"
#include "skeleton/error.h"
#include "train_fixture.h"

namespace fs = std::filesystem;
using namespace t2m::train;

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const t2m::Error& e) {
    return e.what();
  }
  return "";
}


TrainConfig tiny_config() {
  TrainConfig c;
  c.network = t2m::test::tiny_network();
  // One thread: tiny ops gain nothing from two, and spinning OpenMP workers crawl on a busy machine.
  c.threads = 1;
  c.seed = 3;
  c.checkpoint_every = 3;
  c.autoencoder = {2, 8, 1e-3, 0.0, 6, 2};
  c.length = {2, 8, 1e-3, 0.5, 6, 2};
  c.generator = {2, 4, 2e-3, 0.5, 6, 2};
  c.schedule_start = 10;
  c.schedule_end = 11;
  c.evaluator = {2, 4, 1e-3, 0.5, 6, 2};
  return c;
}

struct Fixture {
  fs::path root;
  t2m::test::TinyDataset data;
  explicit Fixture(const std::string& name, int train_clips = 24)
      : root(fs::temp_directory_path() / ("t2m_trainer_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(root);
    data = t2m::test::make_tiny_dataset(root / "data", train_clips);
  }
  ~Fixture() { fs::remove_all(root); }
  TrainOptions options(const std::string& out, TrainConfig c = tiny_config()) const {
    TrainOptions o;
    o.data = data.dir;
    o.out = root / out;
    o.vectors = data.vectors;
    o.config = c;
    o.progress = false;
    o.log = nullptr;
    o.command = {"t2m train (test)"};
    return o;
  }
};

double mean(const std::vector<double>& v, std::size_t from, std::size_t count) {
  return std::accumulate(v.begin() + from, v.begin() + from + count, 0.0) / count;
}

}  // namespace

// ---- bad input first ----------------------------------------------------------------------

TEST(TrainConfig, RefusesUnknownKeysAndWrongTypes) {
  const struct {
    const char* json;
    const char* needle;
  } cases[] = {
      {"[1, 2]", "expected a JSON object"},
      {"{\"epochs\": 3}", "epochs: unknown key"},
      {"{\"threads\": \"two\"}", "threads: expected an integer"},
      {"{\"autoencoder\": {\"lr\": \"fast\"}}", "autoencoder.lr: expected a number"},
      {"{\"autoencoder\": {\"windw\": 24}}", "autoencoder.windw: unknown key"},
      {"{\"generator\": {\"epochs\": 3}}", "generator.epochs: unknown key"},
      {"{\"network\": {\"dim_pri_hiden\": 512}}", "network.dim_pri_hiden: unknown key"},
      {"{\"network\": {\"dim_pri_hidden\": 0.5}}", "network.dim_pri_hidden: expected an integer"},
      {"{\"dataset\": \"amass\"}", "dataset"},
      {"{\"bundle_f16\": 1}", "bundle_f16: expected true or false"},
      {"{\"length\": {\"batch_size\": 0}}", "length.batch_size"},
      {"{\"generator\": {\"schedule_start\": 30, \"schedule_end\": 20}}", "schedule_start"},
      {"{\"autoencoder\": {\"window\": 10}}", "autoencoder.window"},
      {"{\"generator\": {\"bucket_epochs\": -1}}", "generator.bucket_epochs"},
      {"{\"generator\": {\"bucket_balance\": -0.5}}", "generator.bucket_balance"},
      {"{\"generator\": {\"bucket_balance\": 3}}", "generator.bucket_balance"},
      {"{\"generator\": {\"bucket_max_repeat\": 0}}", "generator.bucket_max_repeat"},
      {"{\"generator\": {\"bucket_max_repeat\": 33}}", "generator.bucket_max_repeat"},
      {"{nope", "not valid JSON"},
  };
  for (const auto& c : cases) {
    const std::string e = error_of([&] { config_from_json(c.json, "cfg.json"); });
    EXPECT_NE(e.find(c.needle), std::string::npos) << c.json << " -> " << e;
    EXPECT_NE(e.find("cfg.json"), std::string::npos) << e;
  }
  EXPECT_NE(error_of([] { read_config("/nonexistent/cfg.json"); }).find("cannot open"), std::string::npos);
}

TEST(TrainConfig, OfficialDefaultsAndOverrides) {
  const TrainConfig d = TrainConfig::t2m();
  EXPECT_EQ(d.autoencoder.epochs, 270);
  EXPECT_EQ(d.autoencoder.batch_size, 128);
  EXPECT_EQ(d.window, 24);
  EXPECT_DOUBLE_EQ(d.generator.lr, 2e-4);
  EXPECT_DOUBLE_EQ(d.lambda_kld, 0.01);
  EXPECT_DOUBLE_EQ(d.tf_ratio, 0.4);
  EXPECT_EQ(d.generator.epochs, 50);
  EXPECT_EQ(d.schedule_start, 10);
  EXPECT_DOUBLE_EQ(d.margin, 10.0);
  EXPECT_EQ(TrainConfig::kit().schedule_start, 6);
  EXPECT_DOUBLE_EQ(TrainConfig::kit().lambda_kld, 0.005);
  const TrainConfig c = config_from_json(
      R"({"threads": 1, "network": {"dim_pri_hidden": 512, "dim_dec_hidden": 512, "dim_pos_hidden": 512},
          "generator": {"max_sub_epochs": 3, "lr": 0.001}, "autoencoder": {"max_batches": 100}})",
      "cfg.json");
  EXPECT_EQ(c.threads, 1);
  EXPECT_EQ(c.network.dim_pri_hidden, 512);
  EXPECT_EQ(c.network.dim_text_hidden, 512);  // untouched
  EXPECT_EQ(c.generator.epochs, 3);
  EXPECT_DOUBLE_EQ(c.generator.lr, 1e-3);
  EXPECT_EQ(c.autoencoder.max_batches, 100);
  // Round trip.
  const TrainConfig r = config_from_json(config_to_json(c), "round trip");
  EXPECT_EQ(config_to_json(r), config_to_json(c));
  EXPECT_EQ(config_from_json(R"({"dataset": "kit"})", "k").network.dim_pose, 251);
}

TEST(Trainer, RefusesBadInputBeforeTraining) {
  Fixture f("bad");
  TrainOptions o = f.options("out");
  TrainOptions no_data = o;
  no_data.data = f.root / "missing";
  EXPECT_NE(error_of([&] { train_stage(Stage::Length, no_data); }).find("no such dataset folder"), std::string::npos);
  TrainOptions no_vectors = o;
  no_vectors.vectors.clear();
  EXPECT_NE(error_of([&] { train_stage(Stage::Length, no_vectors); }).find("word vectors"), std::string::npos);
  TrainOptions wrong_dim = o;
  wrong_dim.config.network.dim_word = 300;
  EXPECT_NE(error_of([&] { train_stage(Stage::Length, wrong_dim); }).find("the network expects 300"),
            std::string::npos);
  // The generator and the evaluator need the autoencoder.
  EXPECT_NE(error_of([&] { train_stage(Stage::Generator, o); }).find("t2m train autoencoder"), std::string::npos);
  EXPECT_NE(error_of([&] { train_stage(Stage::Evaluator, o); }).find("t2m train autoencoder"), std::string::npos);
  // No bundle without a generator.
  EXPECT_NE(error_of([&] { write_trained_bundle(o); }).find("generator"), std::string::npos);
  EXPECT_FALSE(parse_stage("decoder").has_value());
  EXPECT_EQ(*parse_stage("generator"), Stage::Generator);
}

// ---- losses -------------------------------------------------------------------------------

TEST(TrainLosses, KlMatchesHandComputation) {
  // Two steps x one sample x two dims: KL(N(mu1, s1^2) || N(mu2, s2^2)) summed, / (B*S) = 2.
  const torch::Tensor mu1 = torch::tensor({{0.5, -1.0}, {0.0, 2.0}});
  const torch::Tensor lv1 = torch::tensor({{0.0, std::log(4.0)}, {std::log(0.25), 0.0}});
  const torch::Tensor mu2 = torch::tensor({{0.0, 0.0}, {1.0, 2.0}});
  const torch::Tensor lv2 = torch::tensor({{std::log(4.0), 0.0}, {0.0, std::log(9.0)}});
  auto kl = [](double m1, double s1, double m2, double s2) {
    return std::log(s2 / s1) + (s1 * s1 + (m1 - m2) * (m1 - m2)) / (2 * s2 * s2) - 0.5;
  };
  const double expected = (kl(0.5, 1, 0, 2) + kl(-1, 2, 0, 1) + kl(0, 0.5, 1, 1) + kl(2, 1, 2, 3)) / 2.0;
  EXPECT_NEAR(kl_criterion(mu1, lv1, mu2, lv2, 2.0).item<double>(), expected, 1e-6);
  EXPECT_NEAR(kl_criterion(mu1, lv1, mu1, lv1, 2.0).item<double>(), 0.0, 1e-7);
}

TEST(TrainLosses, ContrastiveAndAutoencoder) {
  const torch::Tensor a = torch::tensor({{0.0, 0.0}, {3.0, 4.0}});
  const torch::Tensor b = torch::tensor({{0.0, 0.0}, {0.0, 0.0}});
  // d = (1e-6*sqrt2, 5 - ~1e-6): matched: mean(d^2) ~ 12.5; mismatched margin 10: mean((10 - d)^2) ~ (100 + 25) / 2.
  EXPECT_NEAR(contrastive_loss(a, b, 0, 10).item<double>(), 12.5, 1e-4);
  EXPECT_NEAR(contrastive_loss(a, b, 1, 10).item<double>(), 62.5, 1e-3);
  EXPECT_NEAR(contrastive_loss(a, b, 1, 3).item<double>(), 4.5, 1e-3);  // only the close pair counts
  const torch::Tensor motion = torch::zeros({1, 4, 3});
  const torch::Tensor recon = torch::ones({1, 4, 3});
  const torch::Tensor codes = torch::tensor({{{1.0}, {3.0}}});  // (1, 2, 1)
  // L1 1 + 0.1 * mean|codes| (2) + 0.01 * |3 - 1| (2).
  EXPECT_NEAR(autoencoder_loss(recon, motion, codes, 0.1, 0.01).item<double>(), 1.0 + 0.2 + 0.02, 1e-6);
}

// ---- every stage lowers its loss ------------------------------------------------------------

TEST(Trainer, EveryStageLowersItsLossAndWritesABundle) {
  Fixture f("stages", 48);
  TrainConfig c = tiny_config();
  c.autoencoder = {1, 4, 3e-3, 0.0, 14, 2};
  c.length = {1, 4, 3e-3, 0.5, 14, 2};
  c.generator = {1, 4, 3e-3, 0.5, 14, 2};
  c.schedule_end = 10;
  c.evaluator = {1, 4, 3e-3, 0.5, 14, 2};
  c.checkpoint_every = 100;
  const TrainOptions o = f.options("out", c);
  for (Stage s : all_stages()) {
    const StageResult r = train_stage(s, o);
    ASSERT_TRUE(r.finished) << stage_name(s);
    ASSERT_GE(r.step_losses.size(), 12u) << stage_name(s);
    const double first = mean(r.step_losses, 0, 3), last = mean(r.step_losses, r.step_losses.size() - 3, 3);
    EXPECT_LT(last, first) << stage_name(s) << ": " << first << " -> " << last;
    ASSERT_EQ(r.epochs.size(), 1u);
    EXPECT_TRUE(std::isfinite(r.epochs[0].val_loss));
    EXPECT_TRUE(fs::exists(o.out / stage_name(s) / "latest.json"));
    EXPECT_TRUE(fs::exists(o.out / stage_name(s) / "best.json"));
  }
  EXPECT_TRUE(fs::exists(o.out / "meta" / "std.npy"));
  // The bundle holds all three components and loads.
  const fs::path dir = write_trained_bundle(o);
  const t2m::bundle::Bundle b = t2m::bundle::load_bundle(dir);
  EXPECT_EQ(b.info.components.size(), 3u);
  EXPECT_EQ(b.info.network, c.network);
  // Its std is the feature-scaled one.
  const Stats raw = read_dataset_stats(o.data, 263);
  EXPECT_NEAR(raw.std[0] / b.std[0], 25.0, 1e-3);
  EXPECT_NEAR(raw.std[10] / b.std[10], 1.0, 1e-6);
  // A second fresh run into the same folder is refused (it would overwrite the checkpoints).
  EXPECT_NE(error_of([&] { train_stage(Stage::Length, o); }).find("--resume"), std::string::npos);
}

// ---- resume equals an uninterrupted run -----------------------------------------------------

TEST(Trainer, ResumeContinuesWithTheSameLosses) {
  Fixture f("resume");
  const TrainConfig c = tiny_config();  // 2 epochs x 6 batches, checkpoints every 3 steps
  // Uninterrupted.
  const TrainOptions full = f.options("full", c);
  const StageResult ae_full = train_stage(Stage::Autoencoder, full);
  const StageResult gen_full = train_stage(Stage::Generator, full);
  ASSERT_TRUE(gen_full.finished);
  ASSERT_GT(gen_full.step_losses.size(), 8u);

  for (Stage s : {Stage::Autoencoder, Stage::Generator}) {
    const std::vector<double>& expected = s == Stage::Autoencoder ? ae_full.step_losses : gen_full.step_losses;
    for (std::int64_t stop : {2, 7}) {  // mid-epoch, and across an epoch boundary (validation, best)
      TrainOptions part = f.options(std::string("part_") + stage_name(s) + std::to_string(stop), c);
      if (s == Stage::Generator) {
        fs::create_directories(part.out);
        fs::copy(full.out / "autoencoder", part.out / "autoencoder", fs::copy_options::recursive);
      }
      part.stop_after_steps = stop;
      const StageResult first = train_stage(s, part);
      ASSERT_FALSE(first.finished);
      part.stop_after_steps = -1;
      part.resume = true;
      const StageResult rest = train_stage(s, part);
      ASSERT_TRUE(rest.finished);
      std::vector<double> joined = first.step_losses;
      joined.insert(joined.end(), rest.step_losses.begin(), rest.step_losses.end());
      ASSERT_EQ(joined.size(), expected.size()) << stage_name(s) << " stop " << stop;
      for (std::size_t i = 0; i < joined.size(); ++i)
        EXPECT_DOUBLE_EQ(joined[i], expected[i]) << stage_name(s) << " stop " << stop << " step " << i;
      ASSERT_EQ(rest.epochs.size(), (s == Stage::Autoencoder ? ae_full : gen_full).epochs.size());
      // Resuming a finished stage does nothing.
      EXPECT_TRUE(train_stage(s, part).step_losses.empty());
    }
  }
}

// ---- the bucketed epochs after the curriculum ----------------------------------------------

TEST(Trainer, BucketedEpochsFollowTheCurriculumAndResume) {
  Fixture f("bucketed", 32);
  TrainConfig curriculum_only = tiny_config();
  TrainConfig c = curriculum_only;
  c.bucket_epochs = 2;
  const TrainOptions full = f.options("full", c);
  train_stage(Stage::Autoencoder, full);
  const StageResult all = train_stage(Stage::Generator, full);
  ASSERT_TRUE(all.finished);
  ASSERT_GT(all.epochs.size(), 2u);
  const std::size_t curriculum_epochs = all.epochs.size() - 2;
  for (std::size_t e = 0; e < all.epochs.size(); ++e) {
    if (e < curriculum_epochs)
      EXPECT_GE(all.epochs[e].schedule_len, c.schedule_start) << e;
    else
      EXPECT_EQ(all.epochs[e].schedule_len, 0) << e;  // every length
    EXPECT_TRUE(std::isfinite(all.epochs[e].val_loss)) << e;
  }

  auto with_autoencoder = [&](const std::string& out, const TrainConfig& config) {
    TrainOptions o = f.options(out, config);
    fs::create_directories(o.out);
    fs::copy(full.out / "autoencoder", o.out / "autoencoder", fs::copy_options::recursive);
    return o;
  };
  auto expect_joined = [&](const StageResult& first, const StageResult& rest, const std::string& label) {
    std::vector<double> joined = first.step_losses;
    joined.insert(joined.end(), rest.step_losses.begin(), rest.step_losses.end());
    ASSERT_EQ(joined.size(), all.step_losses.size()) << label;
    for (std::size_t i = 0; i < joined.size(); ++i) EXPECT_DOUBLE_EQ(joined[i], all.step_losses[i]) << label << i;
    ASSERT_EQ(rest.epochs.size(), all.epochs.size()) << label;
  };
  // A generator finished under a config without bucketed epochs continues into them on --resume,
  // as if it had run them in one go; and so does one interrupted inside them (from a copy of the
  // finished curriculum, so the curriculum is trained once more, not twice).
  TrainOptions o = with_autoencoder("continued", curriculum_only);
  const StageResult curriculum = train_stage(Stage::Generator, o);
  ASSERT_TRUE(curriculum.finished);
  ASSERT_EQ(curriculum.epochs.size(), curriculum_epochs);
  TrainOptions cut = f.options("interrupted", c);
  fs::copy(o.out, cut.out, fs::copy_options::recursive);
  o.config = c;
  o.resume = true;
  expect_joined(curriculum, train_stage(Stage::Generator, o), "continued");
  EXPECT_TRUE(train_stage(Stage::Generator, o).step_losses.empty());  // finished: nothing more

  cut.resume = true;
  cut.stop_after_steps = 3;  // inside the first bucketed epoch
  StageResult first = train_stage(Stage::Generator, cut);
  ASSERT_FALSE(first.finished);
  first.step_losses.insert(first.step_losses.begin(), curriculum.step_losses.begin(), curriculum.step_losses.end());
  cut.stop_after_steps = -1;
  expect_joined(first, train_stage(Stage::Generator, cut), "interrupted");
}

TEST(Trainer, BalancedBucketedEpochsNeedTheIndexAndResumeExactly) {
  Fixture f("balanced", 32);
  TrainConfig c = tiny_config();
  c.bucket_epochs = 2;
  c.bucket_balance = 1.0;
  const TrainOptions full = f.options("full", c);
  train_stage(Stage::Autoencoder, full);
  // Without index.csv the generator refuses before training.
  std::string error;
  try {
    train_stage(Stage::Generator, full);
  } catch (const t2m::Error& e) {
    error = e.what();
  }
  EXPECT_NE(error.find("index.csv"), std::string::npos) << error;
  // An index in which the first two training clips are a rare action.
  {
    std::ifstream ids(f.data.dir / "train.txt");
    std::ofstream csv(f.data.dir / "index.csv");
    csv << "id,described_as\n";
    std::string id;
    for (int k = 0; std::getline(ids, id); ++k)
      if (!id.empty()) csv << (id[0] == 'M' ? id.substr(1) : id) << "," << (k < 2 ? "walk-back" : "walk") << "\n";
  }
  const StageResult all = train_stage(Stage::Generator, full);
  ASSERT_TRUE(all.finished);
  for (const auto& e : all.epochs) EXPECT_TRUE(std::isfinite(e.val_loss));
  // Stopped inside the bucketed epochs and resumed: the losses of the uninterrupted run.
  TrainOptions cut = f.options("cut", c);
  fs::create_directories(cut.out);
  fs::copy(full.out / "autoencoder", cut.out / "autoencoder", fs::copy_options::recursive);
  cut.stop_after_steps = static_cast<std::int64_t>(all.step_losses.size()) - 2;
  StageResult first = train_stage(Stage::Generator, cut);
  ASSERT_FALSE(first.finished);
  cut.stop_after_steps = -1;
  cut.resume = true;
  const StageResult rest = train_stage(Stage::Generator, cut);
  std::vector<double> joined = first.step_losses;
  joined.insert(joined.end(), rest.step_losses.begin(), rest.step_losses.end());
  ASSERT_EQ(joined.size(), all.step_losses.size());
  for (std::size_t i = 0; i < joined.size(); ++i) EXPECT_DOUBLE_EQ(joined[i], all.step_losses[i]) << i;
}

// ---- a corrupt checkpoint is refused ---------------------------------------------------------

TEST(Trainer, RefusesCorruptCheckpoints) {
  Fixture f("corrupt");
  TrainOptions o = f.options("out");
  o.stop_after_steps = 2;
  train_stage(Stage::Length, o);
  o.stop_after_steps = -1;
  o.resume = true;
  const fs::path dir = o.out / "length";
  fs::path weights;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().rfind("latest.", 0) == 0 && e.path().extension() == ".safetensors")
      weights = e.path();
  ASSERT_FALSE(weights.empty());
  const auto size = fs::file_size(weights);
  // Truncated.
  fs::copy_file(weights, f.root / "backup", fs::copy_options::overwrite_existing);
  fs::resize_file(weights, size / 2);
  std::string e = error_of([&] { train_stage(Stage::Length, o); });
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  EXPECT_NE(e.find(weights.filename().string()), std::string::npos) << e;
  // Same size, one byte flipped.
  fs::copy_file(f.root / "backup", weights, fs::copy_options::overwrite_existing);
  {
    std::fstream s(weights, std::ios::in | std::ios::out | std::ios::binary);
    s.seekp(static_cast<std::streamoff>(size - 5));
    s.put('\x7f');
  }
  e = error_of([&] { train_stage(Stage::Length, o); });
  EXPECT_NE(e.find("SHA-256"), std::string::npos) << e;
  // A garbled sidecar.
  fs::copy_file(f.root / "backup", weights, fs::copy_options::overwrite_existing);
  t2m::test::write_text(dir / "latest.json", "{\"format\": \"t2m-train-checkpoint\", ");
  e = error_of([&] { train_stage(Stage::Length, o); });
  EXPECT_NE(e.find("latest.json"), std::string::npos) << e;
  EXPECT_NE(e.find("corrupt"), std::string::npos) << e;
  // A checkpoint of other network sizes.
  fs::remove_all(o.out);
  o.resume = false;
  o.stop_after_steps = 2;
  train_stage(Stage::Length, o);
  o.resume = true;
  o.stop_after_steps = -1;
  o.config.network.dim_len_hidden = 16;
  e = error_of([&] { train_stage(Stage::Length, o); });
  EXPECT_NE(e.find("other network sizes"), std::string::npos) << e;
}
