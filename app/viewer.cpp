#include "app/viewer.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <imgui.h>

#include "render/animation.h"
#include "render/gl.h"
#include "skeleton/error.h"

namespace t2m::app {
namespace {

constexpr float kOrbitPerPixel = 0.006f;
constexpr float kPanPerPixel = 0.0012f;
constexpr float kZoomPerWheel = 0.9f;
constexpr float kPlaybackHeight = 92.0f;  // the playback panel; the scene uses the window above it
constexpr float kPanelMargin = 10.0f;

}  // namespace

void style_viewer() {
  ImGui::StyleColorsLight();
  ImGuiStyle& style = ImGui::GetStyle();
  style.WindowRounding = 6.0f;
  style.FrameRounding = 4.0f;
  style.WindowBorderSize = 0.0f;
}

Viewer::Viewer(std::vector<render::LoadedMotion> motions, glm::ivec2 window, const ViewerOptions& options)
    : motions_(std::move(motions)), overlay_(options.overlay) {
  if (motions_.empty()) fail("", "viewer", "no motions to show");
  int frames = 1;
  for (const auto& m : motions_) {
    render::MotionTrack t;
    t.motion = &m.joints;
    t.skeleton = m.skeleton;
    t.contacts = m.contacts;
    t.label = m.label;
    render::validate_track(t);
    render::ensure_contacts(t);
    tracks_.push_back(std::move(t));
    frames = std::max(frames, m.joints.num_frames);
  }
  clock_ = render::PlaybackClock(frames, motions_[0].joints.fps);
  camera_.set_preset(render::ViewPreset::ThreeQuarter);
  // One distance at which every pose of every motion fits its cell around its root, so following
  // the root never cuts a body off.
  const auto c = cells(window, 1.0f);
  const float aspect = static_cast<float>(c[0].w) / std::max(c[0].h, 1);
  float distance = 0.0f, height = 0.0f;
  for (const auto& t : tracks_)
    for (const auto& p : t.motion->positions) height = std::max(height, p.y);
  camera_.target.y = height * 0.5f;
  for (const auto& t : tracks_)
    for (int f = 0; f < t.motion->num_frames; f += 4) {
      const glm::vec3 root = t.motion->at(f, 0);
      camera_.target.x = root.x;
      camera_.target.z = root.z;
      std::vector<glm::vec3> pts(t.motion->frame(f), t.motion->frame(f) + t.motion->num_joints);
      pts.push_back({root.x, 0.0f, root.z});
      pts.push_back({root.x, height, root.z});
      distance = std::max(distance, camera_.fit_distance(pts, aspect, 0.25f));
    }
  camera_.distance = distance;
  camera_.fit_clip_planes();
}

std::vector<render::Rect> Viewer::cells(glm::ivec2 size, float scale) const {
  const int reserved = static_cast<int>((kPlaybackHeight + 2.0f * kPanelMargin) * scale);
  const glm::ivec2 area(size.x, std::max(size.y - reserved, 16));
  if (overlay_) return {{0, 0, area.x, area.y}};
  return render::grid_cells(static_cast<int>(tracks_.size()), area);
}

void Viewer::playback_panel(glm::ivec2 window) {
  ImGui::SetNextWindowPos(ImVec2(kPanelMargin, window.y - kPlaybackHeight - kPanelMargin), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(window.x - 2.0f * kPanelMargin, kPlaybackHeight), ImGuiCond_Always);
  ImGui::Begin("Playback", nullptr, ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoCollapse);
  if (ImGui::Button(clock_.playing() ? "Pause" : "Play", ImVec2(64, 0))) clock_.toggle();
  ImGui::SameLine();
  if (ImGui::ArrowButton("##back", ImGuiDir_Left)) clock_.step(-1);
  ImGui::SameLine();
  if (ImGui::ArrowButton("##fwd", ImGuiDir_Right)) clock_.step(1);
  ImGui::SameLine();
  bool loop = clock_.loop();
  if (ImGui::Checkbox("Loop", &loop)) clock_.set_loop(loop);
  ImGui::SameLine();
  float speed = clock_.speed();
  ImGui::SetNextItemWidth(140.0f);
  if (ImGui::SliderFloat("Speed", &speed, render::PlaybackClock::kMinSpeed, render::PlaybackClock::kMaxSpeed, "%.2fx"))
    clock_.set_speed(speed);
  ImGui::SameLine();
  ImGui::Text("frame %d / %d   %.2f s / %.2f s   (%.4g fps)", clock_.frame(), clock_.num_frames() - 1,
              clock_.seconds(), clock_.duration(), clock_.fps());
  float position = clock_.position();
  ImGui::SetNextItemWidth(-1.0f);
  if (ImGui::SliderFloat("##timeline", &position, 0.0f, static_cast<float>(clock_.num_frames() - 1), "")) {
    clock_.pause();
    clock_.seek(position);
  }
  ImGui::End();
}

void Viewer::scene_panel() {
  ImGui::SetNextWindowPos(ImVec2(kPanelMargin, kPanelMargin), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowBgAlpha(0.85f);
  ImGui::Begin("View", nullptr, ImGuiWindowFlags_AlwaysAutoResize);
  ImGui::TextUnformatted("Camera");
  if (ImGui::Button("Front")) camera_.set_preset(render::ViewPreset::Front);
  ImGui::SameLine();
  if (ImGui::Button("Side")) camera_.set_preset(render::ViewPreset::Side);
  ImGui::SameLine();
  if (ImGui::Button("Top")) camera_.set_preset(render::ViewPreset::Top);
  ImGui::SameLine();
  if (ImGui::Button("3/4")) camera_.set_preset(render::ViewPreset::ThreeQuarter);
  ImGui::Checkbox("Follow the root", &follow_);
  if (tracks_.size() > 1) ImGui::Checkbox("Overlay (else side by side)", &overlay_);
  ImGui::Separator();
  ImGui::Checkbox("Trajectory", &scene_.trajectory);
  ImGui::Checkbox("Foot contacts", &scene_.contacts);
  ImGui::Checkbox("Shadows", &scene_.shadow);
  ImGui::SliderInt("Onion skin", &scene_.onion_count, 0, 5);
  ImGui::TextDisabled("drag: orbit, right-drag: pan, wheel: zoom");
  ImGui::TextDisabled("space: play/pause, left/right: step");
  ImGui::End();
}

void Viewer::handle_input() {
  const ImGuiIO& io = ImGui::GetIO();
  if (!io.WantCaptureKeyboard) {
    if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Space), false)) clock_.toggle();
    if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_LeftArrow))) clock_.step(-1);
    if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_RightArrow))) clock_.step(1);
  }
  if (io.WantCaptureMouse) return;
  if (ImGui::IsMouseDragging(ImGuiMouseButton_Left))
    camera_.orbit(-io.MouseDelta.x * kOrbitPerPixel, io.MouseDelta.y * kOrbitPerPixel);
  if (ImGui::IsMouseDragging(ImGuiMouseButton_Right)) {
    follow_ = false;  // panning away from a followed root would snap back
    camera_.pan(-io.MouseDelta.x * kPanPerPixel, io.MouseDelta.y * kPanPerPixel);
  }
  if (io.MouseWheel != 0.0f) camera_.zoom(std::pow(kZoomPerWheel, io.MouseWheel));
}

void Viewer::build_ui(glm::ivec2 window) {
  handle_input();
  scene_panel();
  playback_panel(window);
  // Each cell's label (top-right: the View panel is top-left) and the separators, in window units.
  const auto c = cells(window, 1.0f);
  ImDrawList* draw = ImGui::GetBackgroundDrawList();
  for (std::size_t i = 0; i < c.size(); ++i) {
    std::string label;
    if (overlay_) {
      for (const auto& t : tracks_) label += (label.empty() ? "" : " + ") + t.label;
    } else {
      label = tracks_[i].label;
    }
    const float w = ImGui::CalcTextSize(label.c_str()).x;
    draw->AddText(ImVec2(c[i].x + c[i].w - w - 12.0f, c[i].y + 10.0f), IM_COL32(43, 47, 54, 255), label.c_str());
    if (c[i].x > 0)
      draw->AddLine(ImVec2(c[i].x, c[i].y), ImVec2(c[i].x, c[i].y + c[i].h), IM_COL32(210, 210, 206, 255));
    if (c[i].y > 0)
      draw->AddLine(ImVec2(c[i].x, c[i].y), ImVec2(c[i].x + c[i].w, c[i].y), IM_COL32(210, 210, 206, 255));
  }
}

void Viewer::draw_scene(glm::ivec2 framebuffer, glm::ivec2 window) {
  if (framebuffer.x <= 0 || framebuffer.y <= 0) return;  // minimised
  if (!target_) target_ = std::make_unique<render::RenderTarget>(framebuffer);
  target_->resize(framebuffer);
  target_->bind();
  const glm::vec4 bg = render::SceneDraw{}.background;
  glClearColor(bg.r, bg.g, bg.b, bg.a);
  glClear(GL_COLOR_BUFFER_BIT);
  const auto c = cells(framebuffer, static_cast<float>(framebuffer.y) / std::max(window.y, 1));
  for (std::size_t i = 0; i < c.size(); ++i) {
    render::Camera cam = camera_;
    render::SceneDraw scene;
    glm::vec3 centre(0.0f);
    int members = 0;
    for (std::size_t k = 0; k < tracks_.size(); ++k) {
      if (!overlay_ && k != i) continue;
      // One clock in seconds; each motion at its own rate, holding its last pose when shorter.
      const float f = std::min(clock_.position() * tracks_[k].motion->fps / clock_.fps(),
                               static_cast<float>(tracks_[k].motion->num_frames - 1));
      render::add_track_frame(scene, tracks_[k], f, scene_);
      centre += render::pose_at(*tracks_[k].motion, f)[0];
      ++members;
    }
    if (follow_ && members > 0) cam.follow(centre / static_cast<float>(members));
    scene.floor.center = {cam.target.x, 0.0f, cam.target.z};
    scene.floor.extent = std::max(6.0f, cam.distance * 1.5f);
    target_->bind_region(c[i].x, c[i].y, c[i].w, c[i].h);
    renderer_.draw(scene, cam, {c[i].w, c[i].h});
  }
  target_->blit_to_default();
  glViewport(0, 0, framebuffer.x, framebuffer.y);
}

}  // namespace t2m::app
