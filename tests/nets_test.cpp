// model/nets + model/t2m_nets: the official T2M networks, number for number against the official
// modules (reference/fixtures/official_modules, run with Python torch 1.13), after the bad inputs.
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <ATen/CPUGeneratorImpl.h>

#include "model/nets.h"
#include "model/runtime/thread_pool.h"
#include "model/safetensors_torch.h"
#include "model/t2m_nets.h"
#include "shared_data.h"
#include "skeleton/error.h"

namespace fs = std::filesystem;
using namespace t2m::nets;

namespace {

// Single-threaded, so numbers do not depend on the machine's core count.
class TorchThreads : public ::testing::Environment {
 public:
  void SetUp() override { t2m::nets::set_num_threads(1); }
};
[[maybe_unused]] const auto* const kThreads = ::testing::AddGlobalTestEnvironment(new TorchThreads);

constexpr const char* kDir = "reference/fixtures/official_modules/";
constexpr double kRelTol = 1e-5;  // float32, relative to the tensor's scale

std::string fixture(const char* name) { return t2m::test::shared_path(std::string(kDir) + name).string(); }

NetConfig fixture_config() {
  std::ifstream in(fixture("fixtures.json"));
  const auto json = nlohmann::json::parse(in);
  return NetConfig::from_json(json.at("config"), fixture("fixtures.json"));
}

// max |a - e| <= kRelTol * max(max |e|, 1e-3), shapes equal. Prints the error so drift shows.
void expect_close(const torch::Tensor& actual, const torch::Tensor& expected, const std::string& what,
                  double rel = kRelTol) {
  ASSERT_TRUE(actual.defined()) << what;
  ASSERT_EQ(actual.sizes(), expected.sizes()) << what;
  const double scale = std::max(expected.abs().max().item<double>(), 1e-3);
  const double err = (actual.to(torch::kFloat64) - expected.to(torch::kFloat64)).abs().max().item<double>();
  EXPECT_LE(err, rel * scale) << what << ": max abs error " << err << " at scale " << scale;
  std::ostringstream rel_err;
  rel_err << std::scientific << std::setprecision(2) << err / scale;
  ::testing::Test::RecordProperty(what, rel_err.str());
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const t2m::Error& e) {
    return e.what();
  }
  return "";
}

std::int64_t param_count(const torch::nn::Module& m) {
  std::int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

// Loaded fixtures shared by the tests of one suite.
class OfficialModules : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!fs::exists(fixture("weights.safetensors"))) return;
    nets_ = new T2MNets(fixture_config());
    nets_->load(t2m::safetensors::load_tensors(fixture("weights.safetensors")), fixture("weights.safetensors"));
    nets_->eval();
    cases_ = new TensorMap(t2m::safetensors::load_tensors(fixture("cases.safetensors")));
  }
  static void TearDownTestSuite() {
    delete nets_;
    delete cases_;
    nets_ = nullptr;
    cases_ = nullptr;
  }
  void SetUp() override { T2M_REQUIRE_SHARED(std::string(kDir) + "weights.safetensors"); }
  static const torch::Tensor& c(const std::string& name) { return cases_->at(name); }

  static T2MNets* nets_;
  static TensorMap* cases_;
  torch::NoGradGuard no_grad_;
};
T2MNets* OfficialModules::nets_ = nullptr;
TensorMap* OfficialModules::cases_ = nullptr;

}  // namespace

// ---- bad input -------------------------------------------------------------------------------

TEST(NetsBadInput, ConfigFromJsonNamesTheField) {
  const NetConfig t2m = NetConfig::t2m();
  nlohmann::json j = t2m.to_json();
  EXPECT_EQ(NetConfig::from_json(j, "c.json"), t2m);

  auto broken = [&](const char* field, nlohmann::json value) {
    nlohmann::json b = j;
    if (value.is_null()) b.erase(field); else b[field] = value;
    return error_of([&] { NetConfig::from_json(b, "c.json"); });
  };
  EXPECT_EQ(broken("dim_z", nullptr), "c.json: dim_z: missing");
  EXPECT_EQ(broken("dim_pose", "263"), "c.json: dim_pose: is not an integer: \"263\"");
  EXPECT_EQ(broken("dim_pose", 4), "c.json: dim_pose: must exceed the 4 foot-contact channels");
  EXPECT_NE(broken("n_layers", 0).find("c.json: n_layers: 0 is outside"), std::string::npos);
  EXPECT_NE(broken("dim_att_vec", 1.5).find("c.json: dim_att_vec: is not an integer"), std::string::npos);
  EXPECT_EQ(error_of([] { NetConfig::from_json(nlohmann::json::array(), "c.json"); }),
            "c.json: config: is not a JSON object");
  j.erase("max_pe_len");  // optional
  EXPECT_EQ(NetConfig::from_json(j, "c.json").max_pe_len, 300);
}

TEST(NetsBadInput, LoaderReportsEveryProblemInOneMessage) {
  T2M_REQUIRE_SHARED(std::string(kDir) + "weights.safetensors");
  T2MNets nets(fixture_config());
  TensorMap weights = t2m::safetensors::load_tensors(fixture("weights.safetensors"));
  weights.erase("seq_dec.output.3.bias");
  weights.erase("estimator.hidden");
  weights["seq_pri.extra"] = torch::zeros({1});
  weights["text_enc.hidden"] = torch::zeros({2, 1, 17});
  weights["att_layer.W_k.weight"] = weights["att_layer.W_k.weight"].to(torch::kFloat64);
  const std::string message = error_of([&] { nets.load(weights, "w.safetensors"); });
  EXPECT_EQ(message,
            "w.safetensors: weights do not match the networks: 2 missing: seq_dec.output.3.bias, "
            "estimator.hidden; 1 unexpected: seq_pri.extra; 1 with wrong shape: text_enc.hidden [2, 1, 17] "
            "(expected [2, 1, 16]); 1 with wrong dtype: att_layer.W_k.weight Double (expected Float)");

  // Loading one part alone: the other parts' keys are extra.
  const TensorMap all = t2m::safetensors::load_tensors(fixture("weights.safetensors"));
  const std::string partial = error_of([&] { nets.load(all, "w", kGenerator); });
  EXPECT_NE(partial.find("unexpected: estimator.gru.bias_hh_l0"), std::string::npos) << partial;
  EXPECT_EQ(partial.find("missing"), std::string::npos) << partial;
}

TEST(NetsBadInput, ForwardsRefuseWrongShapesAndLengths) {
  torch::NoGradGuard no_grad;
  const NetConfig c = NetConfig::t2m();
  TextEncoderBiGRU text(c.dim_word, c.dim_pos_ohot, 8);
  const auto words = torch::zeros({2, 5, 300});
  const auto pos = torch::zeros({2, 5, 15});
  EXPECT_NE(error_of([&] { text(torch::zeros({2, 5, 299}), pos, torch::tensor({5, 3})); }).find("word_embs"),
            std::string::npos);
  EXPECT_NE(error_of([&] { text(words, pos, torch::tensor({6, 3})); }).find("lengths must lie in 1..5"),
            std::string::npos);
  EXPECT_NE(error_of([&] { text(words, pos, torch::tensor({5, 0})); }).find("got 0..5"), std::string::npos);
  EXPECT_NE(error_of([&] { text(words, pos, torch::tensor({5})); }).find("2 entries"), std::string::npos);
  EXPECT_NE(error_of([&] { text(words.narrow(0, 0, 0), pos.narrow(0, 0, 0), torch::zeros({0}, torch::kInt64)); })
                .find("empty batch"),
            std::string::npos);

  MovementConvEncoder enc(259, 8, 6);
  EXPECT_NE(error_of([&] { enc(torch::zeros({1, 8, 263})); }).find("last size 259"), std::string::npos);
  PositionalEncoding pe(6, 10);
  EXPECT_NE(error_of([&] { pe(torch::tensor({10})); }).find("outside the table"), std::string::npos);
  EXPECT_TRUE(pe(torch::tensor({-1})).equal(pe->pe[9].unsqueeze(0)));  // Python's pe[-1]

  const NoiseFn noise = given_noise(torch::zeros({2, 3, 8}));
  EXPECT_NE(error_of([&] { noise(2, {3, 8}); }).find("has no step 2"), std::string::npos);
  EXPECT_NE(error_of([&] { noise(0, {3, 7}); }).find("of shape [3, 7]"), std::string::npos);
}

// ---- official sizes ----------------------------------------------------------------------------

TEST(NetsPresets, ParameterCountsAndKeysOfTheReleasedModels) {
  T2MNets t2m(NetConfig::t2m());
  EXPECT_EQ(param_count(*t2m.generator->mov_enc), 1842688);
  EXPECT_EQ(param_count(*t2m.generator->mov_dec), 1657407);
  EXPECT_EQ(param_count(*t2m.generator->text_enc), 3311808);
  EXPECT_EQ(param_count(*t2m.generator->seq_pri), 8661248);
  EXPECT_EQ(param_count(*t2m.generator->seq_post), 9185536);
  EXPECT_EQ(param_count(*t2m.generator->seq_dec), 10106368);
  EXPECT_EQ(param_count(*t2m.estimator), 4009074);
  EXPECT_EQ(param_count(*t2m.evaluator->text_encoder), 4100288);
  EXPECT_EQ(param_count(*t2m.evaluator->motion_encoder), 15747584);

  const TensorMap state = t2m.state();
  const std::pair<const char*, std::vector<std::int64_t>> keys[] = {
      {"text_enc.hidden", {2, 1, 512}},
      {"text_enc.gru.weight_ih_l0_reverse", {1536, 512}},
      {"seq_pri.emb.0.weight", {1024, 1024}},
      {"seq_post.emb.0.weight", {1024, 1536}},
      {"seq_dec.emb.0.weight", {1024, 1152}},
      {"seq_pri.positional_encoder.pe", {300, 1024}},
      {"seq_dec.gru.0.weight_hh", {3072, 1024}},
      {"seq_dec.output.3.weight", {512, 1024}},
      {"att_layer.W_q.weight", {512, 1024}},
      {"mov_enc.main.0.weight", {512, 259, 4}},
      {"mov_enc.main.3.weight", {512, 512, 4}},
      {"mov_dec.main.2.weight", {512, 263, 4}},
      {"estimator.output.9.weight", {50, 128}},
      {"text_encoder.output_net.3.weight", {512, 512}},
      {"motion_encoder.gru.weight_hh_l0_reverse", {3072, 1024}},
      {"motion_encoder.hidden", {2, 1, 1024}},
      {"movement_encoder.main.0.weight", {512, 259, 4}},
  };
  for (const auto& [name, shape] : keys) {
    ASSERT_TRUE(state.count(name)) << name;
    EXPECT_EQ(state.at(name).sizes().vec(), shape) << name;
  }
  EXPECT_EQ(state.count("att_layer.W_k.bias"), 0u);  // bias=False

  T2MNets kit(NetConfig::kit());
  EXPECT_EQ(param_count(*kit.generator->mov_enc), 1818112);
  EXPECT_EQ(param_count(*kit.generator->mov_dec), 1626639);
}

TEST(NetsPresets, FixtureKeysAreExactlyOurKeys) {
  T2M_REQUIRE_SHARED(std::string(kDir) + "fixtures.json");
  std::ifstream in(fixture("fixtures.json"));
  const auto json = nlohmann::json::parse(in);
  T2MNets nets(fixture_config());
  const TensorMap state = nets.state();
  EXPECT_EQ(state.size(), json.at("weights").size());
  for (const auto& [name, shape] : json.at("weights").items()) {
    ASSERT_TRUE(state.count(name)) << name;
    EXPECT_EQ(state.at(name).sizes().vec(), shape.get<std::vector<std::int64_t>>()) << name;
  }
}

TEST(NetsInit, OfficialInitIsSeededAndHasTheOfficialStatistics) {
  NetConfig c = NetConfig::t2m();
  T2MNets a(c), b(c), d(c);
  a.init(7);
  b.init(7);
  d.init(8);
  const TensorMap sa = a.state(), sb = b.state(), sd = d.state();
  for (const auto& [name, t] : sa) EXPECT_TRUE(t.equal(sb.at(name))) << name;
  EXPECT_FALSE(sa.at("seq_dec.emb.0.weight").equal(sd.at("seq_dec.emb.0.weight")));

  // xavier_normal_: std = sqrt(2 / (fan_in + fan_out)); biases 0.
  const auto w = sa.at("seq_dec.emb.0.weight");  // [1024, 1152]
  EXPECT_NEAR(w.std().item<double>(), std::sqrt(2.0 / (1024 + 1152)), 2e-4);
  EXPECT_NEAR(w.mean().item<double>(), 0.0, 2e-4);
  const auto conv = sa.at("mov_enc.main.0.weight");  // [512, 259, 4]: fans 259*4, 512*4
  EXPECT_NEAR(conv.std().item<double>(), std::sqrt(2.0 / (259 * 4 + 512 * 4)), 2e-4);
  EXPECT_EQ(sa.at("mov_dec.out_net.bias").abs().max().item<double>(), 0.0);
  // GRU: U(-1/sqrt(H), 1/sqrt(H)).
  const auto g = sa.at("seq_pri.gru.0.weight_hh");
  EXPECT_LE(g.abs().max().item<double>(), 1.0 / std::sqrt(1024.0));
  EXPECT_NEAR(g.std().item<double>(), 1.0 / std::sqrt(1024.0) / std::sqrt(3.0), 1e-4);
  // Learned states N(0, 1); LayerNorm 1/0.
  EXPECT_NEAR(sa.at("motion_encoder.hidden").std().item<double>(), 1.0, 0.05);
  EXPECT_EQ(sa.at("seq_dec.emb.1.weight").min().item<double>(), 1.0);
  EXPECT_EQ(sa.at("seq_dec.emb.1.bias").abs().max().item<double>(), 0.0);
}

// ---- number for number -------------------------------------------------------------------------

TEST_F(OfficialModules, PositionalTablesEqualTheSavedBuffers) {
  const NetConfig cfg = fixture_config();
  for (const auto& [name, d] : {std::pair<std::string, std::int64_t>{"seq_pri", cfg.dim_pri_hidden},
                                {"seq_post", cfg.dim_pos_hidden},
                                {"seq_dec", cfg.dim_dec_hidden}}) {
    PositionalEncoding fresh(d, cfg.max_pe_len);
    const auto saved = nets_->state().at(name + ".positional_encoder.pe");
    EXPECT_LE((fresh->pe - saved).abs().max().item<double>(), 1e-6) << name;
  }
}

TEST_F(OfficialModules, SnippetEncoderAndDecoder) {
  expect_close(nets_->generator->mov_enc(c("mov_enc.in")), c("mov_enc.out"), "mov_enc.out");
  expect_close(nets_->evaluator->movement_encoder(c("mov_enc.in")), c("movement_encoder.out"),
               "movement_encoder.out");
  expect_close(nets_->generator->mov_dec(c("mov_dec.in")), c("mov_dec.out"), "mov_dec.out");
}

TEST_F(OfficialModules, TextEncoderWithTheBackwardFlip) {
  auto [word_hids, sentence] = nets_->generator->text_enc(c("text.word_embs"), c("text.pos_ohot"), c("text.cap_lens"));
  expect_close(word_hids, c("text_enc.word_hids"), "text_enc.word_hids");
  expect_close(sentence, c("text_enc.hidden"), "text_enc.hidden");
  // Padding rows are exactly zero (pad_packed).
  EXPECT_EQ(word_hids[2].narrow(0, 2, 5).abs().max().item<double>(), 0.0);
}

TEST_F(OfficialModules, UnsortedBatchGivesThePermutedResult) {
  const auto perm = torch::tensor({2, 0, 1});
  auto [word_hids, sentence] = nets_->generator->text_enc(c("text.word_embs").index_select(0, perm),
                                                          c("text.pos_ohot").index_select(0, perm),
                                                          c("text.cap_lens").index_select(0, perm));
  expect_close(word_hids, c("text_enc.word_hids").index_select(0, perm), "unsorted word_hids");
  expect_close(sentence, c("text_enc.hidden").index_select(0, perm), "unsorted sentence");
}

TEST_F(OfficialModules, LengthEstimatorAndEvaluator) {
  expect_close(nets_->estimator(c("text.word_embs"), c("text.pos_ohot"), c("text.cap_lens")),
               c("estimator.logits"), "estimator.logits");
  expect_close(nets_->evaluator->text_encoder(c("text.word_embs"), c("text.pos_ohot"), c("text.cap_lens")),
               c("text_encoder.out"), "text_encoder.out");
  expect_close(nets_->evaluator->motion_encoder(c("motion_encoder.in"), c("motion_encoder.m_lens")),
               c("motion_encoder.out"), "motion_encoder.out");
}

TEST_F(OfficialModules, AttentionWithoutPaddingMask) {
  auto [pred, weights] = nets_->generator->att_layer(c("att_layer.query"), c("text_enc.word_hids"));
  expect_close(pred, c("att_layer.pred"), "att_layer.pred");
  expect_close(weights, c("att_layer.co_weights"), "att_layer.co_weights");
  // Padded words take part: sample 2 (2 words of 7) still puts weight on rows 2..6.
  EXPECT_GT(weights[2].narrow(0, 2, 5).sum().item<double>(), 0.0);
}

TEST_F(OfficialModules, PriorStepWithGivenNoise) {
  auto& pri = nets_->generator->seq_pri;
  const auto hidden = pri->get_init_hidden(c("text_enc.hidden"));
  ASSERT_EQ(hidden.size(), 1u);
  expect_close(hidden[0], c("seq_pri.init_hidden"), "seq_pri.init_hidden");
  const PriorStep step = pri(c("seq_pri.in"), hidden, c("step.tta"), c("seq_pri.eps"));
  expect_close(step.mu, c("seq_pri.mu"), "seq_pri.mu");
  expect_close(step.logvar, c("seq_pri.logvar"), "seq_pri.logvar");
  expect_close(step.z, c("seq_pri.z"), "seq_pri.z");
  expect_close(step.hidden[0], c("seq_pri.hidden"), "seq_pri.hidden");
}

TEST_F(OfficialModules, GeneratorStep) {
  auto& dec = nets_->generator->seq_dec;
  const auto hidden = dec->get_init_hidden(c("text_enc.hidden"));
  expect_close(hidden[0], c("seq_dec.init_hidden"), "seq_dec.init_hidden");
  auto [pred, next] = dec(c("seq_dec.in"), hidden, c("step.tta"));
  expect_close(pred, c("seq_dec.pred"), "seq_dec.pred");
  expect_close(next[0], c("seq_dec.hidden"), "seq_dec.hidden");
}

TEST_F(OfficialModules, WholeGenerationWithGivenNoise) {
  const Generation g = nets_->generator->generate(c("text.word_embs"), c("text.pos_ohot"), c("text.cap_lens"),
                                                  c("generate.m_lens"), given_noise(c("generate.eps")));
  expect_close(g.mov_in0, c("generate.mov_in0"), "generate.mov_in0");
  expect_close(g.codes, c("generate.codes"), "generate.codes");
  expect_close(g.motions, c("generate.motions"), "generate.motions");
  expect_close(g.mus_pri, c("generate.mus_pri"), "generate.mus_pri");
  expect_close(g.att_weights, c("generate.att_wgts"), "generate.att_wgts");
  EXPECT_EQ(g.logvars_pri.sizes(), g.mus_pri.sizes());
}

TEST_F(OfficialModules, BatchedGenerationEqualsOneSampleAtATime) {
  const auto eps = c("generate.eps");
  const Generation all = nets_->generator->generate(c("text.word_embs"), c("text.pos_ohot"), c("text.cap_lens"),
                                                    c("generate.m_lens"), given_noise(eps));
  for (std::int64_t b = 0; b < 3; ++b) {
    const auto len = c("text.cap_lens")[b].item<std::int64_t>();
    const Generation one = nets_->generator->generate(
        c("text.word_embs").narrow(0, b, 1).narrow(1, 0, len), c("text.pos_ohot").narrow(0, b, 1).narrow(1, 0, len),
        c("text.cap_lens").narrow(0, b, 1), c("generate.m_lens").narrow(0, b, 1),
        given_noise(eps.narrow(1, b, 1).contiguous()));
    // Sample 0 has the longest text, so it sees no padding: identical to the batched run. The others
    // differ (the official attention has no padding mask), which a mask-free port must reproduce.
    if (b == 0) {
      expect_close(one.codes, all.codes.narrow(0, 0, 1), "codes of sample 0 alone");
      expect_close(one.motions, all.motions.narrow(0, 0, 1), "motions of sample 0 alone");
    } else {
      EXPECT_GT((one.codes - all.codes.narrow(0, b, 1)).abs().max().item<double>(), 1e-4) << b;
    }
  }
}

TEST_F(OfficialModules, SeededNoiseIsReproducibleAndShorterSamplesHoldTheirEnd) {
  auto run = [&](std::uint64_t seed) {
    return nets_->generator->generate(c("text.word_embs"), c("text.pos_ohot"), c("text.cap_lens"),
                                      torch::tensor({24, 16, 8}),
                                      seeded_noise(at::make_generator<at::CPUGeneratorImpl>(seed)));
  };
  const Generation a = run(3), b = run(3), d = run(4);
  EXPECT_TRUE(a.motions.equal(b.motions));
  EXPECT_FALSE(a.motions.equal(d.motions));
  EXPECT_EQ(a.codes.sizes(), (torch::IntArrayRef{3, 6, 20}));
  EXPECT_EQ(a.motions.sizes(), (torch::IntArrayRef{3, 24, 263}));
  EXPECT_EQ(a.att_weights.sizes(), (torch::IntArrayRef{3, 7, 6}));
}

// The step loop with the pool's workers taking part (overload detection off, so they do on a busy
// machine too): every precision gives the one-thread bits, and fp32 the official numbers. The
// kernel path is the process's (scripts/test.sh runs this file again with T2M_ISA forced).
TEST_F(OfficialModules, GenerationOnTwoThreadsEqualsOneThreadBitForBit) {
  auto& gen = *nets_->generator;
  auto run = [&] {
    return gen.generate(c("text.word_embs"), c("text.pos_ohot"), c("text.cap_lens"), c("generate.m_lens"),
                        given_noise(c("generate.eps")));
  };
  t2m::runtime::pool().set_adaptive(false);
  for (StepPrecision p : {StepPrecision::kFp32, StepPrecision::kFp16, StepPrecision::kInt8, StepPrecision::kBf16}) {
    gen.set_step_precision(p);
    t2m::nets::set_num_threads(1);
    const Generation one = run();
    t2m::nets::set_num_threads(2);
    const Generation two = run();
    EXPECT_TRUE(two.codes.equal(one.codes)) << precision_name(p);
    EXPECT_TRUE(two.att_weights.equal(one.att_weights)) << precision_name(p);
    EXPECT_TRUE(two.mus_pri.equal(one.mus_pri)) << precision_name(p);
    if (p == StepPrecision::kFp32) {
      expect_close(two.codes, c("generate.codes"), "generate.codes on 2 threads");
      expect_close(two.motions, c("generate.motions"), "generate.motions on 2 threads");
    }
  }
  gen.set_step_precision(StepPrecision::kFp32);
  t2m::nets::set_num_threads(1);
  t2m::runtime::pool().set_adaptive(true);
}

TEST_F(OfficialModules, DecodeEachIsEachSampleAloneOnAnyThreadCount) {
  torch::NoGradGuard no_grad;
  const Generation g = nets_->generator->generate(c("text.word_embs"), c("text.pos_ohot"), c("text.cap_lens"),
                                                  c("generate.m_lens"), given_noise(c("generate.eps")));
  const std::vector<std::int64_t> lengths{6, 4, 1};
  auto& gen = *nets_->generator;
  std::vector<std::vector<torch::Tensor>> runs;  // all samples, 1 and 2 threads
  std::vector<std::vector<torch::Tensor>> alone;  // each sample in a call of its own, 1 and 2 threads
  for (int threads : {1, 2}) {
    t2m::nets::set_num_threads(threads);
    runs.push_back(gen.decode_each(g.codes, lengths));
    alone.emplace_back();
    for (std::size_t k = 0; k < lengths.size(); ++k)
      alone.back().push_back(gen.decode_each(g.codes.narrow(0, static_cast<std::int64_t>(k), 1), {lengths[k]})[0]);
  }
  t2m::nets::set_num_threads(1);
  for (std::size_t k = 0; k < lengths.size(); ++k) {
    ASSERT_EQ(runs[0][k].sizes(), (torch::IntArrayRef{lengths[k] * 4, 263})) << k;
    for (std::size_t r = 0; r < 2; ++r) {
      EXPECT_TRUE(runs[r][k].equal(runs[0][k])) << "sample " << k << ", threads " << r + 1;
      EXPECT_TRUE(alone[r][k].equal(runs[0][k])) << "sample " << k << " alone, threads " << r + 1;
    }
    // The decoder's own numbers (ulps apart: a convolution's sums in another order).
    const auto i = static_cast<std::int64_t>(k);
    expect_close(runs[0][k], gen.mov_dec(g.codes.narrow(0, i, 1).narrow(1, 0, lengths[k])).squeeze(0), "decode_each");
  }
  // The first sample decoded whole is the official generation's motion.
  expect_close(runs[0][0].unsqueeze(0), c("generate.motions").narrow(0, 0, 1), "decode_each sample 0");
  // Bad requests: a length per sample, each within 1..T.
  EXPECT_THROW(gen.decode_each(g.codes, {6, 4}), t2m::Error);
  EXPECT_THROW(gen.decode_each(g.codes, {6, 0, 1}), t2m::Error);
  EXPECT_THROW(gen.decode_each(g.codes, {7, 4, 1}), t2m::Error);
  EXPECT_THROW(gen.decode_each(torch::Tensor(), {}), t2m::Error);
}

// ---- generate(Conditions): several texts in one call, start states, end snapshots ------------------

// The fixture's texts as the rows of one Conditions (each is encoded alone by generate()).
Conditions conditions_of(const std::function<torch::Tensor(const std::string&)>& c, std::vector<std::int64_t> text_of,
                         std::vector<std::int64_t> codes) {
  Conditions k;
  k.word_embs = c("text.word_embs");
  k.pos_ohot = c("text.pos_ohot");
  k.cap_lens = c("text.cap_lens");
  k.text_of = std::move(text_of);
  k.codes = std::move(codes);
  return k;
}

TEST_F(OfficialModules, ConditionsRejectInconsistentInputs) {
  auto& gen = *nets_->generator;
  const auto cc = [&](const std::string& n) { return c(n); };
  const NoiseFn zero = [](std::int64_t, torch::IntArrayRef shape) { return torch::zeros(shape); };
  EXPECT_NE(error_of([&] { gen.generate(conditions_of(cc, {}, {}), zero); }).find("one text and one code count"),
            std::string::npos);
  EXPECT_NE(error_of([&] { gen.generate(conditions_of(cc, {0, 1}, {3}), zero); }).find("one text and one code count"),
            std::string::npos);
  EXPECT_NE(error_of([&] { gen.generate(conditions_of(cc, {0}, {0}), zero); }).find("sample 0 has no code"),
            std::string::npos);
  EXPECT_NE(error_of([&] { gen.generate(conditions_of(cc, {0, 3}, {2, 2}), zero); }).find("sample 1 names no text"),
            std::string::npos);
  Conditions no_text = conditions_of(cc, {0}, {2});
  no_text.pos_ohot = torch::Tensor();
  EXPECT_NE(error_of([&] { gen.generate(no_text, zero); }).find("one row per text"), std::string::npos);
  const Generation g = gen.generate(conditions_of(cc, {0, 1}, {2, 3}), zero);
  GenerationState bad = g.end;
  bad.mov_in = bad.mov_in.narrow(0, 0, 1);
  Conditions k = conditions_of(cc, {0, 1}, {2, 2});
  k.start = &bad;
  EXPECT_NE(error_of([&] { gen.generate(k, zero); }).find("start state's code"), std::string::npos);
  bad = g.end;
  bad.h_pri.clear();
  EXPECT_NE(error_of([&] { gen.generate(k, zero); }).find("one hidden state per GRU layer"), std::string::npos);
}

TEST_F(OfficialModules, ConditionsOfOneTextEqualTheOfficialCallOfThatText) {
  torch::NoGradGuard no_grad;
  auto& gen = *nets_->generator;
  const auto eps = c("generate.eps");
  for (std::int64_t b = 0; b < 3; ++b) {
    const auto one = [&](const std::string& n) { return c(n).narrow(0, b, 1); };
    const std::int64_t codes = c("generate.m_lens")[b].item<std::int64_t>() / 4;
    const Generation official = gen.generate(one("text.word_embs"), one("text.pos_ohot"), one("text.cap_lens"),
                                             one("generate.m_lens"), given_noise(eps.narrow(1, b, 1).contiguous()));
    const Generation mine = gen.generate(conditions_of(one, {0}, {codes}), given_noise(eps.narrow(1, b, 1).contiguous()));
    EXPECT_TRUE(mine.codes.equal(official.codes)) << b;
    EXPECT_TRUE(mine.att_weights.equal(official.att_weights)) << b;
    EXPECT_TRUE(mine.mus_pri.equal(official.mus_pri)) << b;
    // The end state is the state after the last step: the last code, and states that make it.
    EXPECT_TRUE(mine.end.mov_in.equal(mine.codes.select(1, codes - 1))) << b;
  }
}

TEST_F(OfficialModules, SeveralTextsInOneCallEqualEachTextAlone) {
  torch::NoGradGuard no_grad;
  auto& gen = *nets_->generator;
  const auto cc = [&](const std::string& n) { return c(n); };
  const std::vector<std::int64_t> text_of{2, 0, 1, 0, 2}, codes{3, 6, 4, 5, 1};
  at::Generator rng = at::make_generator<at::CPUGeneratorImpl>(5);
  const torch::Tensor eps = torch::randn({6, 5, gen.config.dim_z}, rng);
  const Generation all = gen.generate(conditions_of(cc, text_of, codes), given_noise(eps));
  for (std::size_t s = 0; s < text_of.size(); ++s) {
    const auto i = static_cast<std::int64_t>(s);
    const Generation alone = gen.generate(conditions_of(cc, {text_of[s]}, {codes[s]}),
                                          given_noise(eps.narrow(0, 0, codes[s]).narrow(1, i, 1).contiguous()));
    EXPECT_TRUE(alone.codes[0].equal(all.codes[i].narrow(0, 0, codes[s]))) << s;
    const std::int64_t words = c("text.cap_lens")[text_of[s]].item<std::int64_t>();
    EXPECT_TRUE(alone.att_weights[0].narrow(0, 0, words).equal(all.att_weights[i].narrow(0, 0, words).narrow(1, 0, codes[s])))
        << s;
    // Each sample attends over its own words only: the rows past them stay zero.
    if (words < all.att_weights.size(1)) {
      EXPECT_EQ(all.att_weights[i].narrow(0, words, all.att_weights.size(1) - words).abs().sum().item<double>(), 0.0);
    }
    for (std::size_t l = 0; l < alone.end.h_dec.size(); ++l) {
      EXPECT_TRUE(alone.end.h_dec[l][0].equal(all.end.h_dec[l][i])) << s;
      EXPECT_TRUE(alone.end.h_pri[l][0].equal(all.end.h_pri[l][i])) << s;
    }
    EXPECT_TRUE(alone.end.mov_in[0].equal(all.end.mov_in[i])) << s;
    // The prior's mu and logvar of each step (rows step * batch + sample), in the callers' order
    // although the samples ran longest first.
    const std::int64_t batch = static_cast<std::int64_t>(codes.size()), dz = gen.config.dim_z;
    const torch::Tensor mus = all.mus_pri.view({-1, batch, dz}), logvars = all.logvars_pri.view({-1, batch, dz});
    EXPECT_TRUE(alone.mus_pri.equal(mus.select(1, i).narrow(0, 0, codes[s]))) << s;
    EXPECT_TRUE(alone.logvars_pri.equal(logvars.select(1, i).narrow(0, 0, codes[s]))) << s;
    // A sample leaves the batch after its last code: nothing is computed for it past that.
    const std::int64_t past = all.codes.size(1) - codes[s];
    if (past > 0) {
      EXPECT_EQ(all.codes[i].narrow(0, codes[s], past).abs().sum().item<double>(), 0.0) << s;
      EXPECT_EQ(all.att_weights[i].narrow(1, codes[s], past).abs().sum().item<double>(), 0.0) << s;
      EXPECT_EQ(mus.select(1, i).narrow(0, codes[s], past).abs().sum().item<double>(), 0.0) << s;
    }
  }
}

// A two-segment timeline (text 1 for 3 codes, then text 2 for 4) continued through the start state,
// against the same loop written with the official modules: the states and the last code carry over,
// the words switch, tta counts down within each segment.
TEST_F(OfficialModules, StartStateContinuesLikeTheModules) {
  torch::NoGradGuard no_grad;
  auto& gen = *nets_->generator;
  const auto cc = [&](const std::string& n) { return c(n); };
  at::Generator rng = at::make_generator<at::CPUGeneratorImpl>(9);
  const torch::Tensor eps = torch::randn({7, 1, gen.config.dim_z}, rng);
  const Generation first = gen.generate(conditions_of(cc, {1}, {3}), given_noise(eps.narrow(0, 0, 3).contiguous()));
  Conditions second = conditions_of(cc, {2}, {4});
  second.start = &first.end;
  const Generation next = gen.generate(second, given_noise(eps.narrow(0, 3, 4).contiguous()));

  auto text = [&](std::int64_t t) {
    const auto len = c("text.cap_lens").narrow(0, t, 1);
    return gen.text_enc(c("text.word_embs").narrow(0, t, 1), c("text.pos_ohot").narrow(0, t, 1), len);
  };
  auto [hids1, sentence1] = text(1);
  auto [hids2, sentence2] = text(2);
  std::vector<torch::Tensor> h_pri = gen.seq_pri->get_init_hidden(sentence1), h_dec = gen.seq_dec->get_init_hidden(sentence1);
  torch::Tensor mov_in = gen.initial_code(1);
  std::vector<torch::Tensor> codes;
  for (int i = 0; i < 7; ++i) {
    const torch::Tensor& hids = i < 3 ? hids1 : hids2;
    const std::int64_t tta = i < 3 ? 3 - i : 7 - i;
    const auto [keys, values] = gen.att_layer->project_keys(hids);
    auto [att, w] = gen.att_layer->attend(h_dec.back(), keys, values);
    PriorStep pri = gen.seq_pri(torch::cat({mov_in, att}, -1), h_pri, torch::tensor({tta}), eps[i]);
    h_pri = pri.hidden;
    auto [code, hd] = gen.seq_dec(torch::cat({mov_in, att, pri.z}, -1), h_dec, torch::tensor({tta}));
    h_dec = hd;
    codes.push_back(code);
    mov_in = code;
    if (i == 2) {
      expect_close(first.end.h_pri[0], h_pri[0], "end state of the first segment (prior)");
      expect_close(first.end.h_dec.back(), h_dec.back(), "end state of the first segment (generator)");
    }
  }
  expect_close(first.codes[0], torch::cat(std::vector<torch::Tensor>(codes.begin(), codes.begin() + 3), 0),
               "first segment's codes");
  expect_close(next.codes[0], torch::cat(std::vector<torch::Tensor>(codes.begin() + 3, codes.end()), 0),
               "second segment's codes");
  EXPECT_TRUE(next.mov_in0.equal(first.end.mov_in));
}

TEST_F(OfficialModules, StateRoundTripThroughSafetensorsF32AndF16) {
  const fs::path dir = fs::temp_directory_path() / ("t2m_nets_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const TensorMap state = nets_->state();
  t2m::safetensors::save_tensors(dir / "f32.safetensors", state, {{"config", "fixture"}});
  t2m::safetensors::save_tensors(dir / "f16.safetensors", state, {}, /*as_f16=*/true);

  T2MNets copy(fixture_config());
  copy.load(t2m::safetensors::load_tensors(dir / "f32.safetensors"), "f32");
  copy.eval();
  const TensorMap back = copy.state();
  for (const auto& [name, t] : state) EXPECT_TRUE(t.equal(back.at(name))) << name;

  // F16 storage is decoded to float32 on load: within half precision of the original.
  const TensorMap half = t2m::safetensors::load_tensors(dir / "f16.safetensors");
  for (const auto& [name, t] : state) {
    ASSERT_EQ(half.at(name).scalar_type(), torch::kFloat32) << name;
    EXPECT_LE((half.at(name) - t).abs().max().item<double>(), 1e-3 * std::max(1.0, t.abs().max().item<double>()))
        << name;
  }
  copy.load(half, "f16");
  const auto motions = copy.generator->mov_dec(c("mov_dec.in"));
  expect_close(motions, c("mov_dec.out"), "mov_dec.out from f16 weights", 1e-2);
  fs::remove_all(dir);
}

// What the generation pipeline's noise relies on (model/generation.cpp, kNormalBlock): for a width
// that is a multiple of 16, one draw of (steps, width) gives the numbers of `steps` draws of
// (width) in a row, and leaves the generator where they leave it.
TEST(TorchNormal, ADrawOfRowsIsItsRowsDrawnOneAfterTheOther) {
  for (std::int64_t width : {16, 32, 128, 512}) {
    SCOPED_TRACE(width);
    at::Generator whole = at::make_generator<at::CPUGeneratorImpl>(11);
    at::Generator rows = at::make_generator<at::CPUGeneratorImpl>(11);
    const torch::Tensor at_once = torch::randn({49, width}, whole, torch::kFloat32);
    for (std::int64_t step = 0; step < 49; ++step)
      ASSERT_TRUE(torch::equal(at_once[step], torch::randn({width}, rows, torch::kFloat32))) << "step " << step;
    EXPECT_TRUE(torch::equal(torch::randn({width}, whole, torch::kFloat32), torch::randn({width}, rows, torch::kFloat32)));
  }
}

// The last ThreadsLease lets the networks' threads go (the runtime's pool parked, libtorch's
// intra-op count at 1: its pthreadpool's workers end); set_num_threads brings them back.
TEST(ThreadsLease, TheLastOneLetsTheThreadsGo) {
  auto threads_now = [] {
    int n = 0;
    for (const auto& e : std::filesystem::directory_iterator("/proc/self/task")) n += e.is_directory() ? 1 : 0;
    return n;
  };
  if (!std::filesystem::exists("/proc/self/task")) GTEST_SKIP() << "no /proc/self/task";
  {
    t2m::nets::ThreadsLease outer;
    t2m::nets::set_num_threads(2);
    t2m::runtime::pool().run(8, [](std::int64_t, int) {});
    const int busy = threads_now();
    {
      t2m::nets::ThreadsLease inner;
    }
    EXPECT_FALSE(t2m::runtime::pool().parked());  // `outer` still holds them
    EXPECT_EQ(threads_now(), busy);
  }
  EXPECT_TRUE(t2m::runtime::pool().parked());
  EXPECT_EQ(torch::get_num_threads(), 1);
  EXPECT_EQ(t2m::nets::num_threads(), 2);  // the runtime's setting is kept for the next stage
  t2m::nets::set_num_threads(2);
  EXPECT_EQ(torch::get_num_threads(), 2);
  std::atomic<int> n{0};
  t2m::runtime::pool().run(8, [&](std::int64_t, int) { ++n; });
  EXPECT_EQ(n.load(), 8);
  t2m::nets::set_num_threads(1);
}
