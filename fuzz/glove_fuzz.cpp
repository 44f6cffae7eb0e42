// Word-vector files: GloVe / fastText text (read_glove_text), and the official vocabulary pair
// words.txt + (N, D) .npy (read_vocab_npy), the input holding both split at a "--8<--" line.
#include <cstdint>

#include "fuzz/fuzz_input.h"
#include "model/text/word_vectors.h"
#include "skeleton/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text = t2m::fuzz::as_text(data, size);
  const auto check = [](const t2m::text::WordVectors& v) {
    if (v.data.size() != v.words.size() * v.dim || v.index.size() != v.words.size()) __builtin_trap();
  };
  try {
    check(t2m::text::read_glove_text(t2m::fuzz::write_input("vectors.txt", text)));
  } catch (const t2m::Error&) {
  }
  const auto parts = t2m::fuzz::split_parts(text, 2);
  try {
    check(t2m::text::read_vocab_npy(t2m::fuzz::write_input("words.txt", parts[0]),
                                    t2m::fuzz::write_input("vectors.npy", parts[1])));
  } catch (const t2m::Error&) {
  }
  return 0;
}
