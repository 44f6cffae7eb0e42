// English descriptions of a Bandai-Namco clip, written the way HumanML3D's annotators write:
// lower case, a subject ("a person", "someone", "an old man"), a verb phrase in the present
// tense with its direction words ("walks forward and turns left", "waves with the left hand"),
// and the style as an adverb, a manner phrase or the subject itself. Varied verbs, word order
// and sentence shapes; deterministic for a seed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace t2m::dataset {

struct CaptionConfig {
  int min_captions = 3;
  int max_captions = 5;
  // Of a styled clip's captions, this many (at most all but one) are plain: a neutral subject and the
  // verb phrase, no style word ("a person walks backwards"), as an annotator who ignores the style
  // writes. Bandai-Namco's walk-back and dash have no normal-style take in the train split, so with 0
  // (the bundled model's dataset) no caption of theirs is ever plain. 0 keeps the captions
  // byte-identical to before this option.
  int plain_captions = 0;
  // Wider phrasing, as different annotators write (issue 18): more verb phrases per content, more
  // subjects ("a woman", "he"), and on about a third of the captions a clause that leaves the motion
  // as it is (a distance, a purpose, "while standing still"). false keeps the captions byte-identical
  // to before this option. The phrases avoid those of tools/everyday_sentences.tsv, so that check
  // still measures phrasing the training text does not hold.
  bool varied_captions = false;
};

// True when `content` / `style` is a label the generator has phrases for (Bandai-Namco's two
// datasets; "masculinity"/"masculine", "old"/"elderly", "tired"/"exhausted" are synonyms).
bool known_content(const std::string& content);
bool known_style(const std::string& style);

// Distinct captions, between min_captions and max_captions of them. Throws t2m::Error for an
// unknown content or style (field "content"/"style").
std::vector<std::string> generate_captions(const std::string& content, const std::string& style,
                                           std::uint64_t seed, const CaptionConfig& config = {});

// The caption of a mirrored motion: left <-> right and clockwise <-> counterclockwise swapped as
// whole words, everything else unchanged.
std::string swap_left_right(const std::string& caption);

// A seed for one clip: mixes the build seed with the clip's name (FNV-1a + splitmix64), so the
// captions of a clip do not depend on which other clips are in the build.
std::uint64_t clip_seed(std::uint64_t build_seed, const std::string& clip_key);

}  // namespace t2m::dataset
