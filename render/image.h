// RGBA8 images in memory, and PNG encoding through stb_image_write into t2m::AtomicFile.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/vec4.hpp>

namespace t2m::render {

struct Rgba8 {
  std::uint8_t r = 0, g = 0, b = 0, a = 255;
  bool operator==(const Rgba8& o) const { return r == o.r && g == o.g && b == o.b && a == o.a; }
};

// Linear 0..1 colour to 8 bits (clamped).
Rgba8 to_rgba8(const glm::vec4& c);

struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  // width * height * 4, row-major, top row first

  Image() = default;
  Image(int w, int h, Rgba8 fill = {0, 0, 0, 0});
  bool empty() const { return width == 0 || height == 0; }
  Rgba8 at(int x, int y) const;
  void set(int x, int y, Rgba8 c);
  // Alpha-blends `c` with coverage `alpha` (0..1) onto the pixel.
  void blend(int x, int y, Rgba8 c, float alpha);
  void fill_rect(int x, int y, int w, int h, Rgba8 c);
  // Copies `src` with its top-left corner at (x, y), clipped to this image.
  void paste(const Image& src, int x, int y);
  void flip_vertically();
};

// Box-filters by an integer factor (supersampling without MSAA); width and height must divide.
Image downsample(const Image& src, int factor);

// PNG bytes of the image (stbi_write_png_to_func).
std::string encode_png(const Image& image);
// Encodes and writes atomically; throws t2m::Error naming the path.
void write_png(const std::filesystem::path& path, const Image& image);
// Reads a PNG (for tests and tools); throws t2m::Error naming the path.
Image read_png(const std::filesystem::path& path);

}  // namespace t2m::render
