// Offscreen OpenGL through OSMesa (Mesa's llvmpipe): a 3.3 core profile context without any display,
// for t2m render, the tests and servers.
#pragma once

#include <memory>

#include <glm/vec2.hpp>

#include "render/context.h"

namespace t2m::render {

class OsmesaContext : public GlContext {
 public:
  // Creates the context, makes it current and loads GL; throws t2m::Error if OSMesa cannot provide
  // OpenGL 3.3 core.
  explicit OsmesaContext(glm::ivec2 size = {64, 64});
  ~OsmesaContext() override;

  void make_current() override;
  glm::ivec2 framebuffer_size() const override { return size_; }
  Image read_pixels() override;
  void swap_buffers() override;  // glFinish: the pixels are in the buffer afterwards
  std::string backend_name() const override { return "OSMesa"; }
  // Re-binds the context to a buffer of the new size.
  void resize(glm::ivec2 size);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  glm::ivec2 size_;
};

}  // namespace t2m::render
