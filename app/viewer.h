// The viewer's window contents without the window: Dear ImGui panels (view, playback), mouse and
// key controls, and the motions drawn side by side or overlaid on one clock. The platform part
// (GLFW events, swapping) stays in cmd_view.cpp, so a whole UI frame can also be drawn into an
// OSMesa context (tests).
#pragma once

#include <memory>
#include <vector>

#include <glm/vec2.hpp>

#include "render/camera.h"
#include "render/figure.h"  // Rect
#include "render/inputs.h"
#include "render/playback.h"
#include "render/render_target.h"
#include "render/renderer.h"
#include "render/scene.h"

namespace t2m::app {

struct ViewerOptions {
  bool overlay = false;  // several motions in one scene instead of side by side
};

// The viewer's Dear ImGui look (light, rounded); call after ImGui::CreateContext().
void style_viewer();

class Viewer {
 public:
  // Needs a current GL context; `window` is the size in window units (initial framing).
  Viewer(std::vector<render::LoadedMotion> motions, glm::ivec2 window, const ViewerOptions& options = {});

  // Between ImGui::NewFrame() and ImGui::Render(): panels, labels, keys and mouse.
  void build_ui(glm::ivec2 window);
  // Draws the scene into framebuffer 0 (resolved from the MSAA target); then draw ImGui on top.
  void draw_scene(glm::ivec2 framebuffer, glm::ivec2 window);
  // Advances motion time by wall-clock seconds.
  void advance(double seconds) { clock_.advance(seconds); }

  render::PlaybackClock& clock() { return clock_; }
  render::Camera& camera() { return camera_; }

 private:
  std::vector<render::Rect> cells(glm::ivec2 size, float scale) const;
  void scene_panel();
  void playback_panel(glm::ivec2 window);
  void handle_input();

  std::vector<render::LoadedMotion> motions_;
  std::vector<render::MotionTrack> tracks_;
  render::PlaybackClock clock_;
  render::Camera camera_;
  render::SceneOptions scene_;
  bool follow_ = true;
  bool overlay_ = false;
  render::SceneRenderer renderer_;
  std::unique_ptr<render::RenderTarget> target_;
};

}  // namespace t2m::app
