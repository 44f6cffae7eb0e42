// A window with an OpenGL 3.3 core context through GLFW, for t2m view.
#pragma once

#include <memory>
#include <string>

#include <glm/vec2.hpp>

#include "render/context.h"

namespace t2m::render {

struct WindowOptions {
  std::string title = "T2M Studio";
  glm::ivec2 size{1280, 720};
  bool visible = true;
  bool vsync = true;
};

class GlfwContext : public GlContext {
 public:
  // Opens the window and loads GL; throws t2m::Error when there is no display or no GL 3.3 core.
  explicit GlfwContext(const WindowOptions& options = {});
  ~GlfwContext() override;

  void make_current() override;
  glm::ivec2 framebuffer_size() const override;
  Image read_pixels() override;  // the back buffer (call before swap_buffers)
  void swap_buffers() override;
  std::string backend_name() const override { return "GLFW"; }

  bool should_close() const;
  void request_close();
  void poll_events();
  glm::ivec2 window_size() const;
  // The GLFWwindow*, for platform code such as Dear ImGui's GLFW backend (kept opaque here).
  void* native_window() const { return window_; }

  // True when GLFW can initialise (a display is reachable); never throws.
  static bool display_available();

 private:
  void* window_ = nullptr;
};

}  // namespace t2m::render
