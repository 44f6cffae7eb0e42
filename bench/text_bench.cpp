// The text front end's costs on this 2-core machine: loading WordNet, tokenizing + tagging one
// caption, and encoding its tokens into the (22, 300) / (22, 15) network inputs.
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "model/text/caption_tokenizer.h"
#include "model/text/word_vectorizer.h"

namespace {

const char* kCaption =
    "the standing person kicks with their left foot before going back to their original stance.";

void BM_LoadWordNet(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(t2m::text::WordNetLexicon::load({}));
}
BENCHMARK(BM_LoadWordNet)->Unit(benchmark::kMillisecond);

void BM_TokenizeCaption(benchmark::State& state) {
  const t2m::text::CaptionTokenizer tokenizer;
  for (auto _ : state) benchmark::DoNotOptimize(tokenizer.tokenize(kCaption));
}
BENCHMARK(BM_TokenizeCaption)->Unit(benchmark::kMicrosecond);

void BM_EncodeTokens(benchmark::State& state) {
  const t2m::text::CaptionTokenizer tokenizer;
  std::vector<std::string> tokens;
  t2m::text::WordVectors vectors;
  const std::vector<float> row(300, 0.5f);
  for (const auto& t : tokenizer.tokenize(kCaption)) {
    tokens.push_back(t.token());
    if (!vectors.contains(t.word)) vectors.add(t.word, row.data(), row.size());
  }
  vectors.add("unk", row.data(), row.size());
  const t2m::text::WordVectorizer vectorizer(vectors);
  for (auto _ : state) benchmark::DoNotOptimize(t2m::text::encode_tokens(vectorizer, tokens));
}
BENCHMARK(BM_EncodeTokens)->Unit(benchmark::kMicrosecond);

}  // namespace
