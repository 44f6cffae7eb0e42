// Animated GIFs of rendered frames through giflib: one global 256-colour palette chosen by giflib's
// median-cut quantiser over pixels sampled from all frames (so colours do not flicker between
// frames), each pixel mapped to its nearest palette entry, looping forever.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "render/image.h"

namespace t2m::render {

// GIF bytes; all frames must have the same non-zero size. The delay is rounded to GIF's 1/100 s.
std::string encode_gif(const std::vector<Image>& frames, float fps);
// Encodes and writes atomically; throws t2m::Error naming the path.
void write_gif(const std::filesystem::path& path, const std::vector<Image>& frames, float fps);

}  // namespace t2m::render
