// Hands the window's queued input events (render/input_queue.h) to Dear ImGui a frame at a time, in
// place of the GLFW backend's callbacks (which write straight into ImGui's per-frame key state, so a
// key pressed and released between two frames is lost in ImGui 1.86). T2M_INPUT_TRACE=1 prints each
// frame's events to stderr (kind/code/down/codepoint), for debugging input.
#pragma once

#include <array>
#include <vector>

#include "render/input_queue.h"

namespace t2m::app {

class ImGuiInput {
 public:
  // Between the platform backend's NewFrame (which sets the display size and time, and reads the
  // pointer and buttons itself: overridden here) and ImGui::NewFrame.
  void apply(const std::vector<render::InputEvent>& events);

 private:
  std::array<bool, 5> mouse_down_{};
  bool have_mouse_ = false, left_ = false;
  float mouse_x_ = 0.0f, mouse_y_ = 0.0f;
};

}  // namespace t2m::app
