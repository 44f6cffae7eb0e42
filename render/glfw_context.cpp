#include "render/glfw_context.h"

#include <cstdlib>
#include <string>

#include "render/gl.h"  // before glfw3.h, which then leaves the GL declarations to glad
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "skeleton/error.h"

namespace t2m::render {
namespace {

std::string last_glfw_error() {
  const char* text = nullptr;
  glfwGetError(&text);
  return text ? text : "unknown GLFW error";
}

GLFWwindow* as_window(void* w) { return static_cast<GLFWwindow*>(w); }

// GLFW is initialised once per process, when the first window opens, and terminated at exit.
void init_glfw_once() {
  static bool ready = false;
  if (ready) return;
  if (!glfwInit())
    fail("", "display", "no display available (" + last_glfw_error() + "); use `t2m render` to render headless");
  std::atexit(glfwTerminate);
  ready = true;
}

}  // namespace

// The window's callbacks: the ones installed before ours (called first) and where events go.
struct GlfwContext::Callbacks {
  InputQueue* queue = nullptr;
  bool damaged = true;  // the first frame is always drawn
  GLFWkeyfun key = nullptr;
  GLFWcharfun character = nullptr;
  GLFWmousebuttonfun button = nullptr;
  GLFWcursorposfun move = nullptr;
  GLFWcursorenterfun enter = nullptr;
  GLFWscrollfun scroll = nullptr;
  GLFWwindowfocusfun focus = nullptr;

  static Callbacks& of(GLFWwindow* w) { return *static_cast<Callbacks*>(glfwGetWindowUserPointer(w)); }
  void push(const InputEvent& e) {
    if (queue) queue->push(e);
  }
};

bool GlfwContext::display_available() {
  const char* display = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  if ((!display || !*display) && (!wayland || !*wayland)) return false;
  try {
    init_glfw_once();
    return true;
  } catch (const Error&) {
    return false;
  }
}

GlfwContext::GlfwContext(const WindowOptions& options) {
  if (options.size.x <= 0 || options.size.y <= 0) fail("", "window", "the window size must be positive");
  init_glfw_once();
  glfwDefaultWindowHints();
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  // The renderer multisamples in its own framebuffer and blits to the window; blitting into a
  // multisampled default framebuffer is invalid GL, so the window itself has no samples.
  glfwWindowHint(GLFW_SAMPLES, 0);
  glfwWindowHint(GLFW_VISIBLE, options.visible ? GLFW_TRUE : GLFW_FALSE);
  GLFWwindow* window = glfwCreateWindow(options.size.x, options.size.y, options.title.c_str(), nullptr, nullptr);
  if (!window) fail("", "window", "cannot open an OpenGL 3.3 core window: " + last_glfw_error());
  window_ = window;
  callbacks_ = std::make_unique<Callbacks>();
  glfwSetWindowUserPointer(window, callbacks_.get());
  // Anything that needs the window redrawn without an input event.
  glfwSetWindowRefreshCallback(window, [](GLFWwindow* w) { Callbacks::of(w).damaged = true; });
  glfwSetFramebufferSizeCallback(window, [](GLFWwindow* w, int, int) { Callbacks::of(w).damaged = true; });
  glfwSetWindowSizeCallback(window, [](GLFWwindow* w, int, int) { Callbacks::of(w).damaged = true; });
  make_current();
  glfwSwapInterval(options.vsync ? 1 : 0);
  load_gl(reinterpret_cast<GlProcLoader>(&glfwGetProcAddress), backend_name());
}

GlfwContext::~GlfwContext() {
  if (window_) glfwDestroyWindow(as_window(window_));
}

void GlfwContext::make_current() { glfwMakeContextCurrent(as_window(window_)); }

glm::ivec2 GlfwContext::framebuffer_size() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(as_window(window_), &w, &h);
  return {w, h};
}

glm::ivec2 GlfwContext::window_size() const {
  int w = 0, h = 0;
  glfwGetWindowSize(as_window(window_), &w, &h);
  return {w, h};
}

Image GlfwContext::read_pixels() {
  const glm::ivec2 size = framebuffer_size();
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  glReadBuffer(GL_BACK);
  return read_framebuffer(size.x, size.y);
}

void GlfwContext::swap_buffers() { glfwSwapBuffers(as_window(window_)); }
bool GlfwContext::should_close() const { return glfwWindowShouldClose(as_window(window_)); }
void GlfwContext::request_close() { glfwSetWindowShouldClose(as_window(window_), GLFW_TRUE); }
void GlfwContext::poll_events() { glfwPollEvents(); }

void GlfwContext::wait_events(double timeout_seconds) {
  if (timeout_seconds > 0.0)
    glfwWaitEventsTimeout(timeout_seconds);
  else
    glfwPollEvents();
}

void GlfwContext::wake() { glfwPostEmptyEvent(); }

int GlfwContext::refresh_rate() const {
  GLFWmonitor* monitor = glfwGetWindowMonitor(as_window(window_));
  if (!monitor) monitor = glfwGetPrimaryMonitor();
  const GLFWvidmode* mode = monitor ? glfwGetVideoMode(monitor) : nullptr;
  return mode && mode->refreshRate > 0 ? mode->refreshRate : 60;
}

bool GlfwContext::take_damage() {
  const bool d = callbacks_->damaged;
  callbacks_->damaged = false;
  return d;
}

void GlfwContext::queue_input(InputQueue* queue) {
  GLFWwindow* w = as_window(window_);
  Callbacks& c = *callbacks_;
  c.queue = queue;
  c.key = glfwSetKeyCallback(w, [](GLFWwindow* win, int key, int scancode, int action, int mods) {
    Callbacks& cb = Callbacks::of(win);
    if (cb.key) cb.key(win, key, scancode, action, mods);
    // Repeats are left out: ImGui makes its own from how long a key is held.
    const bool modifier = key >= GLFW_KEY_LEFT_SHIFT && key <= GLFW_KEY_RIGHT_SUPER;
    if (key >= 0 && action != GLFW_REPEAT) cb.push(InputEvent::key(key, action == GLFW_PRESS, mods, modifier));
  });
  c.character = glfwSetCharCallback(w, [](GLFWwindow* win, unsigned int codepoint) {
    Callbacks& cb = Callbacks::of(win);
    if (cb.character) cb.character(win, codepoint);
    cb.push(InputEvent::character(codepoint));
  });
  c.button = glfwSetMouseButtonCallback(w, [](GLFWwindow* win, int button, int action, int mods) {
    Callbacks& cb = Callbacks::of(win);
    if (cb.button) cb.button(win, button, action, mods);
    cb.push(InputEvent::button(button, action == GLFW_PRESS, mods));
  });
  c.move = glfwSetCursorPosCallback(w, [](GLFWwindow* win, double x, double y) {
    Callbacks& cb = Callbacks::of(win);
    if (cb.move) cb.move(win, x, y);
    cb.push(InputEvent::move(x, y));
  });
  c.enter = glfwSetCursorEnterCallback(w, [](GLFWwindow* win, int entered) {
    Callbacks& cb = Callbacks::of(win);
    if (cb.enter) cb.enter(win, entered);
    if (!entered) cb.push(InputEvent::leave());
  });
  c.scroll = glfwSetScrollCallback(w, [](GLFWwindow* win, double dx, double dy) {
    Callbacks& cb = Callbacks::of(win);
    if (cb.scroll) cb.scroll(win, dx, dy);
    cb.push(InputEvent::scroll(dx, dy));
  });
  c.focus = glfwSetWindowFocusCallback(w, [](GLFWwindow* win, int focused) {
    Callbacks& cb = Callbacks::of(win);
    if (cb.focus) cb.focus(win, focused);
    cb.push(InputEvent::focus(focused != 0));
  });
}

}  // namespace t2m::render
