#include "render/render_target.h"

#include <algorithm>
#include <string>

#include "render/context.h"
#include "render/gl.h"
#include "skeleton/error.h"

namespace t2m::render {

RenderTarget::RenderTarget(glm::ivec2 size, const RenderTargetOptions& options) : size_(size), options_(options) {
  allocate();
}

RenderTarget::~RenderTarget() { release(); }

void RenderTarget::resize(glm::ivec2 size) {
  if (size == size_) return;
  release();
  size_ = size;
  allocate();
}

void RenderTarget::allocate() {
  if (size_.x <= 0 || size_.y <= 0)
    fail("", "size", "render size must be positive, got " + std::to_string(size_.x) + "x" + std::to_string(size_.y));
  GLint max_samples = 0, max_size = 0;
  glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
  samples_ = std::min(options_.samples, static_cast<int>(max_samples));
  if (samples_ < 2) samples_ = 0;
  scale_ = samples_ == 0 ? std::max(options_.supersample, 1) : 1;
  while (scale_ > 1 && std::max(size_.x, size_.y) * scale_ > max_size) --scale_;
  if (std::max(size_.x, size_.y) > max_size)
    fail("", "size",
         std::to_string(size_.x) + "x" + std::to_string(size_.y) + " exceeds the driver's limit of " +
             std::to_string(max_size));
  const glm::ivec2 rs = render_size();

  glGenFramebuffers(1, &draw_fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, draw_fbo_);
  glGenRenderbuffers(1, &color_rb_);
  glBindRenderbuffer(GL_RENDERBUFFER, color_rb_);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples_, GL_RGBA8, rs.x, rs.y);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_rb_);
  glGenRenderbuffers(1, &depth_rb_);
  glBindRenderbuffer(GL_RENDERBUFFER, depth_rb_);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples_, GL_DEPTH_COMPONENT24, rs.x, rs.y);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb_);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    fail("", "OpenGL", "the offscreen framebuffer is incomplete");

  glGenFramebuffers(1, &resolve_fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, resolve_fbo_);
  glGenRenderbuffers(1, &resolve_rb_);
  glBindRenderbuffer(GL_RENDERBUFFER, resolve_rb_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, rs.x, rs.y);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, resolve_rb_);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    fail("", "OpenGL", "the resolve framebuffer is incomplete");
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  check_gl("allocating the render target");
}

void RenderTarget::release() {
  if (draw_fbo_) glDeleteFramebuffers(1, &draw_fbo_);
  if (resolve_fbo_) glDeleteFramebuffers(1, &resolve_fbo_);
  const unsigned rbs[] = {color_rb_, depth_rb_, resolve_rb_};
  for (unsigned rb : rbs)
    if (rb) glDeleteRenderbuffers(1, &rb);
  draw_fbo_ = color_rb_ = depth_rb_ = resolve_fbo_ = resolve_rb_ = 0;
}

void RenderTarget::bind() {
  glBindFramebuffer(GL_FRAMEBUFFER, draw_fbo_);
  const glm::ivec2 rs = render_size();
  glViewport(0, 0, rs.x, rs.y);
  glDisable(GL_SCISSOR_TEST);
}

void RenderTarget::bind_region(int x, int y, int w, int h) {
  glBindFramebuffer(GL_FRAMEBUFFER, draw_fbo_);
  // Output pixels, top-left origin -> GL's bottom-left origin at the drawing scale.
  const int gx = x * scale_, gy = (size_.y - y - h) * scale_;
  glViewport(gx, gy, w * scale_, h * scale_);
  glScissor(gx, gy, w * scale_, h * scale_);
  glEnable(GL_SCISSOR_TEST);
}

Image RenderTarget::read() {
  const glm::ivec2 rs = render_size();
  glDisable(GL_SCISSOR_TEST);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, draw_fbo_);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_fbo_);
  glBlitFramebuffer(0, 0, rs.x, rs.y, 0, 0, rs.x, rs.y, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, resolve_fbo_);
  Image image = read_framebuffer(rs.x, rs.y);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  return downsample(image, scale_);
}

void RenderTarget::blit_to_default() {
  const glm::ivec2 rs = render_size();
  glDisable(GL_SCISSOR_TEST);
  if (scale_ == 1 && direct_blit_) {
    // One pass: resolve straight into the window. GL allows it only when the default framebuffer has
    // the same format (OSMesa's RGBA8 has); otherwise fall back to the two-step path for good.
    glBindFramebuffer(GL_READ_FRAMEBUFFER, draw_fbo_);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    glBlitFramebuffer(0, 0, rs.x, rs.y, 0, 0, size_.x, size_.y, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    const bool ok = glGetError() == GL_NO_ERROR;
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    if (ok) return;
    direct_blit_ = false;
  }
  glBindFramebuffer(GL_READ_FRAMEBUFFER, draw_fbo_);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_fbo_);
  glBlitFramebuffer(0, 0, rs.x, rs.y, 0, 0, rs.x, rs.y, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, resolve_fbo_);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  glBlitFramebuffer(0, 0, rs.x, rs.y, 0, 0, size_.x, size_.y, GL_COLOR_BUFFER_BIT, GL_LINEAR);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

}  // namespace t2m::render
