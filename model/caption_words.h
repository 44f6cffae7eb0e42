// Which words a model was trained on: the word counts of its training captions, carried by a bundle
// as the optional caption_words.json (assets_spec/bundle.md), and what the UI makes of them.
//
// The word vectors (GloVe) know far more words than the training captions use: a word outside the
// captions (say "jump" for a model trained on mocap without jumps) gets a sensible vector, and the
// networks then produce whatever motion lies nearest in their training, with nothing to say why.
// untrained_words() names such words and, for each, the covered words nearest by word-vector cosine,
// so the user can rephrase. Torch-free.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace t2m::bundle {

struct Vocabulary;

inline constexpr const char* kCaptionWordsFile = "caption_words.json";
inline constexpr const char* kCaptionWordsFormat = "t2m-caption-words";

struct CaptionWords {
  std::string split = "train";  // the split whose captions were counted
  std::int64_t captions = 0;    // captions counted
  std::map<std::string, std::int64_t> counts;  // the word of each "word/UPOS" token -> occurrences

  std::int64_t count(const std::string& word) const {
    const auto it = counts.find(word);
    return it == counts.end() ? 0 : it->second;
  }
  // Adds one caption's tokens ("word/UPOS" or bare words); each occurrence counts.
  void add_caption(const std::vector<std::string>& tokens) {
    ++captions;
    for (const std::string& t : tokens)
      if (const std::string w = t.substr(0, t.find('/')); !w.empty()) ++counts[w];
  }
};

// Counts the caption tokens of every id listed in <dataset>/<split>.txt (texts/<id>.txt, every line:
// the captions the training items are made of) in a HumanML3D-layout folder. Throws t2m::Error naming
// the file for a missing list or text file, or a malformed line. (model/caption_count.cpp, in the
// torch-free t2m_train_data library.)
CaptionWords count_caption_words(const std::filesystem::path& dataset, const std::string& split = "train");

// Adds (or replaces) caption_words.json in an existing bundle folder and lists it, with its SHA-256
// and size, in bundle.json's manifest (both files written atomically). Throws t2m::Error when the
// folder is not a readable bundle.
void add_caption_words(const std::filesystem::path& bundle_dir, const CaptionWords& words);

// {"format": "t2m-caption-words", "version": 1, "split": "train", "captions": N, "words": {w: n}}
std::string caption_words_to_json(const CaptionWords& words);
// Collects every problem into `errors` as "<source>: <field>: <problem>".
CaptionWords caption_words_from_json(const std::string& text, const std::string& source,
                                     std::vector<std::string>& errors);

// A word of a text that no training caption used, with the covered words nearest to it.
struct WordCoverage {
  std::string word;
  std::vector<std::string> nearest;  // covered words by descending word-vector cosine (may be empty)
};

// The words of `tokens` ("word/UPOS") with no occurrence in `words`, in text order, each once; for
// each, up to `k` covered words of `vocabulary` nearest by cosine (none when the word has no vector).
// Words such as "a", "the" count like any other: a caption vocabulary covers them.
std::vector<WordCoverage> untrained_words(const std::vector<std::string>& tokens, const CaptionWords& words,
                                          const Vocabulary& vocabulary, int k = 3);

// "jump (nearest trained: hop, leap, bounce)" lines joined with "; ", for console warnings.
std::string describe_untrained(const std::vector<WordCoverage>& words);

}  // namespace t2m::bundle
