// Captions for figures: TrueType text rasterised with stb_truetype straight onto an Image.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "render/image.h"

namespace t2m::render {

class Font {
 public:
  // Loads a .ttf file; throws t2m::Error naming the path if it is missing or not a font.
  explicit Font(const std::filesystem::path& path);
  ~Font();
  Font(Font&&) noexcept;
  Font& operator=(Font&&) noexcept;

  // DejaVu Sans from fonts-dejavu-core ($T2M_FONT overrides); a clear error when it is not installed.
  static Font load_default(bool bold = false);
  // Where load_default looks, in order.
  static std::vector<std::filesystem::path> default_paths(bool bold);

  // Width in pixels of a UTF-8 string at `pixel_height`.
  float measure(std::string_view utf8, float pixel_height) const;
  // Ascent in pixels (baseline below the top of the line box).
  float ascent(float pixel_height) const;
  // Draws with the top of the line box at `top`; returns the pen's x after the text.
  float draw(Image& image, std::string_view utf8, float x, float top, float pixel_height, Rgba8 color) const;
  // Splits into lines no wider than `max_width` at word boundaries (long words are kept whole).
  std::vector<std::string> wrap(std::string_view utf8, float pixel_height, float max_width) const;
  // Shortens with an ellipsis to fit `max_width`.
  std::string elide(std::string_view utf8, float pixel_height, float max_width) const;

  const std::filesystem::path& path() const { return path_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::filesystem::path path_;
};

// Decodes UTF-8 into code points (invalid bytes become U+FFFD).
std::vector<char32_t> decode_utf8(std::string_view text);

}  // namespace t2m::render
