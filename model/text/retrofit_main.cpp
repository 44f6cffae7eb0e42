// t2m_retrofit: word vectors retrofitted to WordNet, the training captions' words anchored
// (model/text/retrofit.h). Used by tools/train_word_vectors.sh.
//   t2m_retrofit IN.txt ANCHORS.txt OUT.txt [--corpus WORDS.txt] [--wordnet DIR] [--senses N]
//                [--iterations N] [--show WORD]...
//   IN.txt       GloVe text vectors; ANCHORS.txt  one word per line: rows left exactly as they are
//   --corpus     the words of the corpus the vectors were trained on: the others (vectors from
//                their letters only) take alpha 0, the mean of their WordNet neighbours
//   --show WORD  print WORD's nearest anchored words before and after (cosine)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <string>
#include <unordered_set>
#include <vector>

#include "model/text/retrofit.h"
#include "skeleton/error.h"

namespace {

int positive_int(const std::string& option, const std::string& value) {
  std::size_t used = 0;
  int v = 0;
  try {
    v = std::stoi(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != value.size() || v < 1) t2m::fail("", option, "'" + value + "': give a whole number >= 1");
  return v;
}

std::string nearest(const t2m::text::WordVectors& v, const std::string& word, const std::vector<bool>& anchored) {
  const float* q = v.find(word);
  if (q == nullptr) return "(not in the vectors)";
  const auto norm = [&](const float* p) {
    double s = 0;
    for (std::size_t d = 0; d < v.dim; ++d) s += double(p[d]) * p[d];
    return std::sqrt(s);
  };
  std::vector<std::pair<double, std::string>> best;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!anchored[i] || v.words[i] == word) continue;
    const float* p = &v.data[i * v.dim];
    double dot = 0;
    for (std::size_t d = 0; d < v.dim; ++d) dot += double(p[d]) * q[d];
    best.emplace_back(dot / (norm(p) * norm(q) + 1e-12), v.words[i]);
  }
  std::partial_sort(best.begin(), best.begin() + std::min<std::size_t>(5, best.size()), best.end(),
                    [](const auto& a, const auto& b) { return a.first > b.first; });
  std::string out;
  for (std::size_t k = 0; k < std::min<std::size_t>(5, best.size()); ++k) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s %.2f", best[k].second.c_str(), best[k].first);
    out += (k ? ", " : "") + std::string(buf);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::vector<std::string> positional, show;
    t2m::text::WordNetRelationsConfig wn;
    int iterations = 10;
    std::string corpus;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if ((a == "--wordnet" || a == "--senses" || a == "--iterations" || a == "--show" || a == "--corpus") && i + 1 == argc)
        t2m::fail("", a, "needs a value");
      if (a == "--wordnet") wn.wordnet.dir = argv[++i];
      else if (a == "--senses") wn.max_senses = positive_int(a, argv[++i]);
      else if (a == "--iterations") iterations = positive_int(a, argv[++i]);
      else if (a == "--show") show.emplace_back(argv[++i]);
      else if (a == "--corpus") corpus = argv[++i];
      else if (!a.empty() && a[0] == '-') t2m::fail("", a, "unknown option");
      else positional.push_back(a);
    }
    if (positional.size() != 3) {
      std::fprintf(stderr, "usage: t2m_retrofit IN.txt ANCHORS.txt OUT.txt [--wordnet DIR] [--senses N] "
                           "[--iterations N] [--show WORD]...\n");
      return 2;
    }
    t2m::text::WordVectors v = t2m::text::read_glove_text(positional[0]);
    std::ifstream in(positional[1]);
    if (!in) t2m::fail(positional[1], "", "cannot open the anchor word list");
    std::unordered_set<std::string> anchor_words;
    for (std::string w; std::getline(in, w);)
      if (!w.empty()) anchor_words.insert(w);
    t2m::text::RetrofitJob job;
    job.vectors = &v;
    job.iterations = iterations;
    job.anchored.resize(v.size());
    std::size_t anchors = 0;
    for (std::size_t i = 0; i < v.size(); ++i) anchors += job.anchored[i] = anchor_words.count(v.words[i]) != 0;
    std::size_t unseen = 0;
    if (!corpus.empty()) {
      std::ifstream cin_(corpus);
      if (!cin_) t2m::fail(corpus, "", "cannot open the corpus word list");
      std::unordered_set<std::string> seen;
      for (std::string w; std::getline(cin_, w);)
        if (!w.empty()) seen.insert(w);
      job.alphas.assign(v.size(), job.alpha);
      for (std::size_t i = 0; i < v.size(); ++i)
        if (!seen.count(v.words[i])) job.alphas[i] = 0.0f, ++unseen;
    }
    const auto relations = t2m::text::WordNetRelations::load(wn);
    job.neighbours = t2m::text::wordnet_neighbours(v, relations);
    std::vector<std::string> before;
    for (const auto& w : show) before.push_back(nearest(v, w, job.anchored));
    const std::size_t moved = job.run();
    for (std::size_t k = 0; k < show.size(); ++k) {
      std::string related;
      if (const auto it = v.index.find(show[k]); it != v.index.end())
        for (std::size_t j : job.neighbours[it->second]) related += " " + v.words[j] + (job.anchored[j] ? "*" : "");
      std::printf("%s: before %s | after %s | related:%s\n", show[k].c_str(), before[k].c_str(),
                  nearest(v, show[k], job.anchored).c_str(), related.c_str());
    }
    t2m::text::write_glove_text(positional[2], v);
    std::printf("retrofitted %zu of %zu rows to WordNet (%zu anchored, %zu outside the corpus, %d iterations, %d senses): %s\n",
                moved, v.size(), anchors, unseen, iterations, wn.max_senses, positional[2].c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "t2m_retrofit: error: %s\n", e.what());
    return 1;
  }
}
