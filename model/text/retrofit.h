// Retrofitting word vectors to a lexicon (Faruqui et al., NAACL 2015), with anchors: the vectors of
// the words the networks were trained on stay exactly as they are, and every other word is moved
// towards the words the lexicon relates it to (q_i = (alpha * q^_i + sum_j q_j / deg_i) / (alpha + 1),
// iterated). So a word the training captions never use ("stroll") ends near the caption words it
// means ("walk") instead of where its letters put it ("strong"). Plain input struct, validate(), run(),
// as the skeleton jobs.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "model/text/word_vectors.h"
#include "model/text/wordnet_relations.h"

namespace t2m::text {

struct RetrofitJob {
  WordVectors* vectors = nullptr;         // in and out
  std::vector<std::vector<std::size_t>> neighbours;  // per row: related rows (symmetric is best)
  std::vector<bool> anchored;             // per row: true = left unchanged
  int iterations = 10;                    // Faruqui et al.: converges in about 10
  float alpha = 1.0f;                     // weight of the word's own vector against its neighbours'
  // Per-row alphas instead (empty: `alpha` for every row). 0 suits a word the corpus never had: its
  // vector comes from its letters alone, so it becomes the mean of its neighbours.
  std::vector<float> alphas;

  // Throws t2m::Error (field named) for: no vectors, sizes that do not match the rows, a neighbour
  // index out of range or pointing at the row itself, iterations < 1, alpha <= 0 or not finite, alphas of
  // the wrong size or with a value < 0 or not finite.
  void validate() const;
  // Jacobi iterations (every row from the previous iteration's rows: independent of row order).
  // Returns how many rows moved (not anchored and with at least one neighbour).
  std::size_t run() const;
};

// Neighbour lists over the rows of `vectors` from WordNet: row i is related to row j when WordNet
// relates their words in either direction (made symmetric). Words WordNet does not know get none.
std::vector<std::vector<std::size_t>> wordnet_neighbours(const WordVectors& vectors, const WordNetRelations& relations);

}  // namespace t2m::text
