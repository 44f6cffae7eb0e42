// The context seam: what the renderer needs from whoever owns the OpenGL context.
// Two backends implement it (render/osmesa_context.h offscreen, render/glfw_context.h a window);
// the renderer and the figures are written against this interface only, like the platform/renderer
// split of Dear ImGui's backends.
#pragma once

#include <string>

#include <glm/vec2.hpp>

#include "render/image.h"

namespace t2m::render {

class GlContext {
 public:
  virtual ~GlContext() = default;
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  virtual void make_current() = 0;
  // Size of the default framebuffer in pixels.
  virtual glm::ivec2 framebuffer_size() const = 0;
  // The default framebuffer as an RGBA image, top row first.
  virtual Image read_pixels() = 0;
  // Presents the back buffer (a window) or finishes rendering (offscreen).
  virtual void swap_buffers() = 0;
  virtual std::string backend_name() const = 0;
  // "OpenGL <version> (<renderer>)", once the loader has run.
  std::string gl_description() const;

 protected:
  GlContext() = default;
};

// A backend's function lookup (glfwGetProcAddress, OSMesaGetProcAddress), cast to a plain pointer.
using GlProcLoader = void (*(*)(const char* name))();

// Loads the GL entry points through `loader` into the glad tables for the current context and checks
// that at least OpenGL 3.3 core is available; throws t2m::Error otherwise.
void load_gl(GlProcLoader loader, const std::string& backend);

// True when the current context draws on the CPU (Mesa's llvmpipe, softpipe or swrast, as OSMesa
// and GLX without a GPU do), where MSAA is expensive.
bool is_software_renderer();

// Reads the currently bound read framebuffer (size w x h) into an image, top row first.
Image read_framebuffer(int width, int height);

// Throws t2m::Error naming `what` if glGetError reports an error (clears the error queue).
void check_gl(const char* what);

}  // namespace t2m::render
