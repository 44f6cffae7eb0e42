#include "render/text.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>

#define STB_TRUETYPE_IMPLEMENTATION
#define STBTT_STATIC
#include <stb_truetype.h>

#include "skeleton/error.h"

namespace t2m::render {

struct Font::Impl {
  std::vector<unsigned char> data;
  stbtt_fontinfo info{};
};

std::vector<char32_t> decode_utf8(std::string_view text) {
  std::vector<char32_t> out;
  std::size_t i = 0;
  while (i < text.size()) {
    const auto c = static_cast<unsigned char>(text[i]);
    int extra = 0;
    char32_t cp = c;
    if (c >= 0x80) {
      if ((c >> 5) == 6) {
        extra = 1;
        cp = c & 0x1F;
      } else if ((c >> 4) == 14) {
        extra = 2;
        cp = c & 0x0F;
      } else if ((c >> 3) == 30) {
        extra = 3;
        cp = c & 0x07;
      } else {
        extra = -1;
      }
    }
    bool ok = extra >= 0 && i + static_cast<std::size_t>(extra) < text.size();
    for (int k = 1; ok && k <= extra; ++k) {
      const auto cont = static_cast<unsigned char>(text[i + k]);
      ok = (cont & 0xC0) == 0x80;
      cp = (cp << 6) | (cont & 0x3F);
    }
    if (!ok) {
      out.push_back(0xFFFD);
      ++i;
      continue;
    }
    out.push_back(cp);
    i += static_cast<std::size_t>(extra) + 1;
  }
  return out;
}

Font::Font(const std::filesystem::path& path) : impl_(std::make_unique<Impl>()), path_(path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path.string(), "font", "cannot open the font file");
  impl_->data.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  const int offset = stbtt_GetFontOffsetForIndex(impl_->data.data(), 0);
  if (impl_->data.size() < 12 || offset < 0 || !stbtt_InitFont(&impl_->info, impl_->data.data(), offset))
    fail(path.string(), "font", "not a TrueType font");
}

Font::~Font() = default;
Font::Font(Font&&) noexcept = default;
Font& Font::operator=(Font&&) noexcept = default;

std::vector<std::filesystem::path> Font::default_paths(bool bold) {
  std::vector<std::filesystem::path> paths;
  if (const char* env = std::getenv("T2M_FONT"); env && *env) paths.emplace_back(env);
  const char* name = bold ? "DejaVuSans-Bold.ttf" : "DejaVuSans.ttf";
  for (const char* dir : {"/usr/share/fonts/truetype/dejavu/", "/usr/share/fonts/TTF/", "/usr/share/fonts/dejavu/",
                          "/usr/local/share/fonts/"})
    paths.emplace_back(std::string(dir) + name);
  return paths;
}

Font Font::load_default(bool bold) {
  for (const auto& p : default_paths(bold)) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(p, ec)) return Font(p);
  }
  fail(default_paths(bold).back().string(), "font",
       "DejaVu Sans not found: install fonts-dejavu-core (scripts/setup.sh) or set T2M_FONT to a .ttf file");
}

float Font::ascent(float pixel_height) const {
  int asc = 0, desc = 0, gap = 0;
  stbtt_GetFontVMetrics(&impl_->info, &asc, &desc, &gap);
  return asc * stbtt_ScaleForPixelHeight(&impl_->info, pixel_height);
}

float Font::measure(std::string_view utf8, float pixel_height) const {
  const float scale = stbtt_ScaleForPixelHeight(&impl_->info, pixel_height);
  const auto cps = decode_utf8(utf8);
  float x = 0.0f;
  for (std::size_t i = 0; i < cps.size(); ++i) {
    int advance = 0, lsb = 0;
    stbtt_GetCodepointHMetrics(&impl_->info, static_cast<int>(cps[i]), &advance, &lsb);
    x += advance * scale;
    if (i + 1 < cps.size())
      x += scale * stbtt_GetCodepointKernAdvance(&impl_->info, static_cast<int>(cps[i]), static_cast<int>(cps[i + 1]));
  }
  return x;
}

float Font::draw(Image& image, std::string_view utf8, float x, float top, float pixel_height, Rgba8 color) const {
  const float scale = stbtt_ScaleForPixelHeight(&impl_->info, pixel_height);
  const float baseline = top + ascent(pixel_height);
  const auto cps = decode_utf8(utf8);
  std::vector<unsigned char> bitmap;
  for (std::size_t i = 0; i < cps.size(); ++i) {
    const int cp = static_cast<int>(cps[i]);
    const float shift_x = x - std::floor(x);
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    stbtt_GetCodepointBitmapBoxSubpixel(&impl_->info, cp, scale, scale, shift_x, 0.0f, &x0, &y0, &x1, &y1);
    const int w = x1 - x0, h = y1 - y0;
    if (w > 0 && h > 0) {
      bitmap.assign(static_cast<std::size_t>(w) * h, 0);
      stbtt_MakeCodepointBitmapSubpixel(&impl_->info, bitmap.data(), w, h, w, scale, scale, shift_x, 0.0f, cp);
      const int ox = static_cast<int>(std::floor(x)) + x0, oy = static_cast<int>(std::lround(baseline)) + y0;
      for (int yy = 0; yy < h; ++yy)
        for (int xx = 0; xx < w; ++xx) {
          const unsigned char cov = bitmap[static_cast<std::size_t>(yy) * w + xx];
          if (cov) image.blend(ox + xx, oy + yy, color, cov / 255.0f);
        }
    }
    int advance = 0, lsb = 0;
    stbtt_GetCodepointHMetrics(&impl_->info, cp, &advance, &lsb);
    x += advance * scale;
    if (i + 1 < cps.size())
      x += scale * stbtt_GetCodepointKernAdvance(&impl_->info, cp, static_cast<int>(cps[i + 1]));
  }
  return x;
}

std::vector<std::string> Font::wrap(std::string_view utf8, float pixel_height, float max_width) const {
  std::vector<std::string> lines;
  std::string line;
  std::size_t i = 0;
  while (i < utf8.size()) {
    while (i < utf8.size() && utf8[i] == ' ') ++i;
    std::size_t j = utf8.find(' ', i);
    if (j == std::string_view::npos) j = utf8.size();
    if (j == i) break;
    const std::string word(utf8.substr(i, j - i));
    const std::string candidate = line.empty() ? word : line + " " + word;
    if (!line.empty() && measure(candidate, pixel_height) > max_width) {
      lines.push_back(line);
      line = word;
    } else {
      line = candidate;
    }
    i = j;
  }
  if (!line.empty()) lines.push_back(line);
  return lines;
}

std::string Font::elide(std::string_view utf8, float pixel_height, float max_width) const {
  if (measure(utf8, pixel_height) <= max_width) return std::string(utf8);
  const std::string ellipsis = "\xE2\x80\xA6";  // U+2026
  std::string s(utf8);
  while (!s.empty()) {
    // Drop one whole UTF-8 character from the end.
    std::size_t cut = s.size() - 1;
    while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;
    s.resize(cut);
    if (measure(s + ellipsis, pixel_height) <= max_width) return s + ellipsis;
  }
  return ellipsis;
}

}  // namespace t2m::render
