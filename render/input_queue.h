// The window's input events in arrival order, handed out a frame at a time so that none is lost.
//
// Dear ImGui 1.86 (Debian's) reads the state of keys and mouse buttons once a frame: a key pressed
// and released between two frames (xdotool's 1 ms taps, fast typists, any automation tool) never
// shows as down, and is lost. ImGui 1.87's input queue fixes that by "trickling" events: a frame takes
// events in order until one would change something this frame already changed (the same key or
// button again, a key after text or text after a key, a mouse move after a button change), and the
// rest waits for the next frame. One rule more than ImGui 1.87's: a modifier (Ctrl, Shift, Alt, Super)
// never changes in the frame of another key, because xdotool and fast fingers release Ctrl right
// after pressing A, and in one frame "A down, Ctrl up" reads as a plain A. This is that rule, without ImGui or GLFW: the GLFW callbacks push
// (render/glfw_context.h), the viewer's frame takes and applies (app/imgui_input.h).
#pragma once

#include <cstddef>
#include <deque>
#include <vector>

namespace t2m::render {

struct InputEvent {
  enum class Kind { Key, Char, MouseButton, MouseMove, MouseLeave, Scroll, Focus };
  Kind kind = Kind::Key;
  int code = 0;        // Key: GLFW key code; MouseButton: button index
  bool down = false;   // Key, MouseButton: pressed (repeats are presses too); Focus: gained
  int mods = 0;        // GLFW modifier bits at a key or button event
  unsigned codepoint = 0;  // Char
  double x = 0.0, y = 0.0;  // MouseMove: position in window units; Scroll: offsets
  bool modifier = false;    // Key: Ctrl, Shift, Alt or Super

  static InputEvent key(int key, bool down, int mods = 0, bool modifier = false) {
    return {Kind::Key, key, down, mods, 0, 0, 0, modifier};
  }
  static InputEvent character(unsigned c) { return {Kind::Char, 0, false, 0, c, 0, 0, false}; }
  static InputEvent button(int b, bool down, int mods = 0) { return {Kind::MouseButton, b, down, mods, 0, 0, 0, false}; }
  static InputEvent move(double x, double y) { return {Kind::MouseMove, 0, false, 0, 0, x, y, false}; }
  static InputEvent leave() { return {Kind::MouseLeave, 0, false, 0, 0, 0, 0, false}; }
  static InputEvent scroll(double dx, double dy) { return {Kind::Scroll, 0, false, 0, 0, dx, dy, false}; }
  static InputEvent focus(bool gained) { return {Kind::Focus, 0, gained, 0, 0, 0, 0, false}; }
};

class InputQueue {
 public:
  void push(const InputEvent& e) { pending_.push_back(e); }
  bool empty() const { return pending_.empty(); }
  std::size_t size() const { return pending_.size(); }
  void clear() { pending_.clear(); }

  // The events one frame applies, oldest first, by the trickle rule above; the rest stay queued.
  // Never empty while events are queued, so the queue always drains.
  std::vector<InputEvent> take_frame();

 private:
  std::deque<InputEvent> pending_;
};

}  // namespace t2m::render
