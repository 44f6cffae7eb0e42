// model/sampler.h on the fixture bundle (seeded official networks at small sizes): bad requests
// first, then the length rules at their edges, the length distribution, output shapes, and
// determinism (same seed, different seeds, sample k independent of N, the noise seam).
#include "model/sampler.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "bundle_fixture.h"
#include "model/runtime/thread_pool.h"
#include "skeleton/error.h"

namespace t2m {
namespace {

namespace fs = std::filesystem;
using sampler::LengthSpec;
using sampler::SampleRequest;
using sampler::Sampler;

const std::vector<std::string> kTokens = {"a/DET", "person/NOUN", "walk/VERB", "forward/ADV", "and/CCONJ",
                                          "turn/VERB", "left/ADV"};

class SamplerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    T2M_REQUIRE_FIXTURE_BUNDLE();
    auto fb = test::make_fixture_contents();
    dir_ = tmp_.path / "b";
    bundle::write_bundle(dir_, fb->contents);
    sampler::SamplerOptions o;
    o.threads = 1;
    s_ = std::make_unique<Sampler>(bundle::load_bundle(dir_), o);
  }
  SampleRequest request(int n, std::uint64_t seed, std::optional<LengthSpec> len = std::nullopt) const {
    SampleRequest r;
    r.text = "a person walks forward and turns left";
    r.tokens = kTokens;
    r.num_samples = n;
    r.seed = seed;
    r.length = len;
    return r;
  }
  test::TempDir tmp_;
  fs::path dir_;
  std::unique_ptr<Sampler> s_;
};

// ---- bad input ---------------------------------------------------------------------------------

TEST_F(SamplerTest, BadRequests) {
  EXPECT_THROW(s_->sample(request(0, 1)), Error);
  EXPECT_THROW(s_->sample(request(sampler::kMaxSamples + 1, 1)), Error);
  EXPECT_THROW(s_->sample(request(1, 1, LengthSpec{2, false})), Error);
  EXPECT_THROW(s_->sample(request(1, 1, LengthSpec{300, false})), Error);
  EXPECT_THROW(s_->sample(request(1, 1, LengthSpec{10.0, true})), Error);
  EXPECT_THROW(s_->encode_tokens("", {}), Error);                                    // no words
  EXPECT_THROW(s_->encode_tokens("zq", {"zzzq/NOUN", "qqqz/VERB"}), Error);          // only unknown words
  EXPECT_THROW(s_->encode_tokens("bad", {"no-slash"}), Error);                       // malformed token
  try {
    s_->sample(request(1, 1, LengthSpec{197, false}));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("4..196"), std::string::npos) << e.what();
  }
}

TEST_F(SamplerTest, EmptyAndUnknownRawText) {
  if (!fs::exists("/usr/share/wordnet")) GTEST_SKIP() << "WordNet (wordnet-base) is not installed";
  EXPECT_THROW(s_->encode(""), Error);
  EXPECT_THROW(s_->encode("   \t "), Error);
  EXPECT_THROW(s_->encode("1234 !!"), Error);
  EXPECT_THROW(s_->encode("zxqv wqpt"), Error);
  const auto in = s_->encode("A person walks forward.");
  EXPECT_EQ(in.cap_len, static_cast<int>(in.tokens.size()) + 2);
  EXPECT_EQ(in.tokens.front(), "a/DET");
}

TEST(SamplerNoBundle, NoLengthEstimator) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  test::TempDir tmp;
  auto fb = test::make_fixture_contents();
  // The same weights without the estimator's tensors, declared without the component.
  safetensors::Writer w;
  for (const auto& v : fb->file->tensors())
    if (v.name.rfind("estimator.", 0) != 0) w.add(v.name, v.dtype, v.shape, v.data, v.size, fb->file);
  fb->contents.weights = &w;
  fb->contents.info.components = {bundle::Component::Generator, bundle::Component::Evaluator};
  bundle::write_bundle(tmp.path / "b", fb->contents);
  Sampler s(bundle::load_bundle(tmp.path / "b"));
  SampleRequest r;
  r.tokens = kTokens;
  EXPECT_THROW(s.sample(r), Error);  // a length must be sampled: clear error
  r.length = LengthSpec{40, false};
  EXPECT_EQ(s.sample(r).samples.at(0).frames, 40);
}

// ---- lengths -------------------------------------------------------------------------------------

TEST(SamplerLength, ParseAndRound) {
  struct Case {
    const char* text;
    int frames;  // -1: error
  };
  const Case cases[] = {{"4", 4},      {"5", 4},       {"6", 8},       {"64", 64},    {"195", 196}, {"196", 196},
                        {"3.2s", 64},  {"3.2 s", 64},  {"0.2s", 4},    {"9.8s", 196}, {"9.8S", 196}, {"2.01s", 40},
                        {"3", -1},     {"197", -1},    {"0", -1},      {"-8", -1},    {"9.9s", -1}, {"0.1s", -1},
                        {"abc", -1},   {"", -1},       {"12.5", -1},   {"s", -1},     {"4x", -1}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text);
    if (c.frames < 0) {
      EXPECT_THROW(sampler::resolve_length_frames(sampler::parse_length(c.text), 20.0, 4), Error);
    } else {
      EXPECT_EQ(sampler::resolve_length_frames(sampler::parse_length(c.text), 20.0, 4), c.frames);
    }
  }
  // KIT: 12.5 fps.
  EXPECT_EQ(sampler::resolve_length_frames(LengthSpec{3.2, true}, 12.5, 4), 40);
}

TEST_F(SamplerTest, LengthDistributionSumsToOne) {
  const auto d = s_->length_distribution(s_->encode_tokens("x", kTokens));
  ASSERT_EQ(d.probabilities.size(), 50u);
  EXPECT_NEAR(std::accumulate(d.probabilities.begin(), d.probabilities.end(), 0.0), 1.0, 1e-6);
  for (double p : d.probabilities) EXPECT_GE(p, 0.0);
  const int best = d.most_likely_class();
  for (double p : d.probabilities) EXPECT_LE(p, d.probabilities[best]);
  EXPECT_DOUBLE_EQ(d.seconds_of(10), 2.0);
}

TEST_F(SamplerTest, SampledLengthsRespectTheMinimumUnlessRedrawsRunOut) {
  const auto r = s_->sample(request(16, 3));
  ASSERT_TRUE(r.length.has_value());
  for (const auto& smp : r.samples) {
    EXPECT_TRUE(smp.length_sampled);
    EXPECT_GE(smp.length_draws, 1);
    EXPECT_LE(smp.length_draws, 3);
    if (smp.length_draws < 3) {
      EXPECT_GE(smp.codes, 10);  // t2m: below 10 codes is redrawn
    }
    EXPECT_GE(smp.codes, 1);
    EXPECT_LE(smp.frames, 196);
    EXPECT_EQ(smp.frames, smp.codes * 4);
  }
}

// ---- outputs -------------------------------------------------------------------------------------

TEST_F(SamplerTest, OutputShapesAndFiniteJoints) {
  const auto r = s_->sample(request(3, 11, LengthSpec{3.2, true}));
  ASSERT_EQ(r.samples.size(), 3u);
  EXPECT_EQ(r.text.cap_len, static_cast<int>(kTokens.size()) + 2);
  EXPECT_EQ(r.threads, 1);
  for (const auto& smp : r.samples) {
    EXPECT_EQ(smp.frames, 64);
    EXPECT_EQ(smp.codes, 16);
    EXPECT_FALSE(smp.length_sampled);
    EXPECT_EQ(smp.features.num_frames, 64);
    EXPECT_EQ(smp.features.dim, 263);
    EXPECT_EQ(smp.joints.num_frames, 64);
    EXPECT_EQ(smp.joints.num_joints, 22);
    EXPECT_FLOAT_EQ(smp.joints.fps, 20.0f);
    for (float v : smp.features.values) ASSERT_TRUE(std::isfinite(v));
    for (const auto& p : smp.joints.positions) ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
    ASSERT_EQ(smp.attention.size(), static_cast<std::size_t>(smp.codes * r.text.cap_len));
    for (int i = 0; i < smp.codes; ++i) {
      const double sum = std::accumulate(smp.attention.begin() + i * r.text.cap_len,
                                         smp.attention.begin() + (i + 1) * r.text.cap_len, 0.0);
      EXPECT_NEAR(sum, 1.0, 1e-5);  // no padding inside one text
    }
  }
  // Different samples of one call differ.
  EXPECT_NE(r.samples[0].features.values, r.samples[1].features.values);
}

TEST_F(SamplerTest, LongTextIsCutAndReported) {
  std::vector<std::string> many;
  for (int i = 0; i < 25; ++i) many.push_back(i % 2 ? "walk/VERB" : "forward/ADV");
  const auto in = s_->encode_tokens("long", many);
  EXPECT_EQ(in.tokens.size(), 20u);
  EXPECT_EQ(in.dropped_tokens, 5);
  EXPECT_EQ(in.cap_len, 22);
  auto r = request(1, 1, LengthSpec{8, false});
  r.tokens = many;
  EXPECT_EQ(s_->sample(r).text.dropped_tokens, 5);
}

// ---- determinism -----------------------------------------------------------------------------------

TEST_F(SamplerTest, SameSeedSameMotionsDifferentSeedsDiffer) {
  const auto a = s_->sample(request(2, 7));
  const auto b = s_->sample(request(2, 7));
  const auto c = s_->sample(request(2, 8));
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(a.samples[k].frames, b.samples[k].frames);
    EXPECT_EQ(a.samples[k].features.values, b.samples[k].features.values);
    EXPECT_EQ(a.samples[k].attention, b.samples[k].attention);
  }
  EXPECT_TRUE(a.samples[0].features.values != c.samples[0].features.values ||
              a.samples[1].features.values != c.samples[1].features.values);
  EXPECT_NE(sampler::sample_seed(7, 0), sampler::sample_seed(7, 1));
  EXPECT_NE(sampler::sample_seed(7, 1), sampler::sample_seed(8, 0));
}

TEST_F(SamplerTest, SampleKDoesNotDependOnN) {
  const auto one = s_->sample(request(1, 42));
  const auto eight = s_->sample(request(8, 42));
  const auto three = s_->sample(request(3, 42));
  ASSERT_EQ(eight.samples.size(), 8u);
  EXPECT_EQ(one.samples[0].frames, eight.samples[0].frames);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(three.samples[k].frames, eight.samples[k].frames) << k;
  auto max_diff = [](const FeatureMotion& x, const FeatureMotion& y) {
    double m = 0;
    for (std::size_t i = 0; i < x.values.size(); ++i) m = std::max(m, double(std::abs(x.values[i] - y.values[i])));
    return m;
  };
  // Bit for bit: the step loop sums each sample's products in one order whatever the batch
  // (model/batched_gemv.h), and the rest of the path works on each sample alone.
  EXPECT_EQ(max_diff(one.samples[0].features, eight.samples[0].features), 0.0);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(three.samples[k].features.values, eight.samples[k].features.values) << k;
    EXPECT_EQ(three.samples[k].joints.positions, eight.samples[k].joints.positions) << k;
  }
  // The same on 2 threads and in the reduced precisions (int8 rounds each sample's input against
  // its own peak). Joints too: they are computed from each sample's features alone.
  t2m::runtime::pool().set_adaptive(false);  // the workers take part even on a busy machine
  for (sampler::Precision p : {sampler::Precision::kFp32, sampler::Precision::kFp16, sampler::Precision::kInt8,
                               sampler::Precision::kBf16}) {
    sampler::SamplerOptions o;
    o.threads = 2;
    o.precision = p;
    Sampler reduced(bundle::load_bundle(dir_), o);
    const auto r_one = reduced.sample(request(1, 42));
    const auto r_eight = reduced.sample(request(8, 42));
    EXPECT_EQ(r_one.samples[0].features.values, r_eight.samples[0].features.values) << sampler::precision_name(p);
    EXPECT_EQ(r_one.samples[0].joints.positions, r_eight.samples[0].joints.positions) << sampler::precision_name(p);
    if (p != sampler::Precision::kFp32) EXPECT_NE(r_one.samples[0].features.values, one.samples[0].features.values);
  }
  t2m::runtime::pool().set_adaptive(true);
}

TEST_F(SamplerTest, NoiseSeamReplacesTheGenerator) {
  auto r1 = request(2, 1, LengthSpec{24, false});
  auto r2 = request(2, 999, LengthSpec{24, false});
  int calls = 0;
  const auto zeros = [&calls](int, int, float* out, int dim) {
    ++calls;
    std::fill(out, out + dim, 0.0f);
  };
  r1.noise = zeros;
  r2.noise = zeros;
  const auto a = s_->sample(r1);
  const auto b = s_->sample(r2);
  EXPECT_EQ(calls, 2 * 2 * 6);  // samples x calls x steps
  // Zero noise: z = mu, the seed no longer matters, and both samples are the same.
  EXPECT_EQ(a.samples[0].features.values, b.samples[0].features.values);
  // Two batch rows with the same input agree bit for bit (each row's sums in one fixed order).
  EXPECT_EQ(a.samples[0].features.values, a.samples[1].features.values);
}

// ---- reduced precision -----------------------------------------------------------------------------

TEST(SamplerPrecision, Parse) {
  for (auto p : {sampler::Precision::kAuto, sampler::Precision::kFp32, sampler::Precision::kFp16,
                 sampler::Precision::kInt8, sampler::Precision::kBf16})
    EXPECT_EQ(sampler::parse_precision(sampler::precision_name(p)), p) << sampler::precision_name(p);
  EXPECT_EQ(sampler::parse_precision("int8"), sampler::Precision::kInt8);
  for (const char* bad : {"", "FP32", "fp64", "int4", "bf16 ", "half"}) {
    try {
      sampler::parse_precision(bad, "--precision");
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("--precision"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(sampler::SamplerOptions{}.precision, sampler::Precision::kAuto);
}

// auto: float32 weights stay fp32; a float16 bundle runs fp16, which computes exactly what fp32
// computes on the same (half-valued) weights.
TEST_F(SamplerTest, AutoPrecisionIsFp16OnlyWhereItIsExact) {
  EXPECT_EQ(s_->precision(), sampler::Precision::kFp32);  // the fixture's weights are float32
  auto fb = test::make_fixture_contents(true);
  const fs::path half_dir = tmp_.path / "half";
  bundle::write_bundle(half_dir, fb->contents);
  sampler::SamplerOptions o;
  o.threads = 1;
  Sampler automatic(bundle::load_bundle(half_dir), o);
  EXPECT_EQ(automatic.precision(), sampler::Precision::kFp16);
  o.precision = sampler::Precision::kFp32;
  Sampler fp32(bundle::load_bundle(half_dir), o);
  EXPECT_EQ(fp32.precision(), sampler::Precision::kFp32);
  const auto r = request(3, 11, LengthSpec{196, false});
  const auto a = automatic.sample(r), b = fp32.sample(r);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(a.samples[k].features.values, b.samples[k].features.values) << k;
    EXPECT_EQ(a.samples[k].attention, b.samples[k].attention) << k;
  }
}

// fp16, int8 and bf16 against fp32 over a whole generation (fixture weights, float32, 196 frames,
// the same fixed noise): the deviation each option costs, in features and in joint positions.
TEST_F(SamplerTest, ReducedPrecisionsDeviateFromFp32ByRoundingOnly) {
  EXPECT_EQ(s_->precision(), sampler::Precision::kFp32);
  auto r = request(2, 5, LengthSpec{196, false});
  r.noise = [](int sample, int step, float* out, int dim) {
    for (int d = 0; d < dim; ++d) out[d] = static_cast<float>(std::sin(0.37 * d + 1.3 * step + 2.1 * sample));
  };
  const auto a = s_->sample(r);
  const struct {
    sampler::Precision precision;
    double feature_share, joint_m;  // bounds: of the largest |feature|, and in metres
  } cases[] = {{sampler::Precision::kFp16, 0.01, 0.02},
               {sampler::Precision::kInt8, 0.05, 0.10},
               {sampler::Precision::kBf16, 0.05, 0.10}};
  for (const auto& c : cases) {
    sampler::SamplerOptions o;
    o.threads = 1;
    o.precision = c.precision;
    Sampler reduced(bundle::load_bundle(dir_), o);
    EXPECT_EQ(reduced.precision(), c.precision);
    const auto b = reduced.sample(r);
    const auto b2 = reduced.sample(r);
    double feature = 0, scale = 0, joint = 0;
    for (int k = 0; k < 2; ++k) {
      const auto& fa = a.samples[k].features.values;
      const auto& fb = b.samples[k].features.values;
      ASSERT_EQ(fa.size(), fb.size());
      EXPECT_EQ(fb, b2.samples[k].features.values);  // deterministic
      for (std::size_t i = 0; i < fa.size(); ++i) {
        ASSERT_TRUE(std::isfinite(fb[i]));
        feature = std::max(feature, double(std::abs(fa[i] - fb[i])));
        scale = std::max(scale, double(std::abs(fa[i])));
      }
      const auto& ja = a.samples[k].joints.positions;
      const auto& jb = b.samples[k].joints.positions;
      for (std::size_t i = 0; i < ja.size(); ++i) {
        const auto d = ja[i] - jb[i];
        joint = std::max(joint, std::sqrt(double(d.x) * d.x + double(d.y) * d.y + double(d.z) * d.z));
      }
    }
    const char* name = sampler::precision_name(c.precision);
    std::printf("%s vs fp32, 196 frames: max |feature difference| %.3g (max |feature| %.3g), max joint difference %.3g m\n",
                name, feature, scale, joint);
    EXPECT_GT(feature, 0.0) << name;  // it really ran reduced
    EXPECT_LT(feature, c.feature_share * scale) << name;
    EXPECT_LT(joint, c.joint_m) << name;
  }
}

}  // namespace
}  // namespace t2m
