#include "render/image.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STB_IMAGE_WRITE_STATIC
#include <stb_image_write.h>
#define STB_IMAGE_IMPLEMENTATION
#define STB_IMAGE_STATIC
#define STBI_ONLY_PNG
#include <stb_image.h>

#include "skeleton/atomic_file.h"
#include "skeleton/error.h"

namespace t2m::render {

Rgba8 to_rgba8(const glm::vec4& c) {
  auto q = [](float v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); };
  return {q(c.r), q(c.g), q(c.b), q(c.a)};
}

Image::Image(int w, int h, Rgba8 fill) : width(w), height(h), pixels(static_cast<std::size_t>(w) * h * 4) {
  for (std::size_t i = 0; i < pixels.size(); i += 4) {
    pixels[i] = fill.r;
    pixels[i + 1] = fill.g;
    pixels[i + 2] = fill.b;
    pixels[i + 3] = fill.a;
  }
}

Rgba8 Image::at(int x, int y) const {
  const std::uint8_t* p = &pixels[(static_cast<std::size_t>(y) * width + x) * 4];
  return {p[0], p[1], p[2], p[3]};
}

void Image::set(int x, int y, Rgba8 c) {
  std::uint8_t* p = &pixels[(static_cast<std::size_t>(y) * width + x) * 4];
  p[0] = c.r;
  p[1] = c.g;
  p[2] = c.b;
  p[3] = c.a;
}

void Image::blend(int x, int y, Rgba8 c, float alpha) {
  if (x < 0 || y < 0 || x >= width || y >= height || alpha <= 0.0f) return;
  alpha = std::min(alpha, 1.0f) * (c.a / 255.0f);
  std::uint8_t* p = &pixels[(static_cast<std::size_t>(y) * width + x) * 4];
  auto mix = [alpha](std::uint8_t dst, std::uint8_t src) {
    return static_cast<std::uint8_t>(std::lround(dst + (src - dst) * alpha));
  };
  p[0] = mix(p[0], c.r);
  p[1] = mix(p[1], c.g);
  p[2] = mix(p[2], c.b);
  p[3] = static_cast<std::uint8_t>(std::lround(p[3] + (255 - p[3]) * alpha));
}

void Image::fill_rect(int x, int y, int w, int h, Rgba8 c) {
  const int x0 = std::max(x, 0), y0 = std::max(y, 0);
  const int x1 = std::min(x + w, width), y1 = std::min(y + h, height);
  for (int yy = y0; yy < y1; ++yy)
    for (int xx = x0; xx < x1; ++xx) set(xx, yy, c);
}

void Image::paste(const Image& src, int x, int y) {
  const int x0 = std::max(x, 0), y0 = std::max(y, 0);
  const int x1 = std::min(x + src.width, width), y1 = std::min(y + src.height, height);
  if (x1 <= x0) return;
  for (int yy = y0; yy < y1; ++yy) {
    std::memcpy(&pixels[(static_cast<std::size_t>(yy) * width + x0) * 4],
                &src.pixels[(static_cast<std::size_t>(yy - y) * src.width + (x0 - x)) * 4],
                static_cast<std::size_t>(x1 - x0) * 4);
  }
}

void Image::flip_vertically() {
  const std::size_t row = static_cast<std::size_t>(width) * 4;
  std::vector<std::uint8_t> tmp(row);
  for (int y = 0; y < height / 2; ++y) {
    std::uint8_t* a = &pixels[y * row];
    std::uint8_t* b = &pixels[(height - 1 - y) * row];
    std::memcpy(tmp.data(), a, row);
    std::memcpy(a, b, row);
    std::memcpy(b, tmp.data(), row);
  }
}

Image downsample(const Image& src, int factor) {
  if (factor <= 1) return src;
  if (src.width % factor || src.height % factor)
    fail("", "downsample", "image size " + std::to_string(src.width) + "x" + std::to_string(src.height) +
                               " is not a multiple of " + std::to_string(factor));
  Image out(src.width / factor, src.height / factor);
  const int n = factor * factor;
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x)
      for (int c = 0; c < 4; ++c) {
        int sum = 0;
        for (int dy = 0; dy < factor; ++dy)
          for (int dx = 0; dx < factor; ++dx)
            sum += src.pixels[((static_cast<std::size_t>(y) * factor + dy) * src.width + x * factor + dx) * 4 + c];
        out.pixels[(static_cast<std::size_t>(y) * out.width + x) * 4 + c] = static_cast<std::uint8_t>((sum + n / 2) / n);
      }
  return out;
}

std::string encode_png(const Image& image) {
  if (image.empty()) fail("", "png", "cannot encode an empty image");
  std::string bytes;
  auto sink = [](void* context, void* data, int size) {
    static_cast<std::string*>(context)->append(static_cast<const char*>(data), static_cast<std::size_t>(size));
  };
  if (!stbi_write_png_to_func(sink, &bytes, image.width, image.height, 4, image.pixels.data(), image.width * 4))
    fail("", "png", "stb_image_write could not encode the image");
  return bytes;
}

void write_png(const std::filesystem::path& path, const Image& image) {
  write_file_atomic(path, encode_png(image));
}

Image read_png(const std::filesystem::path& path) {
  int w = 0, h = 0, channels = 0;
  std::uint8_t* data = stbi_load(path.c_str(), &w, &h, &channels, 4);
  if (!data) fail(path.string(), "png", std::string("cannot read: ") + stbi_failure_reason());
  Image image(w, h);
  std::memcpy(image.pixels.data(), data, image.pixels.size());
  stbi_image_free(data);
  return image;
}

}  // namespace t2m::render
