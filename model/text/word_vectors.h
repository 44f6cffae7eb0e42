// Word vectors: a vocabulary and one dense float row per word.
// Two sources: the GloVe text format (`word v1 ... vD` per line; a fastText .vec header line
// "<count> <dim>" is accepted and checked) and the official T2M vocabulary (our_vab_words as a
// word list, one word per line, index = line number, with the matrix as a (N, D) .npy file).
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace t2m::text {

struct WordVectors {
  std::vector<std::string> words;                     // row order
  std::unordered_map<std::string, std::size_t> index;  // word -> row
  std::size_t dim = 0;
  std::vector<float> data;                            // words.size() x dim, row major

  std::size_t size() const { return words.size(); }
  bool contains(std::string_view word) const { return index.count(std::string(word)) > 0; }
  // The row of `word`, or nullptr when it is not in the vocabulary.
  const float* find(std::string_view word) const;
  // Appends a row; throws t2m::Error for a duplicate word or a row of the wrong size.
  void add(std::string word, const float* values, std::size_t count);
};

// Errors (t2m::Error) name the file and line: unreadable file, empty file, a line whose number of
// values differs from the first line's, a value that is not a finite number, a duplicate word.
WordVectors read_glove_text(const std::filesystem::path& path);

// words.txt (one word per line, line i = row i) + a float32/float64 (N, D) .npy matrix.
WordVectors read_vocab_npy(const std::filesystem::path& words_path,
                           const std::filesystem::path& matrix_path);

// GloVe text format with 6 significant digits, written atomically.
void write_glove_text(const std::filesystem::path& path, const WordVectors& vectors);

}  // namespace t2m::text
