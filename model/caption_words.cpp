#include "model/caption_words.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <utility>

#include <nlohmann/json.hpp>

#include "model/bundle.h"
#include "skeleton/atomic_file.h"
#include "skeleton/error.h"

namespace t2m::bundle {
namespace {

using json = nlohmann::json;

std::string word_of(const std::string& token) { return token.substr(0, token.find('/')); }

}  // namespace

std::string caption_words_to_json(const CaptionWords& words) {
  json j;
  j["format"] = kCaptionWordsFormat;
  j["version"] = 1;
  j["split"] = words.split;
  j["captions"] = words.captions;
  j["words"] = json::object();
  for (const auto& [w, n] : words.counts) j["words"][w] = n;
  return j.dump(1) + "\n";
}

CaptionWords caption_words_from_json(const std::string& text, const std::string& source,
                                     std::vector<std::string>& errors) {
  CaptionWords out;
  auto problem = [&](const std::string& field, const std::string& what) {
    errors.push_back(source + ": " + field + ": " + what);
  };
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    problem("", std::string("not valid JSON (") + e.what() + ")");
    return out;
  }
  if (!j.is_object()) {
    problem("", "must be a JSON object");
    return out;
  }
  if (!j.contains("format") || j["format"] != kCaptionWordsFormat)
    problem("format", std::string("must be \"") + kCaptionWordsFormat + "\"");
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != 1)
    problem("version", "must be 1");
  if (j.contains("split")) {
    if (j["split"].is_string())
      out.split = j["split"].get<std::string>();
    else
      problem("split", "must be a string");
  }
  if (!j.contains("captions") || !j["captions"].is_number_integer() || j["captions"].get<std::int64_t>() < 0)
    problem("captions", "must be a non-negative integer");
  else
    out.captions = j["captions"].get<std::int64_t>();
  if (!j.contains("words") || !j["words"].is_object()) {
    problem("words", "must be an object {word: count}");
    return out;
  }
  for (auto it = j["words"].begin(); it != j["words"].end(); ++it) {
    if (it.key().empty() || it.key().find_first_of(" \t\n/#") != std::string::npos) {
      problem("words." + it.key(), "a word must be non-empty, without spaces, '/' or '#'");
      continue;
    }
    if (!it->is_number_integer() || it->get<std::int64_t>() < 1) {
      problem("words." + it.key(), "count must be a positive integer");
      continue;
    }
    out.counts[it.key()] = it->get<std::int64_t>();
  }
  return out;
}

std::vector<WordCoverage> untrained_words(const std::vector<std::string>& tokens, const CaptionWords& words,
                                          const Vocabulary& vocabulary, int k) {
  std::vector<WordCoverage> out;
  const int dim = vocabulary.dim;
  const std::size_t n = vocabulary.words.size();
  const bool have_vectors = dim > 0 && vocabulary.vectors.size() == n * static_cast<std::size_t>(dim);
  auto row = [&](std::size_t i) { return vocabulary.vectors.data() + i * static_cast<std::size_t>(dim); };
  auto norm = [&](const float* v) {
    double s = 0.0;
    for (int d = 0; d < dim; ++d) s += double(v[d]) * v[d];
    return std::sqrt(s);
  };
  for (const std::string& t : tokens) {
    const std::string w = word_of(t);
    if (w.empty() || words.count(w) > 0) continue;
    if (std::any_of(out.begin(), out.end(), [&](const WordCoverage& c) { return c.word == w; })) continue;
    WordCoverage c;
    c.word = w;
    const auto at = std::find(vocabulary.words.begin(), vocabulary.words.end(), w);
    if (have_vectors && at != vocabulary.words.end() && k > 0) {
      const float* q = row(static_cast<std::size_t>(at - vocabulary.words.begin()));
      const double qn = norm(q);
      std::vector<std::pair<double, std::size_t>> scored;
      for (std::size_t i = 0; i < n; ++i) {
        const std::string& cand = vocabulary.words[i];
        if (cand == w || words.count(cand) == 0) continue;
        const float* v = row(i);
        const double vn = norm(v);
        if (qn <= 0.0 || vn <= 0.0) continue;
        double dot = 0.0;
        for (int d = 0; d < dim; ++d) dot += double(q[d]) * v[d];
        scored.emplace_back(dot / (qn * vn), i);
      }
      const std::size_t top = std::min<std::size_t>(static_cast<std::size_t>(k), scored.size());
      std::partial_sort(scored.begin(), scored.begin() + static_cast<std::ptrdiff_t>(top), scored.end(),
                        [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
      for (std::size_t i = 0; i < top; ++i) c.nearest.push_back(vocabulary.words[scored[i].second]);
    }
    out.push_back(std::move(c));
  }
  return out;
}

void add_caption_words(const std::filesystem::path& dir, const CaptionWords& words) {
  namespace fs = std::filesystem;
  const fs::path json_path = dir / kJsonFile;
  std::ifstream in(json_path, std::ios::binary);
  if (!in) fail(json_path.string(), "", "missing or unreadable (not a bundle folder?)");
  std::stringstream ss;
  ss << in.rdbuf();
  std::vector<std::string> errors;
  BundleInfo info = info_from_json(ss.str(), json_path.string(), errors);
  if (!errors.empty()) fail(json_path.string(), "", "cannot be read: " + errors.front());
  const fs::path file = dir / kCaptionWordsFile;
  write_file_atomic(file, caption_words_to_json(words));
  info.manifest.erase(std::remove_if(info.manifest.begin(), info.manifest.end(),
                                     [](const FileEntry& f) { return f.name == kCaptionWordsFile; }),
                      info.manifest.end());
  info.manifest.push_back({kCaptionWordsFile, sha256_file(file), static_cast<std::uint64_t>(fs::file_size(file))});
  write_file_atomic(json_path, info_to_json(info));
}

std::string describe_untrained(const std::vector<WordCoverage>& words) {
  std::string s;
  for (const WordCoverage& c : words) {
    if (!s.empty()) s += "; ";
    s += c.word;
    if (!c.nearest.empty()) {
      s += " (nearest trained: ";
      for (std::size_t i = 0; i < c.nearest.size(); ++i) s += (i ? ", " : "") + c.nearest[i];
      s += ")";
    }
  }
  return s;
}

}  // namespace t2m::bundle
