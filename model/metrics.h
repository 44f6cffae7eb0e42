// The evaluation metrics of Guo et al. 2022 (official utils/metrics.py and final_evaluations.py,
// docs/official_t2m.md §7): R-precision, matching score (MM-Dist), FID, Diversity, MultiModality and the
// mean ± 95% interval over replications. Everything is float64, as numpy computes it.
// Torch-free header: embeddings travel as plain row-major matrices; libtorch is used only inside
// metrics.cpp. Bad input (mismatched sizes, NaN, too few samples) throws t2m::Error naming the
// argument at fault.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace t2m::metrics {

// Settings of the official protocol (final_evaluations.py).
constexpr int kBatchSize = 32;             // R-precision / MM-Dist batches: each text vs 31 others
constexpr int kTopK = 3;                   // top-1, top-2, top-3
constexpr int kDiversityTimes = 300;       // pairs drawn for Diversity
constexpr int kMultimodalityTimes = 10;    // pairs drawn among one text's repeats
constexpr int kMultimodalitySamples = 100; // texts used for MultiModality (the driver picks them)
constexpr int kMultimodalityRepeats = 30;  // generations per such text (the driver makes them)
constexpr int kReplications = 20;
constexpr double kFidEpsilon = 1e-6;       // the official diagonal offset when Σ1Σ2 is singular
constexpr double kConfidenceZ = 1.96;      // 95% normal interval

// Embeddings, one sample per row, row-major (rows × cols).
struct Embeddings {
  std::int64_t rows = 0;
  std::int64_t cols = 0;
  std::vector<double> data;  // size rows * cols

  Embeddings() = default;
  Embeddings(std::int64_t rows_, std::int64_t cols_)
      : rows(rows_), cols(cols_), data(rows_ > 0 && cols_ > 0 ? static_cast<std::size_t>(rows_ * cols_) : 0, 0.0) {}
  Embeddings(std::int64_t rows_, std::int64_t cols_, std::vector<double> values)
      : rows(rows_), cols(cols_), data(std::move(values)) {}

  double& at(std::int64_t r, std::int64_t c) { return data[static_cast<std::size_t>(r * cols + c)]; }
  double at(std::int64_t r, std::int64_t c) const { return data[static_cast<std::size_t>(r * cols + c)]; }
  const double* row(std::int64_t r) const { return data.data() + r * cols; }
};

// Throws t2m::Error (field = `name`) unless rows, cols > 0, data.size() == rows·cols and every
// value is finite.
void validate_embeddings(const Embeddings& e, const char* name);

// ---- R-precision and matching score -------------------------------------------------------------

// One batch as calculate_R_precision(text, motion, 3, sum_all=True) and the trace of its distance
// matrix: distances sqrt(|t|² + |m|² − 2 t·m) (round-off negatives clamped to 0, where numpy would
// give NaN); for each text the motions ranked ascending (ties in index order, as a stable sort);
// hit k when its own motion is among the first k, cumulative over k.
struct BatchMatch {
  std::array<std::int64_t, kTopK> top_k_hits{};  // texts whose own motion ranks < k+1
  double distance_sum = 0.0;                     // Σ_i ‖text_i − motion_i‖ (trace)
  std::int64_t samples = 0;
};

// Requires text and motion of equal shape with at least kTopK rows.
BatchMatch match_batch(const Embeddings& text, const Embeddings& motion);

struct MatchingResult {
  std::array<double, kTopK> r_precision{};       // top_k_hits / samples
  double matching_score = 0.0;                   // MM-Dist: distance_sum / samples
  std::array<std::int64_t, kTopK> top_k_hits{};
  double distance_sum = 0.0;
  std::int64_t samples = 0;   // samples used: whole batches only
  std::int64_t dropped = 0;   // trailing rows that did not fill a batch
};

// Consecutive batches of `batch_size` rows (the evaluation loader's order), the trailing partial
// batch dropped as the official loader's drop_last does. Requires at least one full batch.
MatchingResult matching_metrics(const Embeddings& text, const Embeddings& motion,
                                int batch_size = kBatchSize);

// ---- FID ------------------------------------------------------------------------------------------

// Mean and covariance (np.mean axis 0, np.cov rowvar=False: divided by N − 1).
struct Gaussian {
  std::vector<double> mean;  // cols
  std::vector<double> cov;   // cols × cols, row-major
  std::int64_t dim = 0;
  std::int64_t samples = 0;
};

// Requires at least 2 samples.
Gaussian activation_statistics(const Embeddings& e);

struct FidResult {
  double fid = 0.0;
  double mean_term = 0.0;   // ‖μ1 − μ2‖²
  double trace_term = 0.0;  // Tr Σ1 + Tr Σ2 − 2 Tr sqrtm(Σ1Σ2)
  bool regularized = false; // Σ1 or Σ2 was singular: kFidEpsilon·I was added to both
};

// d² = ‖μ1 − μ2‖² + Tr(Σ1 + Σ2 − 2·sqrtm(Σ1Σ2)), with Tr sqrtm(Σ1Σ2) = Σ sqrt(eig(Σ1^½ Σ2 Σ1^½))
// from symmetric eigendecompositions (eigenvalues below 0 from round-off clamped to 0). Where
// scipy's sqrtm fails the official code retries with 1e-6·I added to both covariances; here the
// same retry is made when Σ1Σ2 is singular, i.e. Σ1 or Σ2 is singular to working precision
// (smallest eigenvalue ≤ 10·dim·ε·largest, e.g. from fewer samples than dimensions), and
// FidResult::regularized says so.
FidResult frechet_distance(const Gaussian& a, const Gaussian& b);

// frechet_distance(activation_statistics(a), activation_statistics(b)); the official order is
// (ground truth, evaluated set).
FidResult fid(const Embeddings& a, const Embeddings& b);

// ---- Diversity and MultiModality ----------------------------------------------------------------

// Mean ‖a_i − b_i‖ over `times` pairs: two independent draws of `times` row indices, each without
// replacement, from a generator seeded with `seed`. Requires rows > times (official assertion).
double diversity(const Embeddings& e, int times = kDiversityTimes, std::uint64_t seed = 0);

// `per_text[t]` holds the embeddings of text t's repeated generations (all of one shape,
// repeats × dim). As calculate_multimodality: two draws of `times` repeat indices without
// replacement, shared by all texts (utils/metrics.py draws once for the whole (texts, repeats, dim)
// array, not once per text), and the mean distance over texts × pairs. Requires repeats > times
// (official assertion).
double multimodality(const std::vector<Embeddings>& per_text, int times = kMultimodalityTimes,
                     std::uint64_t seed = 0);

// ---- Replications ---------------------------------------------------------------------------------

struct MeanInterval {
  double mean = 0.0;
  double interval = 0.0;  // 1.96·std/√n, std the population std (np.std)
};

// Requires at least one value, all finite.
MeanInterval mean_interval(const std::vector<double>& values);

}  // namespace t2m::metrics
