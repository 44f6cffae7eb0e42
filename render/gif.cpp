#include "render/gif.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include <gif_lib.h>

#include "skeleton/atomic_file.h"
#include "skeleton/error.h"

namespace t2m::render {
namespace {

constexpr int kPaletteSize = 256;
constexpr std::size_t kMaxSamples = 1 << 18;  // pixels fed to the quantiser
constexpr int kLutBits = 6;                   // nearest-colour cache: 6 bits per channel

int write_to_string(GifFileType* gif, const GifByteType* data, int size) {
  static_cast<std::string*>(gif->UserData)->append(reinterpret_cast<const char*>(data), static_cast<std::size_t>(size));
  return size;
}

std::string gif_error(int code) {
  const char* text = GifErrorString(code);
  return text ? text : "giflib error " + std::to_string(code);
}

// Closes the encoder on every path; reports close errors only when asked.
struct Encoder {
  GifFileType* gif = nullptr;
  ~Encoder() {
    if (gif) {
      int err = 0;
      EGifCloseFile(gif, &err);
    }
  }
  void check(int status, const char* what) {
    if (status == GIF_ERROR) fail("", "gif", std::string(what) + ": " + gif_error(gif->Error));
  }
};

class NearestColor {
 public:
  explicit NearestColor(const std::vector<GifColorType>& palette)
      : palette_(palette), lut_(std::size_t{1} << (3 * kLutBits), -1) {}
  std::uint8_t operator()(std::uint8_t r, std::uint8_t g, std::uint8_t b) {
    constexpr int shift = 8 - kLutBits;
    const int key = ((r >> shift) << (2 * kLutBits)) | ((g >> shift) << kLutBits) | (b >> shift);
    int& slot = lut_[static_cast<std::size_t>(key)];
    if (slot < 0) slot = search(r, g, b);
    return static_cast<std::uint8_t>(slot);
  }

 private:
  int search(int r, int g, int b) const {
    int best = 0, best_d = std::numeric_limits<int>::max();
    for (std::size_t i = 0; i < palette_.size(); ++i) {
      const int dr = r - palette_[i].Red, dg = g - palette_[i].Green, db = b - palette_[i].Blue;
      // Weighted like the eye's sensitivity, so greys stay grey.
      const int d = 3 * dr * dr + 4 * dg * dg + 2 * db * db;
      if (d < best_d) {
        best_d = d;
        best = static_cast<int>(i);
      }
    }
    return best;
  }
  const std::vector<GifColorType>& palette_;
  std::vector<int> lut_;  // -1: not looked up yet
};

}  // namespace

std::string encode_gif(const std::vector<Image>& frames, float fps) {
  if (frames.empty()) fail("", "gif", "no frames to write");
  if (!(fps > 0.0f)) fail("", "gif", "fps must be positive");
  const int w = frames[0].width, h = frames[0].height;
  if (w <= 0 || h <= 0 || w > 65535 || h > 65535) fail("", "gif", "frame size out of range");
  for (const auto& f : frames)
    if (f.width != w || f.height != h) fail("", "gif", "all frames must have the same size");

  // Palette from an even sample of all frames.
  const std::size_t total = frames.size() * static_cast<std::size_t>(w) * h;
  const std::size_t step = std::max<std::size_t>(1, total / kMaxSamples);
  std::vector<GifByteType> red, green, blue;
  for (std::size_t i = 0; i < total; i += step) {
    const Image& f = frames[i / (static_cast<std::size_t>(w) * h)];
    const std::size_t p = (i % (static_cast<std::size_t>(w) * h)) * 4;
    red.push_back(f.pixels[p]);
    green.push_back(f.pixels[p + 1]);
    blue.push_back(f.pixels[p + 2]);
  }
  int palette_size = kPaletteSize;
  std::vector<GifColorType> palette(kPaletteSize);
  std::vector<GifByteType> scratch(red.size());
  if (GifQuantizeBuffer(static_cast<unsigned>(red.size()), 1, &palette_size, red.data(), green.data(), blue.data(),
                        scratch.data(), palette.data()) == GIF_ERROR)
    fail("", "gif", "colour quantisation failed");
  palette.resize(static_cast<std::size_t>(std::max(palette_size, 1)));
  std::vector<GifColorType> map_colors = palette;
  map_colors.resize(kPaletteSize, GifColorType{0, 0, 0});  // a GIF colour map has a power-of-two size

  std::string bytes;
  int err = 0;
  Encoder enc;
  enc.gif = EGifOpen(&bytes, write_to_string, &err);
  if (!enc.gif) fail("", "gif", "cannot start the encoder: " + gif_error(err));
  EGifSetGifVersion(enc.gif, true);
  ColorMapObject* map = GifMakeMapObject(kPaletteSize, map_colors.data());
  if (!map) fail("", "gif", "out of memory");
  const int screen = EGifPutScreenDesc(enc.gif, w, h, 8, 0, map);
  GifFreeMapObject(map);
  enc.check(screen, "screen descriptor");

  // NETSCAPE2.0 application extension: loop forever.
  static const GifByteType netscape[] = {'N', 'E', 'T', 'S', 'C', 'A', 'P', 'E', '2', '.', '0'};
  static const GifByteType loop[] = {1, 0, 0};
  enc.check(EGifPutExtensionLeader(enc.gif, APPLICATION_EXT_FUNC_CODE), "loop extension");
  enc.check(EGifPutExtensionBlock(enc.gif, sizeof(netscape), netscape), "loop extension");
  enc.check(EGifPutExtensionBlock(enc.gif, sizeof(loop), loop), "loop extension");
  enc.check(EGifPutExtensionTrailer(enc.gif), "loop extension");

  GraphicsControlBlock gcb{};
  gcb.DisposalMode = DISPOSE_DO_NOT;
  gcb.UserInputFlag = false;
  gcb.DelayTime = std::max(1, static_cast<int>(std::lround(100.0f / fps)));
  gcb.TransparentColor = NO_TRANSPARENT_COLOR;
  GifByteType gcb_bytes[4];
  EGifGCBToExtension(&gcb, gcb_bytes);

  // Frames after the first store only the rectangle that changed since the previous one (disposal
  // "do not dispose" keeps the rest), which shrinks clips with a fixed camera several times over.
  NearestColor nearest(palette);
  const std::size_t n = static_cast<std::size_t>(w) * h;
  std::vector<GifPixelType> indexed(n), previous(n);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Image& f = frames[k];
    for (std::size_t i = 0; i < n; ++i) indexed[i] = nearest(f.pixels[i * 4], f.pixels[i * 4 + 1], f.pixels[i * 4 + 2]);
    int x0 = 0, y0 = 0, x1 = w - 1, y1 = h - 1;
    if (k > 0) {
      x0 = w;
      y0 = h;
      x1 = -1;
      y1 = -1;
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const std::size_t i = static_cast<std::size_t>(y) * w + x;
          if (indexed[i] == previous[i]) continue;
          x0 = std::min(x0, x);
          x1 = std::max(x1, x);
          y0 = std::min(y0, y);
          y1 = std::max(y1, y);
        }
      if (x1 < 0) x0 = y0 = x1 = y1 = 0;  // unchanged: one pixel keeps the frame and its delay
    }
    enc.check(EGifPutExtension(enc.gif, GRAPHICS_EXT_FUNC_CODE, 4, gcb_bytes), "frame delay");
    enc.check(EGifPutImageDesc(enc.gif, x0, y0, x1 - x0 + 1, y1 - y0 + 1, false, nullptr), "image descriptor");
    for (int y = y0; y <= y1; ++y)
      enc.check(EGifPutLine(enc.gif, &indexed[static_cast<std::size_t>(y) * w + x0], x1 - x0 + 1), "pixels");
    std::swap(indexed, previous);
  }
  GifFileType* gif = enc.gif;
  enc.gif = nullptr;
  if (EGifCloseFile(gif, &err) == GIF_ERROR) fail("", "gif", "finishing the file: " + gif_error(err));
  return bytes;
}

void write_gif(const std::filesystem::path& path, const std::vector<Image>& frames, float fps) {
  std::string bytes;
  try {
    bytes = encode_gif(frames, fps);
  } catch (const Error& e) {
    fail(path.string(), "", e.what());
  }
  write_file_atomic(path, bytes);
}

}  // namespace t2m::render
