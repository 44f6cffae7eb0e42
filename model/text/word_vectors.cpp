#include "model/text/word_vectors.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "skeleton/atomic_file.h"
#include "skeleton/error.h"
#include "skeleton/npy.h"

namespace t2m::text {
namespace {

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t b = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > b) out.push_back(line.substr(b, i - b));
  }
  return out;
}

bool parse_count(std::string_view s, std::size_t& out) {
  if (s.empty() || s.size() > 12) return false;
  out = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    out = out * 10 + static_cast<std::size_t>(c - '0');
  }
  return true;
}

}  // namespace

const float* WordVectors::find(std::string_view word) const {
  const auto it = index.find(std::string(word));
  return it == index.end() ? nullptr : data.data() + it->second * dim;
}

void WordVectors::add(std::string word, const float* values, std::size_t count) {
  if (words.empty() && dim == 0) dim = count;
  if (count != dim)
    fail("", "word '" + word + "'", "has " + std::to_string(count) + " values, expected " + std::to_string(dim));
  if (!index.emplace(word, words.size()).second) fail("", "word '" + word + "'", "appears twice");
  words.push_back(std::move(word));
  data.insert(data.end(), values, values + count);
}

WordVectors read_glove_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path.string(), "", "cannot open the word-vector file");
  WordVectors out;
  std::string line;
  std::size_t line_no = 0, header_count = 0;
  bool header = false;
  std::vector<float> row;
  while (std::getline(in, line)) {
    ++line_no;
    const auto fields = split_fields(line);
    if (fields.empty()) continue;
    std::size_t a = 0, b = 0;
    if (line_no == 1 && fields.size() == 2 && parse_count(fields[0], a) && parse_count(fields[1], b)) {
      header = true;  // fastText .vec: "<count> <dim>"
      header_count = a;
      out.dim = b;
      if (b == 0) fail(path.string(), "line 1", "header gives dimension 0");
      continue;
    }
    const std::string where = "line " + std::to_string(line_no);
    if (fields.size() < 2) fail(path.string(), where, "expected '<word> <value> ...', got '" + line + "'");
    const std::size_t count = fields.size() - 1;
    if (out.dim == 0) out.dim = count;
    if (count != out.dim)
      fail(path.string(), where, "word '" + std::string(fields[0]) + "' has " + std::to_string(count) +
                                     " values, expected " + std::to_string(out.dim));
    row.resize(count);
    for (std::size_t k = 0; k < count; ++k) {
      const std::string v(fields[k + 1]);
      char* end = nullptr;
      errno = 0;
      const float f = std::strtof(v.c_str(), &end);
      if (end != v.c_str() + v.size() || !std::isfinite(f) || errno == ERANGE)
        fail(path.string(), where, "value " + std::to_string(k + 1) + " ('" + v + "') is not a finite number");
      row[k] = f;
    }
    const std::string word(fields[0]);
    if (out.contains(word)) fail(path.string(), where, "word '" + word + "' appears twice");
    out.add(word, row.data(), count);
  }
  if (in.bad()) fail(path.string(), "", "read error");
  if (out.words.empty()) fail(path.string(), "", "no word vectors in the file");
  if (header && header_count != out.words.size())
    fail(path.string(), "line 1", "header announces " + std::to_string(header_count) + " words, the file has " +
                                      std::to_string(out.words.size()));
  return out;
}

WordVectors read_vocab_npy(const std::filesystem::path& words_path, const std::filesystem::path& matrix_path) {
  std::ifstream in(words_path, std::ios::binary);
  if (!in) fail(words_path.string(), "", "cannot open the vocabulary file");
  std::vector<std::string> words;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto fields = split_fields(line);
    if (fields.size() != 1)
      fail(words_path.string(), "line " + std::to_string(words.size() + 1),
           "expected exactly one word, got '" + line + "'");
    words.emplace_back(fields[0]);
  }
  if (words.empty()) fail(words_path.string(), "", "empty vocabulary");
  const NpyArray m = read_npy(matrix_path);
  if (m.ndim() != 2 || m.shape[1] == 0)
    fail(matrix_path.string(), "shape", "expected a (words, dim) matrix");
  if (m.shape[0] != words.size())
    fail(matrix_path.string(), "shape", "has " + std::to_string(m.shape[0]) + " rows but " +
                                            words_path.string() + " has " + std::to_string(words.size()) + " words");
  const std::vector<float> values = m.as_float();
  WordVectors out;
  out.dim = m.shape[1];
  for (std::size_t i = 0; i < words.size(); ++i) {
    for (std::size_t k = 0; k < out.dim; ++k)
      if (!std::isfinite(values[i * out.dim + k]))
        fail(matrix_path.string(), "row " + std::to_string(i) + " ('" + words[i] + "')", "not finite");
    if (out.contains(words[i]))
      fail(words_path.string(), "line " + std::to_string(i + 1), "word '" + words[i] + "' appears twice");
    out.add(words[i], values.data() + i * out.dim, out.dim);
  }
  return out;
}

void write_glove_text(const std::filesystem::path& path, const WordVectors& vectors) {
  AtomicFile file(path);
  std::string line;
  char buf[32];
  for (std::size_t i = 0; i < vectors.size(); ++i) {
    line = vectors.words[i];
    for (std::size_t k = 0; k < vectors.dim; ++k) {
      std::snprintf(buf, sizeof buf, " %.6g", static_cast<double>(vectors.data[i * vectors.dim + k]));
      line += buf;
    }
    line += '\n';
    file.write(line);
  }
  file.commit();
}

}  // namespace t2m::text
