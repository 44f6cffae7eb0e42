// The text front end as the builder uses it: a caption -> its HumanML3D `word/UPOS` tokens.
#pragma once

#include <filesystem>

#include "model/dataset/builder.h"

namespace t2m::dataset {

// Loads the lexicon once; the returned function is safe to call from several threads.
Tokenize default_tokenizer();

}  // namespace t2m::dataset
