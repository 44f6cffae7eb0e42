#include "model/text/retrofit.h"

#include <algorithm>
#include <cmath>

#include "skeleton/error.h"

namespace t2m::text {

void RetrofitJob::validate() const {
  if (vectors == nullptr || vectors->size() == 0 || vectors->dim == 0) fail("", "vectors", "no word vectors");
  const std::size_t n = vectors->size();
  if (vectors->data.size() != n * vectors->dim) fail("", "vectors", "data size is not rows x dim");
  if (neighbours.size() != n) fail("", "neighbours", "one list per row needed");
  if (anchored.size() != n) fail("", "anchored", "one flag per row needed");
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j : neighbours[i]) {
      if (j >= n) fail("", "neighbours", "row " + std::to_string(i) + " names row " + std::to_string(j) + " of " + std::to_string(n));
      if (j == i) fail("", "neighbours", "row " + std::to_string(i) + " names itself");
    }
  if (iterations < 1) fail("", "iterations", "must be >= 1");
  if (!(alpha > 0.0f) || !std::isfinite(alpha)) fail("", "alpha", "must be a finite number > 0");
  if (!alphas.empty() && alphas.size() != n) fail("", "alphas", "one per row, or none");
  for (float a : alphas)
    if (!(a >= 0.0f) || !std::isfinite(a)) fail("", "alphas", "must be finite numbers >= 0");
}

std::size_t RetrofitJob::run() const {
  validate();
  const std::size_t n = vectors->size(), dim = vectors->dim;
  const std::vector<float> original = vectors->data;
  std::vector<float> current = original, next = original;
  std::size_t moved = 0;
  for (std::size_t i = 0; i < n; ++i) moved += !anchored[i] && !neighbours[i].empty();
  for (int it = 0; it < iterations; ++it) {
    for (std::size_t i = 0; i < n; ++i) {
      if (anchored[i] || neighbours[i].empty()) continue;
      // (alpha q^_i + sum_j beta q_j) / (alpha + sum_j beta) with beta = 1 / deg_i.
      const float beta = 1.0f / static_cast<float>(neighbours[i].size());
      const float a = alphas.empty() ? alpha : alphas[i];
      float* out = &next[i * dim];
      for (std::size_t d = 0; d < dim; ++d) out[d] = a * original[i * dim + d];
      for (std::size_t j : neighbours[i])
        for (std::size_t d = 0; d < dim; ++d) out[d] += beta * current[j * dim + d];
      for (std::size_t d = 0; d < dim; ++d) out[d] /= a + 1.0f;
    }
    // Rows not updated are the same in both buffers (never written), so a swap is enough.
    current.swap(next);
  }
  vectors->data = std::move(current);
  return moved;
}

std::vector<std::vector<std::size_t>> wordnet_neighbours(const WordVectors& vectors, const WordNetRelations& relations) {
  std::vector<std::vector<std::size_t>> out(vectors.size());
  for (std::size_t i = 0; i < vectors.size(); ++i)
    for (const auto& w : relations.related(vectors.words[i])) {
      const auto it = vectors.index.find(w);
      if (it == vectors.index.end() || it->second == i) continue;
      out[i].push_back(it->second);
      out[it->second].push_back(i);
    }
  for (auto& list : out) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  return out;
}

}  // namespace t2m::text
