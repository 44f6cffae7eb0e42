// model/evaluation.h on a tiny synthetic HumanML3D-layout dataset (tests/train_fixture.h, its 64
// training clips listed as the test split) with a bundle of randomly initialised small networks:
// every invalid input first, then the protocol end to end (table structure, finite values,
// reproducibility for a seed, the real-motion source reproducing the "Real motions" row), and the
// generator source's independence of batching. Torch-free translation unit (the bundle's weights
// are written from the expected names and shapes).
#include "model/evaluation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <iterator>
#include <random>
#include <set>

#include <nlohmann/json.hpp>

#include "bundle_fixture.h"
#include "model/sampler.h"
#include "model/text/word_vectorizer.h"
#include "model/text/word_vectors.h"
#include "model/train_data.h"
#include "skeleton/error.h"
#include "train_fixture.h"

namespace t2m {
namespace {

namespace fs = std::filesystem;
using eval::EvalSettings;
using eval::Evaluator;

constexpr int kTestItems = 64;  // two batches of 32

nets::NetConfig small_config() {
  nets::NetConfig c = nets::NetConfig::t2m();
  c.dim_word = test::kFixtureWordDim;
  c.dim_text_hidden = 16;
  c.dim_att_vec = 16;
  c.dim_z = 8;
  c.dim_movement_enc_hidden = 16;
  c.dim_movement_dec_hidden = 16;
  c.dim_movement_latent = 16;
  c.dim_pri_hidden = c.dim_dec_hidden = c.dim_pos_hidden = 32;
  c.dim_len_hidden = 16;
  c.dim_coemb_hidden = 16;
  c.dim_text_hidden_eval = 16;
  c.dim_motion_hidden_eval = 32;
  return c;
}

// A bundle of random small networks (all three components unless `parts` says otherwise): every
// tensor the bundle must hold, N(0, 1/fan_in) for matrices and U(-0.1, 0.1) for vectors, seeded.
fs::path write_random_bundle(const fs::path& dir, const test::TinyDataset& data,
                             const std::vector<bundle::Component>& components = {
                                 bundle::Component::Generator, bundle::Component::LengthEstimator,
                                 bundle::Component::Evaluator}) {
  const nets::NetConfig config = small_config();
  std::mt19937 rng(11);
  std::vector<std::vector<float>> storage;
  safetensors::Writer writer;
  for (const bundle::ExpectedTensor& t : bundle::expected_weights(config, components)) {
    std::size_t n = 1;
    for (std::int64_t d : t.shape) n *= static_cast<std::size_t>(d);
    std::vector<float> v(n);
    if (t.shape.size() >= 2) {
      std::normal_distribution<float> normal(0.0f, 1.0f / std::sqrt(static_cast<float>(t.shape.back())));
      for (float& x : v) x = normal(rng);
    } else {
      std::uniform_real_distribution<float> uniform(-0.1f, 0.1f);
      for (float& x : v) x = uniform(rng);
    }
    writer.add_copy(t.name, safetensors::Dtype::F32, t.shape, v.data(), v.size() * sizeof(float));
  }
  bundle::BundleContents c;
  c.info = bundle::BundleInfo::t2m();
  c.info.network = config;
  c.info.components = components;
  c.info.provenance.source = "random small networks (evaluation_test)";
  c.info.provenance.data = "none (test)";
  c.info.provenance.commands = {"tests/evaluation_test.cpp"};
  c.info.provenance.code_version = "test";
  const text::WordVectors v = text::read_glove_text(data.vectors);
  c.vocabulary.words = v.words;
  c.vocabulary.vectors = v.data;
  c.vocabulary.dim = static_cast<int>(v.dim);
  c.info.vocabulary_size = static_cast<int>(v.words.size());
  const train::Stats meta = train::feature_scaled(train::read_dataset_stats(data.dir, test::kFixtureDim));
  c.mean = meta.mean;
  c.std = meta.std;
  c.weights = &writer;
  bundle::write_bundle(dir, c);
  return dir;
}

void write_list(const fs::path& path, int first, int count) {
  std::ofstream out(path);
  for (int i = 0; i < count; ++i) {
    char id[16];
    std::snprintf(id, sizeof id, "%06d", first + i);
    out << id << "\n";
  }
}

EvalSettings small_settings() {
  EvalSettings s;
  s.replications = 2;
  s.diversity_times = 20;
  s.mm_samples = 6;
  s.mm_repeats = 6;
  s.mm_times = 5;
  s.threads = 1;
  s.seed = 7;
  s.progress = false;
  return s;
}

class EvaluationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new test::TempDir();
    data_ = new test::TinyDataset(test::make_tiny_dataset(tmp_->path / "data", kTestItems, 8));
    write_list(data_->dir / "test.txt", 0, kTestItems);  // the 64 training clips as the test split
    bundle_ = new bundle::Bundle(bundle::load_bundle(write_random_bundle(tmp_->path / "bundle", *data_)));
  }
  static void TearDownTestSuite() {
    delete bundle_;
    delete data_;
    delete tmp_;
  }
  static test::TempDir* tmp_;
  static test::TinyDataset* data_;
  static bundle::Bundle* bundle_;
};
test::TempDir* EvaluationTest::tmp_ = nullptr;
test::TinyDataset* EvaluationTest::data_ = nullptr;
bundle::Bundle* EvaluationTest::bundle_ = nullptr;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// ---- bad input ---------------------------------------------------------------------------------

TEST_F(EvaluationTest, BadSettings) {
  const std::vector<std::pair<std::function<void(EvalSettings&)>, std::string>> cases = {
      {[](EvalSettings& s) { s.replications = 0; }, "--replications"},
      {[](EvalSettings& s) { s.replications = -3; }, "--replications"},
      {[](EvalSettings& s) { s.threads = 0; }, "--threads"},
      {[](EvalSettings& s) { s.batch_size = 2; }, "--batch-size"},
      {[](EvalSettings& s) { s.diversity_times = 0; }, "--diversity-times"},
      {[](EvalSettings& s) { s.mm_samples = 0; }, "--mm-samples"},
      {[](EvalSettings& s) { s.mm_repeats = s.mm_times; }, "--mm-repeats"},
      {[](EvalSettings& s) { s.chunk_requests = 0; }, "chunk_requests"},
  };
  for (const auto& [change, field] : cases) {
    EvalSettings s = small_settings();
    change(s);
    const std::string msg = error_of([&] { Evaluator(*bundle_, data_->dir, s); });
    EXPECT_NE(msg.find(field), std::string::npos) << "expected an error naming " << field << ", got: " << msg;
  }
}

TEST_F(EvaluationTest, MissingDataFolderAndTestList) {
  const std::string missing = error_of([&] { Evaluator(*bundle_, tmp_->path / "no_such_data", small_settings()); });
  EXPECT_NE(missing.find("no_such_data"), std::string::npos) << missing;

  const fs::path copy = tmp_->path / "no_test_list";
  fs::remove_all(copy);
  fs::copy(data_->dir, copy, fs::copy_options::recursive);
  fs::remove(copy / "test.txt");
  const std::string no_list = error_of([&] { Evaluator(*bundle_, copy, small_settings()); });
  EXPECT_NE(no_list.find("test.txt"), std::string::npos) << no_list;
}

TEST_F(EvaluationTest, MissingBundle) {
  EXPECT_THROW(bundle::load_bundle(tmp_->path / "no_such_bundle"), Error);
}

TEST_F(EvaluationTest, FewerItemsThanOneBatch) {
  const fs::path copy = tmp_->path / "small_test";
  fs::remove_all(copy);
  fs::copy(data_->dir, copy, fs::copy_options::recursive);
  write_list(copy / "test.txt", 0, 31);
  const std::string msg = error_of([&] { Evaluator(*bundle_, copy, small_settings()); });
  EXPECT_NE(msg.find("fewer than one batch of 32"), std::string::npos) << msg;
  EXPECT_NE(msg.find("test.txt"), std::string::npos) << msg;
}

TEST_F(EvaluationTest, TooFewItemsForDiversityOrMultimodality) {
  EvalSettings s = small_settings();
  s.diversity_times = kTestItems;  // needs more rows than pairs
  EXPECT_NE(error_of([&] { Evaluator(*bundle_, data_->dir, s); }).find("--diversity-times"), std::string::npos);
  s = small_settings();
  s.mm_samples = kTestItems + 1;
  EXPECT_NE(error_of([&] { Evaluator(*bundle_, data_->dir, s); }).find("--mm-samples"), std::string::npos);
}

TEST_F(EvaluationTest, BundleWithoutTheNeededComponents) {
  const fs::path dir = write_random_bundle(tmp_->path / "gen_only", *data_, {bundle::Component::Generator});
  const bundle::Bundle b = bundle::load_bundle(dir);
  const std::string no_eval = error_of([&] { Evaluator(b, data_->dir, small_settings()); });
  EXPECT_NE(no_eval.find("evaluator"), std::string::npos) << no_eval;
  eval::GeneratorOptions g;
  const std::string no_len = error_of([&] { eval::GeneratorSource(b, g); });
  EXPECT_NE(no_len.find("--real-length"), std::string::npos) << no_len;
  g.real_length = true;
  EXPECT_NO_THROW(eval::GeneratorSource(b, g));
}

// ---- the protocol end to end -------------------------------------------------------------------

bool rows_equal(const metrics::ReplicationMetrics& a, const metrics::ReplicationMetrics& b) {
  return a.r_precision == b.r_precision && a.fid == b.fid && a.matching_score == b.matching_score &&
         a.diversity == b.diversity;
}

void expect_sane(const metrics::EvalRow& row, int replications) {
  SCOPED_TRACE(row.name);
  EXPECT_EQ(row.replications, replications);
  for (int k = 0; k < metrics::kTopK; ++k) {
    EXPECT_GE(row.r_precision[k].mean, 0.0);
    EXPECT_LE(row.r_precision[k].mean, 1.0);
    if (k > 0) {
      EXPECT_GE(row.r_precision[k].mean, row.r_precision[k - 1].mean);  // cumulative
    }
    EXPECT_TRUE(std::isfinite(row.r_precision[k].interval));
  }
  for (const metrics::MeanInterval& v : {row.fid, row.matching_score, row.diversity}) {
    EXPECT_TRUE(std::isfinite(v.mean));
    EXPECT_TRUE(std::isfinite(v.interval));
    EXPECT_GE(v.mean, 0.0);
    EXPECT_GE(v.interval, 0.0);
  }
  EXPECT_GT(row.diversity.mean, 0.0);
  EXPECT_GT(row.matching_score.mean, 0.0);
}

TEST_F(EvaluationTest, EndToEndTableAndRealSourceReproducesRealRow) {
  const EvalSettings s = small_settings();
  Evaluator ev(*bundle_, data_->dir, s);
  EXPECT_EQ(ev.items(), kTestItems);
  EXPECT_EQ(ev.evaluated_items(), kTestItems);
  eval::RealMotionSource real;
  eval::GeneratorOptions go;
  go.threads = 1;
  eval::GeneratorSource generated(*bundle_, go);
  const eval::EvalResult r = ev.run({{"GT as generated", &real}, {"Generated", &generated}}, "tiny test");

  ASSERT_EQ(r.table.rows.size(), 3u);
  EXPECT_EQ(r.table.dataset, "tiny test");
  EXPECT_EQ(r.table.rows[0].name, eval::kRealRowName);
  EXPECT_EQ(r.table.rows[1].name, "GT as generated");
  EXPECT_EQ(r.table.rows[2].name, "Generated");
  EXPECT_FALSE(r.table.rows[0].multimodality.has_value());
  ASSERT_TRUE(r.table.rows[1].multimodality.has_value());
  ASSERT_TRUE(r.table.rows[2].multimodality.has_value());
  for (const auto& row : r.table.rows) expect_sane(row, s.replications);
  EXPECT_EQ(r.replication_seconds.size(), static_cast<std::size_t>(s.replications));

  // The real crops as the "generated" set: the same embeddings, so the same metrics, exactly; and
  // all repeats of a text are one motion, so MultiModality is 0 (up to the rounding of a batched
  // product, which may differ between the rows of one batch).
  ASSERT_EQ(r.runs.size(), 3u);
  for (int rep = 0; rep < s.replications; ++rep) {
    EXPECT_TRUE(rows_equal(r.runs[0][rep], r.runs[1][rep])) << "replication " << rep;
    EXPECT_LT(*r.runs[1][rep].multimodality, 1e-5);
  }
  // Real motions vs an independent pass over the same test set: a small FID; the random generator's
  // motions are far from them.
  EXPECT_LT(r.table.rows[0].fid.mean, r.table.rows[2].fid.mean);
  EXPECT_GT(r.table.rows[2].multimodality->mean, 0.0);
  // Replications differ (new crops, captions, order).
  EXPECT_FALSE(rows_equal(r.runs[0][0], r.runs[0][1]));

  const std::string text = metrics::format_eval_table(r.table);
  for (const char* s2 : {"Real motions", "GT as generated", "Generated", "Top1", "MModality", "tiny test"})
    EXPECT_NE(text.find(s2), std::string::npos) << s2 << " in\n" << text;

  const fs::path json = tmp_->path / "eval.json";
  metrics::write_eval_table_json(r.table, json);
  std::ifstream in(json);
  const std::string body((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const metrics::EvalTable back = metrics::eval_table_from_json(body, json.string());
  ASSERT_EQ(back.rows.size(), 3u);
  EXPECT_EQ(back.rows[2].fid.mean, r.table.rows[2].fid.mean);
}

TEST_F(EvaluationTest, ReproducibleForASeed) {
  EvalSettings s = small_settings();
  s.replications = 1;
  eval::GeneratorOptions go;
  auto run = [&](std::uint64_t seed, int generation_batch) {
    s.seed = seed;
    go.batch = generation_batch;
    Evaluator ev(*bundle_, data_->dir, s);
    eval::GeneratorSource g(*bundle_, go);
    return ev.run({{"Generated", &g}}, "tiny").runs;
  };
  const auto a = run(3, 64), b = run(3, 64), c = run(4, 64);
  EXPECT_TRUE(rows_equal(a[0][0], b[0][0]));  // Real motions: exactly the same
  EXPECT_TRUE(rows_equal(a[1][0], b[1][0]));  // generated too
  EXPECT_EQ(*a[1][0].multimodality, *b[1][0].multimodality);
  EXPECT_FALSE(rows_equal(a[0][0], c[0][0]));  // another seed, other crops and captions

  // Another generation batch size: the same motions up to float rounding of batched products.
  const auto d = run(3, 5);
  EXPECT_TRUE(rows_equal(a[0][0], d[0][0]));
  for (int k = 0; k < metrics::kTopK; ++k) EXPECT_NEAR(a[1][0].r_precision[k], d[1][0].r_precision[k], 1e-12);
  EXPECT_NEAR(a[1][0].fid, d[1][0].fid, 1e-4 * std::max(1.0, a[1][0].fid));
  EXPECT_NEAR(a[1][0].matching_score, d[1][0].matching_score, 1e-5);
  EXPECT_NEAR(a[1][0].diversity, d[1][0].diversity, 1e-5);
}

// The evaluator's motions are embedded in groups by length whose size follows the thread count
// (up to 32 a group: for 32 motions 32, 16, 7 and 4 on 1, 2, 5 and 8 threads); a motion's
// embedding is its own whatever its group, so the table is the same on any number of threads, to
// the last bit.
TEST_F(EvaluationTest, TheTableIsTheSameOnAnyNumberOfThreads) {
  EvalSettings s = small_settings();
  s.replications = 1;
  eval::GeneratorOptions go;
  auto run = [&](int threads) {
    s.threads = threads;
    go.threads = threads;
    Evaluator ev(*bundle_, data_->dir, s);
    eval::GeneratorSource g(*bundle_, go);
    return ev.run({{"Generated", &g}}, "tiny").runs;
  };
  const auto one = run(1);
  for (int threads : {2, 5, 8}) {
    SCOPED_TRACE(std::to_string(threads) + " threads");
    const auto other = run(threads);
    for (std::size_t row = 0; row < one.size(); ++row) {
      EXPECT_TRUE(rows_equal(one[row][0], other[row][0])) << "row " << row;
      EXPECT_EQ(one[row][0].multimodality.has_value(), other[row][0].multimodality.has_value());
      if (one[row][0].multimodality && other[row][0].multimodality) {
        EXPECT_EQ(*one[row][0].multimodality, *other[row][0].multimodality) << "row " << row;
      }
    }
  }
}

// ---- the generator source ----------------------------------------------------------------------

struct RequestTexts {
  std::vector<text::EncodedText> texts;
  std::vector<std::vector<float>> motions;
};

std::vector<eval::MotionRequest> make_requests(const bundle::Bundle& b, RequestTexts& keep) {
  text::WordVectors v;
  v.dim = static_cast<std::size_t>(b.vocabulary.dim);
  for (std::size_t i = 0; i < b.vocabulary.words.size(); ++i)
    v.add(b.vocabulary.words[i], b.vocabulary.vectors.data() + i * v.dim, v.dim);
  const text::WordVectorizer vec(v);
  keep.texts.push_back(text::encode_tokens(vec, {"a/DET", "person/NOUN", "walk/VERB", "forward/ADV"}));
  keep.texts.push_back(text::encode_tokens(vec, {"someone/PRON", "jump/VERB"}));
  const int dim = test::kFixtureDim;
  std::vector<eval::MotionRequest> out;
  for (int i = 0; i < 12; ++i) {
    const text::EncodedText& t = keep.texts[static_cast<std::size_t>(i % 2)];
    const int frames = 40 + 4 * (i % 5) * 7;  // 40..152
    keep.motions.emplace_back(static_cast<std::size_t>(frames) * dim, 0.1f * static_cast<float>(i));
    eval::MotionRequest q;
    q.slot = i;
    q.repeat = 0;
    q.seed = 1000 + static_cast<std::uint64_t>(i);
    q.cap_len = static_cast<int>(t.cap_len);
    q.text_length = static_cast<int>(t.length);
    q.word_dim = static_cast<int>(t.dim);
    q.word_emb = t.word_emb.data();
    q.pos_ohot = t.pos_ohot.data();
    q.real_frames = frames;
    q.dim = dim;
    out.push_back(q);
  }
  for (std::size_t i = 0; i < out.size(); ++i) out[i].real_motion = keep.motions[i].data();
  return out;
}

TEST_F(EvaluationTest, GeneratorSourceIndependentOfBatching) {
  RequestTexts keep;
  const std::vector<eval::MotionRequest> requests = make_requests(*bundle_, keep);
  for (bool real_length : {false, true}) {
    SCOPED_TRACE(real_length ? "real length" : "sampled length");
    eval::GeneratorOptions go;
    go.real_length = real_length;
    go.batch = 64;
    eval::GeneratorSource together(*bundle_, go);
    go.batch = 1;
    eval::GeneratorSource alone(*bundle_, go);
    const auto a = together.make(requests);
    const auto b = alone.make(requests);
    // One request at a time, in reverse order: nothing depends on the other requests.
    std::vector<eval::Motion> c(requests.size());
    for (std::size_t i = requests.size(); i-- > 0;) c[i] = std::move(alone.make({requests[i]})[0]);
    ASSERT_EQ(a.size(), requests.size());
    for (std::size_t i = 0; i < requests.size(); ++i) {
      EXPECT_EQ(a[i].frames, b[i].frames);
      EXPECT_EQ(a[i].frames, c[i].frames);
      if (real_length) {
        EXPECT_EQ(a[i].frames, requests[i].real_frames);
      }
      EXPECT_GE(a[i].frames, 4);
      EXPECT_LE(a[i].frames, 196);
      EXPECT_EQ(a[i].features.size(), static_cast<std::size_t>(a[i].frames) * test::kFixtureDim);
      float worst = 0.0f;
      for (std::size_t j = 0; j < a[i].features.size(); ++j) {
        ASSERT_TRUE(std::isfinite(a[i].features[j]));
        worst = std::max({worst, std::abs(a[i].features[j] - b[i].features[j]),
                          std::abs(a[i].features[j] - c[i].features[j])});
      }
      EXPECT_LT(worst, 1e-4f) << "request " << i;
    }
    // Different seeds give different motions.
    EXPECT_NE(a[0].features, a[2].features);
  }
}

// A source that records the slots of each call it gets.
class RecordingSource : public eval::MotionSource {
 public:
  explicit RecordingSource(eval::MotionSource& inner) : inner_(inner) {}
  std::vector<eval::Motion> make(const std::vector<eval::MotionRequest>& requests) override {
    calls.emplace_back();
    for (const eval::MotionRequest& q : requests) calls.back().push_back(q.slot);
    return inner_.make(requests);
  }
  std::vector<std::vector<int>> calls;

 private:
  eval::MotionSource& inner_;
};

// The sources are asked a few batches at a time (EvalSettings::chunk_requests): each call holds
// whole evaluation batches with their items' MultiModality repeats, every batch is in one call,
// and the table is the same however the requests are cut.
TEST_F(EvaluationTest, SourcesAreAskedAFewBatchesAtATime) {
  EvalSettings s = small_settings();
  s.replications = 1;
  auto run = [&](int chunk, std::vector<std::vector<int>>* calls) {
    s.chunk_requests = chunk;
    Evaluator ev(*bundle_, data_->dir, s);
    eval::RealMotionSource real;
    RecordingSource rec(real);
    const eval::EvalResult r = ev.run({{"real", &rec}}, "tiny test");
    *calls = rec.calls;
    return r;
  };
  std::vector<std::vector<int>> one_batch, all;
  const eval::EvalResult a = run(1, &one_batch), b = run(eval::kChunkRequests, &all);
  ASSERT_EQ(one_batch.size(), static_cast<std::size_t>(kTestItems / s.batch_size));  // one call a batch
  ASSERT_EQ(all.size(), 1u);                                                          // 94 requests < 256
  std::vector<int> slots;
  for (std::size_t c = 0; c < one_batch.size(); ++c) {
    std::set<int> batches;
    for (int slot : one_batch[c]) batches.insert(slot / s.batch_size);
    EXPECT_EQ(batches, std::set<int>{static_cast<int>(c)}) << "call " << c;
    slots.insert(slots.end(), one_batch[c].begin(), one_batch[c].end());
  }
  EXPECT_EQ(slots, all[0]);  // the same requests, in the same order
  EXPECT_EQ(slots.size(), static_cast<std::size_t>(kTestItems + s.mm_samples * (s.mm_repeats - 1)));
  ASSERT_EQ(a.runs.size(), 2u);
  EXPECT_TRUE(rows_equal(a.runs[1][0], b.runs[1][0]));
  EXPECT_EQ(*a.runs[1][0].multimodality, *b.runs[1][0].multimodality);
}

// Every motion eval measures is `t2m sample`'s for the caption and seed it logs: a source that keeps
// the generator's motions, and the sampler asked for each logged (caption tokens, seed, sample).
class KeepingSource : public eval::MotionSource {
 public:
  explicit KeepingSource(eval::MotionSource& inner) : inner_(inner) {}
  std::vector<eval::Motion> make(const std::vector<eval::MotionRequest>& requests) override {
    std::vector<eval::Motion> out = inner_.make(requests);
    for (std::size_t i = 0; i < requests.size(); ++i) kept.push_back({requests[i], out[i]});
    return out;
  }
  std::vector<std::pair<eval::MotionRequest, eval::Motion>> kept;

 private:
  eval::MotionSource& inner_;
};

TEST_F(EvaluationTest, GeneratedMotionsAreTheSamplersForTheLoggedSeeds) {
  EvalSettings s = small_settings();
  s.replications = 1;
  s.motions_log = tmp_->path / "motions.json";
  Evaluator ev(*bundle_, data_->dir, s);
  eval::GeneratorSource g(*bundle_, eval::GeneratorOptions{});
  KeepingSource keep(g);
  ev.run({{"Generated", &keep}}, "tiny");
  std::ifstream in(s.motions_log);
  const nlohmann::json log = nlohmann::json::parse(in);
  EXPECT_EQ(log["seed"].get<std::uint64_t>(), s.seed);
  ASSERT_EQ(log["motions"].size(), keep.kept.size());
  sampler::SamplerOptions so;
  so.threads = 1;
  sampler::Sampler sampler(*bundle_, so);
  int regular = 0, repeats = 0;  // three of each
  for (std::size_t i = 0; i < keep.kept.size() && (regular < 3 || repeats < 3); ++i) {
    const nlohmann::json& e = log["motions"][i];
    const auto& [q, motion] = keep.kept[i];
    if ((q.repeat == 0 ? regular : repeats) >= 3) continue;
    EXPECT_EQ(e["caption"].get<std::string>(), q.caption);
    EXPECT_EQ(e["seed"].get<std::uint64_t>(), q.seed);
    EXPECT_EQ(e["sample"].get<int>(), q.repeat);
    EXPECT_EQ(e["frames"][0].get<int>(), motion.frames);
    // The documented seed rule.
    EXPECT_EQ(q.seed, train::mix_seed(s.seed, 0, 6, static_cast<std::uint64_t>(q.slot)));
    sampler::SampleRequest r;
    r.text = e["caption"].get<std::string>();
    r.tokens = e["tokens"].get<std::vector<std::string>>();
    r.seed = e["seed"].get<std::uint64_t>();
    r.num_samples = e["sample"].get<int>() + 1;
    const sampler::SampleResult made = sampler.sample(r);
    const sampler::Sample& smp = made.samples.back();
    ASSERT_EQ(smp.frames, motion.frames) << i;
    // Bit for bit in the features `t2m sample` writes: the eval's normalised motion de-normalised.
    EXPECT_TRUE(sampler.pipeline().denormalise(motion.features) == smp.features.values) << "logged motion " << i;
    ++(q.repeat == 0 ? regular : repeats);
  }
  EXPECT_EQ(regular, 3);
  EXPECT_EQ(repeats, 3);
}

TEST_F(EvaluationTest, MatchingScorerOnGivenPairs) {
  RequestTexts keep;
  const std::vector<eval::MotionRequest> requests = make_requests(*bundle_, keep);
  eval::MatchingScorer scorer(*bundle_, 1);
  std::vector<generation::TextInput> texts(requests.size());
  std::vector<std::vector<float>> motions(requests.size());
  for (std::size_t i = 0; i < requests.size(); ++i) {
    const eval::MotionRequest& q = requests[i];
    texts[i].cap_len = q.cap_len;
    texts[i].word_emb.assign(q.word_emb, q.word_emb + static_cast<std::size_t>(q.text_length) * q.word_dim);
    texts[i].pos_ohot.assign(q.pos_ohot, q.pos_ohot + static_cast<std::size_t>(q.text_length) * text::kPosCategories);
    motions[i] = keep.motions[i];
  }
  std::vector<const generation::TextInput*> t;
  std::vector<const std::vector<float>*> m;
  for (std::size_t i = 0; i < texts.size(); ++i) {
    t.push_back(&texts[i]);
    m.push_back(&motions[i]);
  }
  EXPECT_NE(error_of([&] { scorer.score(t, {}, 4); }).find("12 texts for 0 motions"), std::string::npos);
  EXPECT_NE(error_of([&] { scorer.score(t, m, 32); }).find("fewer than one batch of 32"), std::string::npos);
  std::vector<float> odd(10);
  std::vector<const std::vector<float>*> bad = m;
  bad[3] = &odd;
  EXPECT_NE(error_of([&] { scorer.score(t, bad, 4); }).find("motion 3"), std::string::npos);
  const metrics::MatchingResult r = scorer.score(t, m, 4);
  EXPECT_EQ(r.samples, 12);
  EXPECT_GE(r.r_precision[2], r.r_precision[0]);
  EXPECT_LE(r.r_precision[2], 1.0);
  EXPECT_TRUE(std::isfinite(r.matching_score));
  // The same pairs in the same batches score the same; the last partial batch is dropped.
  EXPECT_EQ(scorer.score(t, m, 4).r_precision, r.r_precision);
  EXPECT_EQ(scorer.score(t, m, 5).samples, 10);
}

TEST_F(EvaluationTest, RealSourceReturnsTheCrops) {
  RequestTexts keep;
  const std::vector<eval::MotionRequest> requests = make_requests(*bundle_, keep);
  eval::RealMotionSource real;
  const auto out = real.make(requests);
  ASSERT_EQ(out.size(), requests.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(out[i].frames, requests[i].real_frames);
    EXPECT_EQ(out[i].features, keep.motions[i]);
  }
}

}  // namespace
}  // namespace t2m
