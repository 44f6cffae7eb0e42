#include "model/metrics.h"

#include <cfloat>
#include <cmath>
#include <string>

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include "skeleton/error.h"

namespace t2m::metrics {
namespace {

const auto kF64 = torch::TensorOptions().dtype(torch::kFloat64);

[[noreturn]] void bad(const std::string& field, const std::string& problem) { fail("", field, problem); }

std::string shape_of(const Embeddings& e) { return std::to_string(e.rows) + "x" + std::to_string(e.cols); }

// A read-only view of the caller's values (no copy; nothing below writes in place).
torch::Tensor view(const Embeddings& e) {
  return torch::from_blob(const_cast<double*>(e.data.data()), {e.rows, e.cols}, kF64);
}

torch::Tensor view(const std::vector<double>& v, std::int64_t rows, std::int64_t cols) {
  return torch::from_blob(const_cast<double*>(v.data()), {rows, cols}, kF64);
}

void require_finite(const std::vector<double>& values, std::int64_t cols, const std::string& field) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      bad(field, "value at row " + std::to_string(static_cast<std::int64_t>(i) / cols) + ", column " +
                     std::to_string(static_cast<std::int64_t>(i) % cols) + " is " +
                     (std::isnan(values[i]) ? "NaN" : "infinite"));
    }
  }
}

void require_same_shape(const Embeddings& a, const char* a_name, const Embeddings& b, const char* b_name) {
  if (a.rows != b.rows || a.cols != b.cols) {
    bad(std::string(a_name) + " / " + b_name,
        "shapes differ: " + shape_of(a) + " vs " + shape_of(b) + " (one row per pair)");
  }
}

// Euclidean distances of every batch, (batches, n, D) × (batches, n, D) → (batches, n, n), as the
// official euclidean_distance_matrix: sqrt(−2·t·mᵀ + |t|² + |m|²). Round-off can make a near-zero
// square slightly negative (NaN in numpy); it is clamped to 0.
torch::Tensor distance_matrices(const torch::Tensor& text, const torch::Tensor& motion) {
  const auto squared = -2.0 * text.bmm(motion.transpose(1, 2)) + text.square().sum(2, /*keepdim=*/true) +
                       motion.square().sum(2).unsqueeze(1);
  return squared.clamp_min(0.0).sqrt();
}

// All batches at once (one call per evaluation, not one per batch of 32).
BatchMatch match_tensors(const torch::Tensor& text, const torch::Tensor& motion) {
  const std::int64_t n = text.size(1);
  const auto dist = distance_matrices(text, motion);
  const auto own = dist.diagonal(0, 1, 2).unsqueeze(2);  // (batches, n, 1)
  // The position of text i's own motion in a stable ascending sort of row i: the motions strictly
  // closer, plus the equally close ones with a smaller index.
  const auto earlier = torch::ones({n, n}, torch::kBool).tril(-1);
  const auto rank = dist.lt(own).sum(2) + dist.eq(own).logical_and(earlier).sum(2);
  BatchMatch out;
  for (int k = 0; k < kTopK; ++k) out.top_k_hits[k] = rank.lt(k + 1).sum().item<std::int64_t>();
  out.distance_sum = own.sum().item<double>();
  out.samples = text.size(0) * n;
  return out;
}

void validate_pairs(const Embeddings& text, const Embeddings& motion) {
  validate_embeddings(text, "text embeddings");
  validate_embeddings(motion, "motion embeddings");
  require_same_shape(text, "text embeddings", motion, "motion embeddings");
}

void validate_gaussian(const Gaussian& g, const char* name) {
  const std::string field(name);
  if (g.dim <= 0) bad(field, "dimension must be positive, got " + std::to_string(g.dim));
  if (static_cast<std::int64_t>(g.mean.size()) != g.dim)
    bad(field + " mean", "has " + std::to_string(g.mean.size()) + " values, expected " + std::to_string(g.dim));
  if (static_cast<std::int64_t>(g.cov.size()) != g.dim * g.dim)
    bad(field + " covariance",
        "has " + std::to_string(g.cov.size()) + " values, expected " + std::to_string(g.dim * g.dim));
  require_finite(g.mean, g.dim, field + " mean");
  require_finite(g.cov, g.dim, field + " covariance");
}

Gaussian statistics_of(const Embeddings& e, const char* name) {
  validate_embeddings(e, name);
  if (e.rows < 2) bad(name, "a covariance needs at least 2 samples, got " + std::to_string(e.rows));
  torch::NoGradGuard no_grad;
  const auto x = view(e);
  const auto mean = x.mean(0);
  const auto centred = x - mean;
  const auto cov = (centred.t().mm(centred) / static_cast<double>(e.rows - 1)).contiguous();
  Gaussian g;
  g.dim = e.cols;
  g.samples = e.rows;
  g.mean.assign(mean.data_ptr<double>(), mean.data_ptr<double>() + e.cols);
  g.cov.assign(cov.data_ptr<double>(), cov.data_ptr<double>() + e.cols * e.cols);
  return g;
}

struct TraceSqrt {
  double value = 0.0;
  bool singular = false;
};

// Numerically rank-deficient: the smallest eigenvalue is within round-off of the largest (an
// exactly singular covariance, e.g. from fewer samples than dimensions, gives ±1e-16·λmax here).
bool singular(const torch::Tensor& eigenvalues) {
  const double largest = eigenvalues.max().item<double>();
  const double tolerance = 10.0 * static_cast<double>(eigenvalues.size(0)) * DBL_EPSILON * std::abs(largest);
  return !(eigenvalues.min().item<double>() > tolerance);
}

// Tr sqrtm(Σ1Σ2) = Σ sqrt(λ), λ the eigenvalues of the symmetric Σ1^½ Σ2 Σ1^½ (similar to Σ1Σ2).
// Σ1Σ2 is singular exactly when Σ1 or Σ2 is; each is judged by its own spectrum, not by the
// product's (whose condition number is the product of theirs).
TraceSqrt trace_sqrt_product(const torch::Tensor& sigma1, const torch::Tensor& sigma2) {
  const auto [w1, v1] = torch::linalg_eigh(sigma1);
  const auto sqrt1 = (v1 * w1.clamp_min(0.0).sqrt().unsqueeze(0)).mm(v1.t());
  auto product = sqrt1.mm(sigma2).mm(sqrt1);
  product = 0.5 * (product + product.t());  // exact symmetry against round-off
  const auto lambda = torch::linalg_eigvalsh(product);
  TraceSqrt out;
  out.value = lambda.clamp_min(0.0).sqrt().sum().item<double>();
  out.singular = !std::isfinite(out.value) || singular(w1) || singular(torch::linalg_eigvalsh(sigma2));
  return out;
}

}  // namespace

void validate_embeddings(const Embeddings& e, const char* name) {
  const std::string field(name);
  if (e.rows <= 0 || e.cols <= 0) bad(field, "is empty (" + shape_of(e) + ")");
  if (static_cast<std::int64_t>(e.data.size()) != e.rows * e.cols) {
    bad(field, "has " + std::to_string(e.data.size()) + " values, expected " + shape_of(e) + " = " +
                   std::to_string(e.rows * e.cols));
  }
  require_finite(e.data, e.cols, field);
}

BatchMatch match_batch(const Embeddings& text, const Embeddings& motion) {
  validate_pairs(text, motion);
  if (text.rows < kTopK) {
    bad("text embeddings", "a batch needs at least " + std::to_string(kTopK) + " pairs for top-" +
                               std::to_string(kTopK) + ", got " + std::to_string(text.rows));
  }
  torch::NoGradGuard no_grad;
  return match_tensors(view(text).unsqueeze(0), view(motion).unsqueeze(0));
}

MatchingResult matching_metrics(const Embeddings& text, const Embeddings& motion, int batch_size) {
  validate_pairs(text, motion);
  if (batch_size < kTopK) {
    bad("batch size", "must be at least " + std::to_string(kTopK) + ", got " + std::to_string(batch_size));
  }
  if (text.rows < batch_size) {
    bad("text embeddings", "R-precision needs at least one batch of " + std::to_string(batch_size) +
                               " pairs, got " + std::to_string(text.rows));
  }
  torch::NoGradGuard no_grad;
  const std::int64_t batches = text.rows / batch_size;
  const auto shape = std::vector<std::int64_t>{batches, batch_size, text.cols};
  const BatchMatch all = match_tensors(view(text).narrow(0, 0, batches * batch_size).view(shape),
                                       view(motion).narrow(0, 0, batches * batch_size).view(shape));
  MatchingResult out;
  out.top_k_hits = all.top_k_hits;
  out.distance_sum = all.distance_sum;
  out.samples = all.samples;
  out.dropped = text.rows - out.samples;
  for (int k = 0; k < kTopK; ++k) out.r_precision[k] = static_cast<double>(out.top_k_hits[k]) / out.samples;
  out.matching_score = out.distance_sum / out.samples;
  return out;
}

Gaussian activation_statistics(const Embeddings& e) { return statistics_of(e, "embeddings"); }


FidResult frechet_distance(const Gaussian& a, const Gaussian& b) {
  validate_gaussian(a, "first distribution");
  validate_gaussian(b, "second distribution");
  if (a.dim != b.dim) {
    bad("first / second distribution",
        "dimensions differ: " + std::to_string(a.dim) + " vs " + std::to_string(b.dim));
  }
  torch::NoGradGuard no_grad;
  const auto mu1 = view(a.mean, 1, a.dim);
  const auto mu2 = view(b.mean, 1, b.dim);
  const auto sigma1 = view(a.cov, a.dim, a.dim);
  const auto sigma2 = view(b.cov, b.dim, b.dim);

  FidResult out;
  out.mean_term = (mu1 - mu2).square().sum().item<double>();
  TraceSqrt covmean = trace_sqrt_product(sigma1, sigma2);
  if (covmean.singular) {
    const auto offset = kFidEpsilon * torch::eye(a.dim, kF64);
    covmean = trace_sqrt_product(sigma1 + offset, sigma2 + offset);
    out.regularized = true;
    if (!std::isfinite(covmean.value)) {
      bad("covariance", "the square root of the covariance product is not finite even with " +
                            std::to_string(kFidEpsilon) + " added to the diagonal");
    }
  }
  // As the official code: the traces of the covariances as given, even when the square root was
  // taken of the offset ones.
  out.trace_term = sigma1.trace().item<double>() + sigma2.trace().item<double>() - 2.0 * covmean.value;
  out.fid = out.mean_term + out.trace_term;
  return out;
}

FidResult fid(const Embeddings& a, const Embeddings& b) {
  validate_embeddings(a, "first embeddings");
  validate_embeddings(b, "second embeddings");
  if (a.cols != b.cols) {
    bad("first / second embeddings",
        "dimensions differ: " + std::to_string(a.cols) + " vs " + std::to_string(b.cols));
  }
  return frechet_distance(statistics_of(a, "first embeddings"), statistics_of(b, "second embeddings"));
}

double diversity(const Embeddings& e, int times, std::uint64_t seed) {
  validate_embeddings(e, "embeddings");
  if (times < 1) bad("diversity times", "must be positive, got " + std::to_string(times));
  if (e.rows <= times) {
    bad("embeddings", "Diversity over " + std::to_string(times) + " pairs needs more than " +
                          std::to_string(times) + " samples, got " + std::to_string(e.rows));
  }
  torch::NoGradGuard no_grad;
  auto generator = at::make_generator<at::CPUGeneratorImpl>(seed);
  const auto first = torch::randperm(e.rows, generator).narrow(0, 0, times);
  const auto second = torch::randperm(e.rows, generator).narrow(0, 0, times);
  const auto x = view(e);
  const auto diff = x.index_select(0, first) - x.index_select(0, second);
  return torch::linalg_vector_norm(diff, 2, {1}).mean().item<double>();
}

double multimodality(const std::vector<Embeddings>& per_text, int times, std::uint64_t seed) {
  if (per_text.empty()) bad("multimodality embeddings", "no texts given");
  if (times < 1) bad("multimodality times", "must be positive, got " + std::to_string(times));
  const Embeddings& first_text = per_text.front();
  for (std::size_t t = 0; t < per_text.size(); ++t) {
    const std::string name = "multimodality embeddings of text " + std::to_string(t);
    validate_embeddings(per_text[t], name.c_str());
    if (per_text[t].rows != first_text.rows || per_text[t].cols != first_text.cols) {
      bad(name, "shape " + shape_of(per_text[t]) + " differs from text 0's " + shape_of(first_text));
    }
  }
  if (first_text.rows <= times) {
    bad("multimodality embeddings", std::to_string(times) + " pairs need more than " + std::to_string(times) +
                                        " repeats per text, got " + std::to_string(first_text.rows));
  }
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> views;
  views.reserve(per_text.size());
  for (const auto& e : per_text) views.push_back(view(e));
  const auto all = torch::stack(views);  // (texts, repeats, dim)
  auto generator = at::make_generator<at::CPUGeneratorImpl>(seed);
  const auto first = torch::randperm(first_text.rows, generator).narrow(0, 0, times);
  const auto second = torch::randperm(first_text.rows, generator).narrow(0, 0, times);
  const auto diff = all.index_select(1, first) - all.index_select(1, second);
  return torch::linalg_vector_norm(diff, 2, {2}).mean().item<double>();
}

MeanInterval mean_interval(const std::vector<double>& values) {
  if (values.empty()) bad("replication values", "no values to summarize");
  require_finite(values, 1, "replication values");
  const double n = static_cast<double>(values.size());
  double sum = 0.0;
  for (double v : values) sum += v;
  MeanInterval out;
  out.mean = sum / n;
  double squares = 0.0;
  for (double v : values) squares += (v - out.mean) * (v - out.mean);
  const double population_std = std::sqrt(squares / n);
  out.interval = kConfidenceZ * population_std / std::sqrt(n);
  return out;
}

}  // namespace t2m::metrics
