// The evaluation metrics: every invalid input first, then the official functions' results on the
// fixture embeddings (to 1e-9), then constructed inputs whose answers are known in closed form.
#include "model/metrics.h"

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "model/safetensors.h"
#include "shared_data.h"
#include "skeleton/error.h"

namespace t2m::metrics {
namespace {

constexpr const char* kCases = "reference/fixtures/official_modules/cases.safetensors";

Embeddings gaussian_set(std::int64_t rows, std::int64_t cols, std::uint64_t seed, double scale = 1.0,
                        double shift = 0.0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, scale);
  Embeddings e(rows, cols);
  for (double& v : e.data) v = normal(rng) + shift;
  return e;
}

Embeddings filled(std::int64_t rows, std::int64_t cols, double value) {
  return Embeddings(rows, cols, std::vector<double>(static_cast<std::size_t>(rows * cols), value));
}

// Runs `call` and checks that it throws t2m::Error whose message contains `needle`.
void expect_error(const std::function<void()>& call, const std::string& needle) {
  try {
    call();
    ADD_FAILURE() << "no error; expected one mentioning \"" << needle << "\"";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << "message: " << e.what();
  }
}

Embeddings from_fixture(const safetensors::File& file, const char* name) {
  const auto& view = file.at(name);
  EXPECT_EQ(view.shape.size(), 2u) << name;
  return Embeddings(view.shape[0], view.shape[1], safetensors::decode_f64(view));
}

// ---- invalid inputs ---------------------------------------------------------------------------------

TEST(MetricsInvalid, EmbeddingsThemselves) {
  const Embeddings good = gaussian_set(32, 4, 1);
  expect_error([] { validate_embeddings(Embeddings(), "x"); }, "x: is empty (0x0)");
  expect_error([] { validate_embeddings(Embeddings(3, 0), "x"); }, "is empty");
  expect_error([] { validate_embeddings(Embeddings(-2, 3), "x"); }, "is empty (-2x3)");
  expect_error([] { validate_embeddings(Embeddings(2, 3, {1.0, 2.0}), "x"); }, "has 2 values, expected 2x3");
  Embeddings nan = good;
  nan.at(5, 2) = std::nan("");
  expect_error([&] { validate_embeddings(nan, "x"); }, "row 5, column 2 is NaN");
  Embeddings inf = good;
  inf.at(0, 1) = INFINITY;
  expect_error([&] { validate_embeddings(inf, "x"); }, "row 0, column 1 is infinite");
  EXPECT_NO_THROW(validate_embeddings(good, "x"));
}

TEST(MetricsInvalid, Matching) {
  const Embeddings text = gaussian_set(32, 4, 1);
  expect_error([&] { match_batch(text, gaussian_set(31, 4, 2)); }, "shapes differ: 32x4 vs 31x4");
  expect_error([&] { match_batch(text, gaussian_set(32, 5, 2)); }, "shapes differ: 32x4 vs 32x5");
  expect_error([&] { match_batch(gaussian_set(2, 4, 1), gaussian_set(2, 4, 2)); }, "at least 3 pairs");
  Embeddings nan = gaussian_set(32, 4, 2);
  nan.at(31, 3) = std::nan("");
  expect_error([&] { match_batch(text, nan); }, "motion embeddings: value at row 31, column 3 is NaN");
  expect_error([&] { matching_metrics(text, nan); }, "motion embeddings");
  expect_error([&] { matching_metrics(gaussian_set(31, 4, 1), gaussian_set(31, 4, 2)); },
               "at least one batch of 32 pairs, got 31");
  expect_error([&] { matching_metrics(text, gaussian_set(32, 4, 2), 2); }, "batch size: must be at least 3");
  expect_error([&] { matching_metrics(text, gaussian_set(64, 4, 2)); }, "shapes differ");
}

TEST(MetricsInvalid, Fid) {
  expect_error([] { activation_statistics(gaussian_set(1, 4, 1)); }, "at least 2 samples, got 1");
  expect_error([] { fid(gaussian_set(1, 4, 1), gaussian_set(10, 4, 2)); },
               "first embeddings: a covariance needs at least 2 samples, got 1");
  expect_error([] { fid(gaussian_set(10, 4, 1), gaussian_set(1, 4, 2)); }, "second embeddings: a covariance");
  expect_error([] { fid(gaussian_set(10, 4, 1), gaussian_set(10, 5, 2)); }, "dimensions differ: 4 vs 5");
  Embeddings nan = gaussian_set(10, 4, 2);
  nan.at(3, 0) = std::nan("");
  expect_error([&] { fid(gaussian_set(10, 4, 1), nan); }, "second embeddings: value at row 3, column 0 is NaN");

  const Gaussian g = activation_statistics(gaussian_set(10, 4, 1));
  Gaussian short_mean = g;
  short_mean.mean.pop_back();
  expect_error([&] { frechet_distance(short_mean, g); }, "first distribution mean: has 3 values, expected 4");
  Gaussian short_cov = g;
  short_cov.cov.resize(15);
  expect_error([&] { frechet_distance(g, short_cov); }, "second distribution covariance: has 15 values");
  Gaussian nan_cov = g;
  nan_cov.cov[5] = std::nan("");
  expect_error([&] { frechet_distance(g, nan_cov); }, "covariance: value at row 1, column 1 is NaN");
  Gaussian empty;
  expect_error([&] { frechet_distance(empty, g); }, "dimension must be positive");
  const Gaussian other = activation_statistics(gaussian_set(10, 3, 1));
  expect_error([&] { frechet_distance(g, other); }, "dimensions differ: 4 vs 3");
}

TEST(MetricsInvalid, Diversity) {
  // The official assertion is rows > diversity_times: 300 samples are too few for 300 pairs.
  expect_error([] { diversity(gaussian_set(299, 4, 1)); }, "needs more than 300 samples, got 299");
  expect_error([] { diversity(gaussian_set(300, 4, 1)); }, "needs more than 300 samples, got 300");
  expect_error([] { diversity(gaussian_set(301, 4, 1), 0); }, "diversity times: must be positive");
  Embeddings nan = gaussian_set(400, 4, 1);
  nan.at(399, 3) = NAN;
  expect_error([&] { diversity(nan); }, "row 399, column 3 is NaN");
  EXPECT_NO_THROW(diversity(gaussian_set(301, 4, 1)));
}

TEST(MetricsInvalid, Multimodality) {
  expect_error([] { multimodality({}); }, "no texts given");
  const std::vector<Embeddings> ok(3, gaussian_set(30, 4, 1));
  expect_error([&] { multimodality(ok, 0); }, "multimodality times: must be positive");
  expect_error([] { multimodality({gaussian_set(10, 4, 1)}); }, "need more than 10 repeats per text, got 10");
  expect_error([] { multimodality({gaussian_set(30, 4, 1), gaussian_set(29, 4, 2)}); },
               "text 1: shape 29x4 differs from text 0's 30x4");
  std::vector<Embeddings> nan = ok;
  nan[2].at(7, 1) = NAN;
  expect_error([&] { multimodality(nan); }, "multimodality embeddings of text 2: value at row 7, column 1 is NaN");
  EXPECT_NO_THROW(multimodality(ok));
}

TEST(MetricsInvalid, MeanInterval) {
  expect_error([] { mean_interval({}); }, "no values");
  expect_error([] { mean_interval({1.0, NAN}); }, "replication values: value at row 1");
}

// ---- the official functions' results (fixtures) -------------------------------------------------

TEST(MetricsOfficial, RPrecisionAndMatchingScore) {
  T2M_REQUIRE_SHARED(kCases);
  const safetensors::File file(test::shared_path(kCases));
  const Embeddings text = from_fixture(file, "metrics.text_emb");
  const Embeddings motion = from_fixture(file, "metrics.motion_emb");
  const auto counts = safetensors::decode_i64(file.at("metrics.r_precision_top3_counts"));
  const double distance_sum = safetensors::decode_f64(file.at("metrics.matching_score_sum")).at(0);
  ASSERT_EQ(counts.size(), 3u);

  const BatchMatch batch = match_batch(text, motion);
  for (int k = 0; k < kTopK; ++k) EXPECT_EQ(batch.top_k_hits[k], counts[k]) << "top-" << k + 1;
  EXPECT_NEAR(batch.distance_sum, distance_sum, 1e-9);
  EXPECT_EQ(batch.samples, 32);

  const MatchingResult all = matching_metrics(text, motion);
  for (int k = 0; k < kTopK; ++k) EXPECT_DOUBLE_EQ(all.r_precision[k], counts[k] / 32.0);
  EXPECT_NEAR(all.matching_score, distance_sum / 32.0, 1e-9);
  EXPECT_EQ(all.dropped, 0);
}

TEST(MetricsOfficial, Fid) {
  T2M_REQUIRE_SHARED(kCases);
  const safetensors::File file(test::shared_path(kCases));
  const Embeddings a = from_fixture(file, "metrics.fid_a");
  const Embeddings b = from_fixture(file, "metrics.fid_b");
  ASSERT_EQ(a.rows, 40);
  ASSERT_EQ(b.rows, 50);
  const FidResult result = fid(a, b);
  EXPECT_NEAR(result.fid, safetensors::decode_f64(file.at("metrics.fid")).at(0), 1e-9);
  EXPECT_FALSE(result.regularized);
  EXPECT_DOUBLE_EQ(result.fid, result.mean_term + result.trace_term);
}

// ---- constructed inputs ---------------------------------------------------------------------------

TEST(MetricsMatching, PerfectlySeparatedPairs) {
  // text_i = motion_i = 10·e_i: every text's own motion is at distance 0, all others at 10√2.
  Embeddings e(32, 32);
  for (int i = 0; i < 32; ++i) e.at(i, i) = 10.0;
  const MatchingResult r = matching_metrics(e, e);
  for (int k = 0; k < kTopK; ++k) EXPECT_EQ(r.r_precision[k], 1.0);
  EXPECT_NEAR(r.matching_score, 0.0, 1e-6);  // sqrt of round-off of |t|²+|m|²−2t·m
}

TEST(MetricsMatching, KnownRanks) {
  // 1-d motions at 0..31; text i sits past its motion so that the own motion ranks 0, 1, 2 or 3:
  // +0.1 (own nearest), +0.6 (i+1 nearer), +1.1 (i+1, i+2 nearer), +1.6 (i+1, i+2, i+3 nearer).
  const double offsets[4] = {0.1, 0.6, 1.1, 1.6};
  Embeddings text(32, 1), motion(32, 1);
  double expected_sum = 0.0;
  for (int i = 0; i < 32; ++i) {
    const double offset = i <= 28 ? offsets[i % 4] : offsets[0];
    motion.at(i, 0) = i;
    text.at(i, 0) = i + offset;
    expected_sum += offset;
  }
  const BatchMatch b = match_batch(text, motion);
  EXPECT_EQ(b.top_k_hits[0], 11);  // 8 of rank 0 among 0..28 plus 29, 30, 31
  EXPECT_EQ(b.top_k_hits[1], 18);  // + 7 of rank 1
  EXPECT_EQ(b.top_k_hits[2], 25);  // + 7 of rank 2; the 7 of rank 3 miss
  EXPECT_NEAR(b.distance_sum, expected_sum, 1e-9);
}

TEST(MetricsMatching, TiesRankInIndexOrder) {
  // All motions equal: every distance ties, so text i's own motion is at position i.
  // 1-d, so every product t·m is one multiplication and the ties are exact.
  const Embeddings motion = filled(32, 1, 1.0);
  const BatchMatch b = match_batch(gaussian_set(32, 1, 5), motion);
  EXPECT_EQ(b.top_k_hits[0], 1);
  EXPECT_EQ(b.top_k_hits[1], 2);
  EXPECT_EQ(b.top_k_hits[2], 3);
}

TEST(MetricsMatching, BatchesOf32DropTheRemainder) {
  const Embeddings text = gaussian_set(70, 6, 3);
  const Embeddings motion = gaussian_set(70, 6, 4);
  const MatchingResult all = matching_metrics(text, motion);
  EXPECT_EQ(all.samples, 64);
  EXPECT_EQ(all.dropped, 6);
  // Equal to the two batches computed one by one.
  std::int64_t hits[kTopK] = {0, 0, 0};
  double sum = 0.0;
  for (int b = 0; b < 2; ++b) {
    Embeddings t(32, 6), m(32, 6);
    std::copy(text.row(32 * b), text.row(32 * b + 32), t.data.begin());
    std::copy(motion.row(32 * b), motion.row(32 * b + 32), m.data.begin());
    const BatchMatch one = match_batch(t, m);
    for (int k = 0; k < kTopK; ++k) hits[k] += one.top_k_hits[k];
    sum += one.distance_sum;
  }
  for (int k = 0; k < kTopK; ++k) EXPECT_EQ(all.top_k_hits[k], hits[k]);
  EXPECT_NEAR(all.distance_sum, sum, 1e-9);
  EXPECT_NEAR(all.matching_score, sum / 64.0, 1e-9);
  // A smaller batch size means fewer distractors: top-k can only rise on average, and all rows count.
  const MatchingResult small = matching_metrics(text, motion, 10);
  EXPECT_EQ(small.samples, 70);
  EXPECT_EQ(small.dropped, 0);
}

TEST(MetricsFid, StatisticsAreNumpyCov) {
  // Rows (1,2), (3,6), (5,4): mean (3,4); np.cov = [[4,2],[2,4]].
  const Gaussian g = activation_statistics(Embeddings(3, 2, {1, 2, 3, 6, 5, 4}));
  EXPECT_DOUBLE_EQ(g.mean[0], 3.0);
  EXPECT_DOUBLE_EQ(g.mean[1], 4.0);
  const double expected[4] = {4, 2, 2, 4};
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(g.cov[i], expected[i], 1e-12);
  EXPECT_EQ(g.samples, 3);
}

TEST(MetricsFid, SetAgainstItselfAndShifted) {
  const Embeddings a = gaussian_set(500, 16, 11, 2.0);
  const FidResult self = fid(a, a);
  EXPECT_NEAR(self.fid, 0.0, 1e-9);
  EXPECT_FALSE(self.regularized);

  const std::vector<double> shift = {0.5, -1.0, 2.0, 0.0, 3.0, 0.25, -0.75, 1.5,
                                     0.0, 0.0, -2.0, 1.0, 0.1, -0.1, 0.2, 4.0};
  Embeddings b = a;
  double shift_sq = 0.0;
  for (std::int64_t c = 0; c < 16; ++c) shift_sq += shift[c] * shift[c];
  for (std::int64_t r = 0; r < b.rows; ++r)
    for (std::int64_t c = 0; c < 16; ++c) b.at(r, c) += shift[c];
  const FidResult shifted = fid(a, b);
  EXPECT_NEAR(shifted.fid, shift_sq, 1e-9);
  EXPECT_NEAR(shifted.trace_term, 0.0, 1e-9);
}

// Σ = R diag(v) Rᵀ with R a rotation by `angle` in the (0,1) plane of a 3-d space.
Gaussian rotated(const std::vector<double>& mean, const double (&v)[3], double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  const double r[3][3] = {{c, -s, 0}, {s, c, 0}, {0, 0, 1}};
  Gaussian g;
  g.dim = 3;
  g.mean = mean;
  g.cov.assign(9, 0.0);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) g.cov[i * 3 + j] += r[i][k] * v[k] * r[j][k];
  return g;
}

TEST(MetricsFid, ClosedForms) {
  // Commuting covariances (same eigenvectors): Tr term = Σ (√a_k − √b_k)².
  const double va[3] = {4.0, 1.0, 9.0}, vb[3] = {1.0, 0.25, 16.0};
  const FidResult commuting = frechet_distance(rotated({1, 2, 3}, va, 0.7), rotated({0, 0, 1}, vb, 0.7));
  EXPECT_NEAR(commuting.fid, 1 + 4 + 4 + (2 - 1) * (2 - 1) + 0.25 + 1, 1e-12);

  // Non-commuting 2×2 (embedded in 3-d with a shared third axis): Σ1Σ2 has eigenvalues λ1, λ2 with
  // (√λ1 + √λ2)² = tr(Σ1Σ2) + 2·sqrt(det Σ1 · det Σ2).
  const double v1[3] = {4.0, 1.0, 1.0}, v2[3] = {3.0, 0.5, 1.0};
  const Gaussian g1 = rotated({0, 0, 0}, v1, 0.0), g2 = rotated({0, 0, 0}, v2, 0.9);
  double tr_product = 0.0;
  for (int i = 0; i < 2; ++i)
    for (int k = 0; k < 2; ++k) tr_product += g1.cov[i * 3 + k] * g2.cov[k * 3 + i];
  const double tr_sqrt = std::sqrt(tr_product + 2.0 * std::sqrt(4.0 * 1.0 * 3.0 * 0.5)) + 1.0;
  const FidResult general = frechet_distance(g1, g2);
  EXPECT_NEAR(general.fid, (4 + 1 + 1) + (3 + 0.5 + 1) - 2 * tr_sqrt, 1e-12);
  EXPECT_FALSE(general.regularized);

  // Ill-conditioned but regular (condition 1e8 each, 2e16 for the product): no offset is taken.
  const double vc[3] = {1e4, 1.0, 1e-4}, vd[3] = {2e4, 2.0, 2e-4};
  const FidResult ill = frechet_distance(rotated({0, 0, 0}, vc, 0.3), rotated({0, 0, 0}, vd, 0.3));
  EXPECT_FALSE(ill.regularized);
  EXPECT_NEAR(ill.fid, (3.0 - 2.0 * std::sqrt(2.0)) * (1e4 + 1.0 + 1e-4), 1e-8);

  // Sample sets with exactly diagonal covariance: ±a_k·e_k (mean 0, variance 2a_k²/5 per axis).
  auto plus_minus = [](const double (&a)[3], double shift) {
    Embeddings e(6, 3);
    for (int k = 0; k < 3; ++k) {
      e.at(2 * k, k) = a[k];
      e.at(2 * k + 1, k) = -a[k];
    }
    for (double& x : e.data) x += shift;
    return e;
  };
  const double a[3] = {1.0, 2.0, 3.0}, b[3] = {2.0, 2.0, 1.0};
  double expected = 3 * 0.5 * 0.5;  // mean term of the shift 0.5 on every axis
  for (int k = 0; k < 3; ++k) {
    const double sa = std::sqrt(2 * a[k] * a[k] / 5), sb = std::sqrt(2 * b[k] * b[k] / 5);
    expected += (sa - sb) * (sa - sb);
  }
  EXPECT_NEAR(fid(plus_minus(a, 0.0), plus_minus(b, 0.5)).fid, expected, 1e-12);
}

TEST(MetricsFid, SingularCovariancesTakeTheOfficialOffset) {
  // Fewer samples than dimensions: Σ has rank ≤ 4 in 8-d, so Σ1Σ2 is singular.
  const FidResult few = fid(gaussian_set(5, 8, 21), gaussian_set(5, 8, 22));
  EXPECT_TRUE(few.regularized);
  EXPECT_TRUE(std::isfinite(few.fid));
  EXPECT_GT(few.fid, 0.0);

  // Constant sets: Σ = 0, the square root is taken of (1e-6·I)² while the traces stay those of
  // Σ = 0 (as the official code does), so d² = ‖shift‖² − 2·dim·1e-6.
  const FidResult constant = fid(filled(10, 4, 1.0), filled(12, 4, 3.0));
  EXPECT_TRUE(constant.regularized);
  EXPECT_NEAR(constant.fid, 4 * 4.0 - 2 * 4 * kFidEpsilon, 1e-12);
}

TEST(MetricsDiversity, KnownDistances) {
  // Identical embeddings: every pair at distance 0.
  EXPECT_EQ(diversity(filled(400, 8, 3.0)), 0.0);

  // 301 scaled basis vectors: two rows are 5√2 apart unless they are the same row, so the value is
  // 5√2·(differing pairs)/300.
  Embeddings simplex(301, 301);
  for (int i = 0; i < 301; ++i) simplex.at(i, i) = 5.0;
  const double d = diversity(simplex, kDiversityTimes, 7);
  const double pairs = d / (5.0 * std::sqrt(2.0)) * kDiversityTimes;
  EXPECT_NEAR(pairs, std::round(pairs), 1e-9);
  EXPECT_GT(pairs, 290.0);
  EXPECT_LE(pairs, 300.0);

  // Same seed, same pairs: distances scale with the embeddings and ignore a translation.
  const Embeddings g = gaussian_set(1000, 16, 31);
  Embeddings scaled = g;
  for (double& x : scaled.data) x = 3.0 * x + 7.0;
  EXPECT_NEAR(diversity(scaled, kDiversityTimes, 99), 3.0 * diversity(g, kDiversityTimes, 99), 1e-9);
  EXPECT_EQ(diversity(g, kDiversityTimes, 99), diversity(g, kDiversityTimes, 99));
  EXPECT_NE(diversity(g, kDiversityTimes, 99), diversity(g, kDiversityTimes, 100));
  // Independent standard normals in 16-d: E‖a − b‖ ≈ √(2·16) (within sampling error of 300 pairs).
  EXPECT_NEAR(diversity(g, kDiversityTimes, 99), std::sqrt(32.0), 0.4);
}

TEST(MetricsMultimodality, KnownDistances) {
  // Identical repeats: 0.
  EXPECT_EQ(multimodality(std::vector<Embeddings>(5, filled(30, 4, 2.0))), 0.0);

  // Text t's 30 repeats are the scaled basis vectors (t+1)·e_r; the draws are shared by all texts
  // (as the official code), so text t contributes (t+1)·√2·(differing pairs)/10.
  std::vector<Embeddings> texts;
  for (int t = 0; t < 4; ++t) {
    Embeddings e(30, 30);
    for (int r = 0; r < 30; ++r) e.at(r, r) = t + 1.0;
    texts.push_back(e);
  }
  const double mm = multimodality(texts, kMultimodalityTimes, 3);
  const double pairs = mm / (std::sqrt(2.0) * (1 + 2 + 3 + 4) / 4.0) * kMultimodalityTimes;
  EXPECT_NEAR(pairs, std::round(pairs), 1e-9);
  EXPECT_GE(pairs, 5.0);
  EXPECT_LE(pairs, 10.0);
  EXPECT_EQ(mm, multimodality(texts, kMultimodalityTimes, 3));
}

TEST(MetricsReplications, MeanInterval) {
  // np.mean = 2.5, np.std = √1.25, interval = 1.96·√1.25/√4.
  const MeanInterval m = mean_interval({1.0, 2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(m.mean, 2.5);
  EXPECT_NEAR(m.interval, 1.96 * std::sqrt(1.25) / 2.0, 1e-15);
  const MeanInterval one = mean_interval({0.7});
  EXPECT_DOUBLE_EQ(one.mean, 0.7);
  EXPECT_EQ(one.interval, 0.0);
  EXPECT_EQ(mean_interval(std::vector<double>(20, 3.0)).interval, 0.0);
}

}  // namespace
}  // namespace t2m::metrics
