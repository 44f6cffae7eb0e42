// Splitting a caption into tokens the way spaCy 2.x's English tokenizer does for the kind of
// text found in motion captions: whitespace, then punctuation and quotes peeled off both ends,
// "'s"/"n't"/"'ll"... contractions split ("person's" -> "person" "'s", "can't" -> "ca" "n't"),
// a few infixes (letter,letter  letter/letter  "..." dashes), number+unit ("10m" -> "10" "m").
// Text is UTF-8; a byte sequence that is not valid UTF-8 is an error, never a crash.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace t2m::text {

struct TextPiece {
  std::string text;         // as written (after the caller's own normalisation)
  std::size_t offset = 0;   // byte offset in the text that was split
};

// Throws t2m::Error "<source>: byte N: invalid UTF-8 ..." for the first bad byte.
void require_utf8(std::string_view text, const std::string& source);

// spaCy-like tokenization of valid UTF-8 text (see the file comment).
std::vector<TextPiece> split_words(std::string_view text);

// Python's str.isalpha() for the scripts a caption realistically uses: ASCII letters, Latin-1
// and Latin Extended letters, Greek and Cyrillic. Digits, apostrophes, symbols: not alphabetic.
bool is_alphabetic(std::string_view token);

// Lower case for ASCII and Latin-1 capitals (byte lengths are preserved).
std::string lower_case(std::string_view text);

}  // namespace t2m::text
