// The whole path a user's motion takes, end to end: a model trained for a few steps on a tiny
// dataset (tests/train_fixture.h; autoencoder, length estimator and generator stages) -> its bundle ->
// Sampler -> de-normalised features -> joints -> BVH (skeleton/bvh_writer.h) -> parsed back.
// Bad input first, then given and sampled lengths at the edges, in fp32 and bf16.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "model/bundle.h"
#include "model/sampler.h"
#include "model/trainer.h"
#include "skeleton/bvh.h"
#include "skeleton/bvh_writer.h"
#include "skeleton/error.h"
#include "train_fixture.h"

namespace t2m {
namespace {

namespace fs = std::filesystem;

constexpr int kUnit = 4;
constexpr int kJoints = 22;
constexpr int kBvhJoints = 27;  // 22 SMPL joints + 5 chain-start joints (bvh_writer.h)
const std::vector<std::string> kTokens = {"a/DET", "person/NOUN", "walk/VERB", "forward/ADV"};


// Trained once for the whole file: a few steps of each stage sampling needs.
class SamplePipeline : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(fs::temp_directory_path() / ("t2m_sample_pipeline_" + std::to_string(::getpid())));
    fs::remove_all(*root_);
    const test::TinyDataset data = test::make_tiny_dataset(*root_ / "data", 16, 4);
    train::TrainOptions o;
    o.data = data.dir;
    o.out = *root_ / "train";
    o.vectors = data.vectors;
    o.progress = false;
    o.log = nullptr;
    o.command = {"t2m train (sample_pipeline_test)"};
    train::TrainConfig& c = o.config;
    c.network = test::tiny_network();
    c.threads = 1;
    c.seed = 5;
    c.checkpoint_every = 100;
    c.autoencoder = {1, 4, 1e-3, 0.0, 3, 1};
    c.length = {1, 4, 1e-3, 0.5, 3, 1};
    c.generator = {1, 4, 1e-3, 0.5, 3, 1};
    c.schedule_start = 10;
    c.schedule_end = 10;
    for (train::Stage s : {train::Stage::Autoencoder, train::Stage::Length, train::Stage::Generator})
      ASSERT_TRUE(train::train_stage(s, o).finished) << train::stage_name(s);
    bundle_ = new fs::path(train::write_trained_bundle(o));
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(*root_, ec);
    delete root_;
    delete bundle_;
  }
  static std::unique_ptr<sampler::Sampler> make(sampler::Precision precision = sampler::Precision::kFp32) {
    sampler::SamplerOptions o;
    o.threads = 1;
    o.precision = precision;
    return std::make_unique<sampler::Sampler>(bundle::load_bundle(*bundle_), o);
  }
  static sampler::SampleRequest request(int n, std::optional<sampler::LengthSpec> length) {
    sampler::SampleRequest r;
    r.text = "a person walks forward";
    r.tokens = kTokens;
    r.num_samples = n;
    r.seed = 9;
    r.length = length;
    return r;
  }
  // features -> joints -> BVH file -> parsed: shapes, lengths, finite values.
  void check_motion(const sampler::Sample& s, const std::string& what) {
    SCOPED_TRACE(what);
    EXPECT_EQ(s.frames, s.codes * kUnit);
    EXPECT_EQ(s.features.num_frames, s.frames);
    EXPECT_EQ(s.features.dim, test::kFixtureDim);
    ASSERT_EQ(s.features.values.size(), static_cast<std::size_t>(s.frames) * test::kFixtureDim);
    for (float v : s.features.values) ASSERT_TRUE(std::isfinite(v));
    EXPECT_EQ(s.joints.num_frames, s.frames);
    EXPECT_EQ(s.joints.num_joints, kJoints);
    ASSERT_EQ(s.joints.positions.size(), static_cast<std::size_t>(s.frames) * kJoints);
    for (const auto& p : s.joints.positions) ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));

    const fs::path path = *root_ / (what + ".bvh");
    write_t2m_bvh(path, s.joints);
    const BvhMotion bvh = read_bvh(path);
    EXPECT_EQ(bvh.num_frames, s.frames);
    EXPECT_NEAR(bvh.frame_time, 1.0 / 20.0, 1e-9);
    EXPECT_EQ(static_cast<int>(bvh.real_joints().size()), kBvhJoints);
    EXPECT_EQ(bvh.find("pelvis"), 0);
    ASSERT_EQ(bvh.values.size(), static_cast<std::size_t>(bvh.num_frames) * bvh.channels_per_frame);
    for (double v : bvh.values) ASSERT_TRUE(std::isfinite(v));
  }
  static fs::path* root_;
  static fs::path* bundle_;
};
fs::path* SamplePipeline::root_ = nullptr;
fs::path* SamplePipeline::bundle_ = nullptr;

// ---- bad input ---------------------------------------------------------------------------------

TEST_F(SamplePipeline, BadInputIsAClearError) {
  auto s = make();
  EXPECT_THROW(s->sample(request(0, sampler::LengthSpec{40, false})), Error);
  EXPECT_THROW(s->sample(request(1, sampler::LengthSpec{200, false})), Error);
  EXPECT_THROW(s->encode_tokens("x", {"zzzq/NOUN"}), Error);  // no known word
  EXPECT_THROW(sampler::parse_precision("fp8"), Error);
  JointMotion empty;  // no frames, no joints: the BVH writer refuses it
  EXPECT_THROW(write_t2m_bvh(*root_ / "empty.bvh", empty), Error);
  EXPECT_FALSE(fs::exists(*root_ / "empty.bvh"));
}

// ---- the whole path ------------------------------------------------------------------------------

TEST_F(SamplePipeline, TrainedBundleHasWhatSamplingNeeds) {
  const bundle::Bundle b = bundle::load_bundle(*bundle_);
  EXPECT_TRUE(b.info.has(bundle::Component::Generator));
  EXPECT_TRUE(b.info.has(bundle::Component::LengthEstimator));
  EXPECT_EQ(b.info.network, test::tiny_network());
}

TEST_F(SamplePipeline, GivenLengthsAtTheEdges) {
  auto s = make();
  struct Case {
    int frames_asked, frames;
  };
  for (const Case c : {Case{4, 4}, Case{41, 40}, Case{196, 196}}) {
    const auto r = s->sample(request(2, sampler::LengthSpec{static_cast<double>(c.frames_asked), false}));
    ASSERT_EQ(r.samples.size(), 2u);
    for (const auto& smp : r.samples) {
      EXPECT_EQ(smp.frames, c.frames);
      EXPECT_EQ(smp.codes, c.frames / kUnit);
      check_motion(smp, "given_" + std::to_string(c.frames) + "_" + std::to_string(smp.index));
    }
  }
}

TEST_F(SamplePipeline, SampledLengths) {
  auto s = make();
  const auto r = s->sample(request(3, std::nullopt));
  ASSERT_TRUE(r.length.has_value());
  EXPECT_EQ(r.length->probabilities.size(), 50u);
  for (const auto& smp : r.samples) {
    EXPECT_TRUE(smp.length_sampled);
    EXPECT_GE(smp.codes, 1);
    EXPECT_LE(smp.frames, sampler::kMaxFrames);
    check_motion(smp, "sampled_" + std::to_string(smp.index));
  }
}

TEST_F(SamplePipeline, ReducedPrecisionsGoThroughTheSamePath) {
  auto fp32 = make();
  const auto a = fp32->sample(request(2, sampler::LengthSpec{64, false}));
  for (auto precision : {sampler::Precision::kFp16, sampler::Precision::kInt8, sampler::Precision::kBf16}) {
    const char* name = sampler::precision_name(precision);
    auto reduced = make(precision);
    EXPECT_EQ(reduced->precision(), precision);
    const auto b = reduced->sample(request(2, sampler::LengthSpec{64, false}));
    for (int k = 0; k < 2; ++k) {
      check_motion(b.samples[k], std::string(name) + "_" + std::to_string(k));
      double joint = 0;
      for (std::size_t i = 0; i < a.samples[k].joints.positions.size(); ++i) {
        const glm::vec3 d = a.samples[k].joints.positions[i] - b.samples[k].joints.positions[i];
        joint = std::max(joint, static_cast<double>(std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z)));
      }
      std::printf("sample %d: %s vs fp32 max joint difference %.3g m\n", k, name, joint);
      EXPECT_LT(joint, 0.05) << name;  // a few steps of training: small weights, rounding stays small
    }
  }
}

}  // namespace
}  // namespace t2m
