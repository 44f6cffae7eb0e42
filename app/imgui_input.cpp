#include "app/imgui_input.h"

#include <cfloat>
#include <cstdio>
#include <cstdlib>

#include <imgui.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

namespace t2m::app {

void ImGuiInput::apply(const std::vector<render::InputEvent>& events) {
  using Kind = render::InputEvent::Kind;
  ImGuiIO& io = ImGui::GetIO();
  static const bool trace = std::getenv("T2M_INPUT_TRACE") != nullptr;
  if (trace && !events.empty()) {
    std::fprintf(stderr, "frame %d:", ImGui::GetFrameCount());
    for (const auto& e : events)
      std::fprintf(stderr, " %d/%d/%d/%u", static_cast<int>(e.kind), e.code, e.down, e.codepoint);
    std::fprintf(stderr, "\n");
  }
  for (const render::InputEvent& e : events) {
    switch (e.kind) {
      case Kind::Key:
        // ImGui 1.86 indexes KeysDown by the backend's key codes (its KeyMap holds GLFW's).
        if (e.code >= 0 && e.code < IM_ARRAYSIZE(io.KeysDown)) io.KeysDown[e.code] = e.down;
        break;
      case Kind::Char:
        if (e.codepoint > 0 && e.codepoint <= 0x10FFFF) io.AddInputCharacter(e.codepoint);
        break;
      case Kind::MouseButton:
        if (e.code >= 0 && e.code < static_cast<int>(mouse_down_.size())) mouse_down_[static_cast<std::size_t>(e.code)] = e.down;
        break;
      case Kind::MouseMove:
        have_mouse_ = true;
        left_ = false;
        mouse_x_ = static_cast<float>(e.x);
        mouse_y_ = static_cast<float>(e.y);
        break;
      case Kind::MouseLeave:
        have_mouse_ = false;
        left_ = true;
        break;
      case Kind::Scroll:
        io.MouseWheelH += static_cast<float>(e.x);
        io.MouseWheel += static_cast<float>(e.y);
        break;
      case Kind::Focus:
        io.AddFocusEvent(e.down);
        if (!e.down) mouse_down_.fill(false);  // releases that happen elsewhere never reach us
        break;
    }
  }
  io.KeyCtrl = io.KeysDown[GLFW_KEY_LEFT_CONTROL] || io.KeysDown[GLFW_KEY_RIGHT_CONTROL];
  io.KeyShift = io.KeysDown[GLFW_KEY_LEFT_SHIFT] || io.KeysDown[GLFW_KEY_RIGHT_SHIFT];
  io.KeyAlt = io.KeysDown[GLFW_KEY_LEFT_ALT] || io.KeysDown[GLFW_KEY_RIGHT_ALT];
  io.KeySuper = io.KeysDown[GLFW_KEY_LEFT_SUPER] || io.KeysDown[GLFW_KEY_RIGHT_SUPER];
  for (std::size_t i = 0; i < mouse_down_.size(); ++i) io.MouseDown[i] = mouse_down_[i];
  // Before the pointer first moves, the backend's reading of where it is stands.
  if (have_mouse_)
    io.MousePos = ImVec2(mouse_x_, mouse_y_);
  else if (left_)
    io.MousePos = ImVec2(-FLT_MAX, -FLT_MAX);
}

}  // namespace t2m::app
