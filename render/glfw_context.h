// A window with an OpenGL 3.3 core context through GLFW, for t2m view: its input events go into an
// InputQueue (render/input_queue.h) so none is lost between frames, and the loop can sleep until an
// event (or another thread's wake()) instead of drawing frames nobody asked for.
#pragma once

#include <memory>
#include <string>

#include <glm/vec2.hpp>

#include "render/context.h"
#include "render/input_queue.h"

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
  // Sleeps until an event arrives, wake() is called or `timeout_seconds` pass (<= 0: poll).
  void wait_events(double timeout_seconds);
  // Wakes a wait_events of the window's thread; callable from any thread (GLFW's empty event).
  static void wake();
  glm::ivec2 window_size() const;
  // The monitor's refresh rate in Hz (60 when unknown, as on Xvfb without RandR rates).
  int refresh_rate() const;

  // From now on key, character, mouse button, pointer, scroll, focus and enter/leave events are
  // pushed to `queue` (which must outlive the window), after any callbacks installed before are
  // called (chaining, so other GLFW users keep working).
  void queue_input(InputQueue* queue);
  // True once since the last call when the window was resized, exposed or damaged (redraw needed).
  bool take_damage();
  // The GLFWwindow*, for platform code such as Dear ImGui's GLFW backend (kept opaque here).
  void* native_window() const { return window_; }

  // True when GLFW can initialise (a display is reachable); never throws.
  static bool display_available();

 private:
  struct Callbacks;
  void* window_ = nullptr;
  std::unique_ptr<Callbacks> callbacks_;
};

}  // namespace t2m::render
