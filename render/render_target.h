// An offscreen framebuffer the renderer draws into: multisampled (MSAA) when the driver offers it,
// else rendered at 2x and box-filtered down (supersampling). Resolves into an RGBA8 image or onto
// the default framebuffer of a window.
#pragma once

#include <glm/vec2.hpp>

#include "render/image.h"

namespace t2m::render {

struct RenderTargetOptions {
  int samples = 4;           // MSAA samples wanted; clamped to GL_MAX_SAMPLES
  int supersample = 2;       // fallback factor when MSAA is unavailable (1: none)
};

class RenderTarget {
 public:
  RenderTarget(glm::ivec2 size, const RenderTargetOptions& options = {});
  ~RenderTarget();
  RenderTarget(const RenderTarget&) = delete;
  RenderTarget& operator=(const RenderTarget&) = delete;

  // Reallocates for a new output size (no-op when unchanged).
  void resize(glm::ivec2 size);
  // Binds the drawing framebuffer and sets the viewport to the whole target.
  void bind();
  // Binds and sets the viewport to a sub-rectangle in output pixels (origin top-left), for layouts.
  void bind_region(int x, int y, int w, int h);

  glm::ivec2 size() const { return size_; }                 // output size
  glm::ivec2 render_size() const { return size_ * scale_; } // drawing size (x2 when supersampling)
  int samples() const { return samples_; }
  int supersample() const { return scale_; }

  // Resolves MSAA / downsamples and returns the image (top row first).
  Image read();
  // Resolves onto framebuffer 0 at (0, 0) - (size): for showing the target in a window.
  void blit_to_default();

 private:
  void allocate();
  void release();
  glm::ivec2 size_;
  RenderTargetOptions options_;
  int samples_ = 0;
  int scale_ = 1;
  unsigned draw_fbo_ = 0, color_rb_ = 0, depth_rb_ = 0;
  unsigned resolve_fbo_ = 0, resolve_rb_ = 0;
  bool direct_blit_ = true;  // false once the driver refused a one-pass resolve into the window
};

}  // namespace t2m::render
