#include "render/animation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "skeleton/error.h"

namespace t2m::render {
namespace {

constexpr float kLabelPx = 14.0f;
constexpr float kMargin = 0.10f;
const Rgba8 kInk{0x2b, 0x2f, 0x36, 255};
const Rgba8 kMuted{0x80, 0x84, 0x8c, 255};

glm::vec3 root_at(const MotionTrack& t, float frame) { return pose_at(*t.motion, frame)[0] + t.offset; }

}  // namespace

Arrangement arrangement_from_name(const std::string& name, const std::string& field) {
  if (name == "grid") return Arrangement::Grid;
  if (name == "overlay") return Arrangement::Overlay;
  fail("", field, "unknown layout '" + name + "' (expected grid or overlay)");
}

std::vector<Rect> grid_cells(int n, glm::ivec2 size) {
  std::vector<Rect> cells;
  if (n <= 0) return cells;
  const int cols = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  const int rows = (n + cols - 1) / cols;
  for (int i = 0; i < n; ++i) {
    const int r = i / cols, c = i % cols;
    const int x0 = size.x * c / cols, x1 = size.x * (c + 1) / cols;
    const int y0 = size.y * r / rows, y1 = size.y * (r + 1) / rows;
    cells.push_back({x0, y0, x1 - x0, y1 - y0});
  }
  return cells;
}

void validate_animation(const std::vector<MotionTrack>& tracks, const AnimationOptions& options) {
  if (tracks.empty()) fail("", "motions", "nothing to render");
  if (options.size.x < 1 || options.size.y < 1 || options.size.x > 8192 || options.size.y > 8192)
    fail("", "size", "must be between 1x1 and 8192x8192, got " + std::to_string(options.size.x) + "x" +
                         std::to_string(options.size.y));
  for (const auto& t : tracks) validate_track(t);
}

Animator::Animator(SceneRenderer& renderer, std::vector<MotionTrack> tracks, const AnimationOptions& options,
                   const Font* font)
    : renderer_(renderer), tracks_(std::move(tracks)), options_(options), font_(font),
      target_((validate_animation(tracks_, options), options.size)) {
  fps_ = tracks_[0].motion->fps > 0.0f ? tracks_[0].motion->fps : 20.0f;
  for (auto& t : tracks_) {
    if (options_.scene.contacts) ensure_contacts(t);
    const float seconds = static_cast<float>(t.motion->num_frames) / std::max(t.motion->fps, 1e-3f);
    num_frames_ = std::max(num_frames_, static_cast<int>(std::lround(seconds * fps_)));
  }
  num_frames_ = std::max(num_frames_, 1);

  const bool overlay = options_.arrangement == Arrangement::Overlay;
  cells_ = overlay ? std::vector<Rect>{{0, 0, options_.size.x, options_.size.y}}
                   : grid_cells(static_cast<int>(tracks_.size()), options_.size);
  // One distance for every cell (sizes compare across cells); the target follows or stays put.
  float distance = 0.0f;
  for (std::size_t c = 0; c < cells_.size(); ++c) {
    const float aspect = static_cast<float>(cells_[c].w) / std::max(cells_[c].h, 1);
    Camera cam;
    cam.set_preset(options_.view);
    std::vector<const MotionTrack*> members;
    if (overlay)
      for (const auto& t : tracks_) members.push_back(&t);
    else
      members.push_back(&tracks_[c]);
    std::vector<glm::vec3> all;
    float y_lo = options_.scene.floor_y, y_hi = 0.0f;
    for (const MotionTrack* t : members) {
      auto pts = track_points(*t, 0, t->motion->num_frames - 1, 2);
      for (const auto& p : pts) y_hi = std::max(y_hi, p.y);
      all.insert(all.end(), pts.begin(), pts.end());
    }
    if (!options_.follow) {
      cam.frame_points(all, aspect, kMargin);
      distance = std::max(distance, cam.distance);
    } else {
      cam.target.y = 0.5f * (y_lo + y_hi);
      for (int f = 0; f < num_frames_; f += 2) {
        glm::vec3 centre(0.0f);
        std::vector<glm::vec3> pts;
        for (const MotionTrack* t : members) {
          const float tf = track_frame(*t, f);
          centre += root_at(*t, tf);
          auto pose = pose_at(*t->motion, tf);
          for (auto& p : pose) pts.push_back(p + t->offset);
        }
        centre /= static_cast<float>(members.size());
        cam.target.x = centre.x;
        cam.target.z = centre.z;
        pts.push_back({centre.x, y_lo, centre.z});
        pts.push_back({centre.x, y_hi, centre.z});
        distance = std::max(distance, cam.fit_distance(pts, aspect, kMargin));
      }
    }
    base_cameras_.push_back(cam);
  }
  for (auto& cam : base_cameras_) {
    cam.distance = distance;
    cam.fit_clip_planes();
  }
}

float Animator::track_frame(const MotionTrack& track, int frame) const {
  const float seconds = static_cast<float>(frame) / fps_;
  return std::min(seconds * track.motion->fps, static_cast<float>(track.motion->num_frames - 1));
}

Camera Animator::camera(int cell, int frame) const {
  Camera cam = base_cameras_.at(static_cast<std::size_t>(cell));
  if (!options_.follow) return cam;
  glm::vec3 centre(0.0f);
  int n = 0;
  for (std::size_t i = 0; i < tracks_.size(); ++i) {
    if (options_.arrangement == Arrangement::Grid && static_cast<int>(i) != cell) continue;
    centre += root_at(tracks_[i], track_frame(tracks_[i], frame));
    ++n;
  }
  cam.follow(centre / static_cast<float>(std::max(n, 1)));
  return cam;
}

Image Animator::render(int frame) {
  frame = std::clamp(frame, 0, num_frames_ - 1);
  for (std::size_t c = 0; c < cells_.size(); ++c) {
    const Rect& r = cells_[c];
    const Camera cam = camera(static_cast<int>(c), frame);
    SceneDraw scene;
    scene.floor.center = {cam.target.x, options_.scene.floor_y, cam.target.z};
    scene.floor.extent = std::max(4.0f, cam.distance * 1.2f);
    for (std::size_t i = 0; i < tracks_.size(); ++i) {
      if (options_.arrangement == Arrangement::Grid && i != c) continue;
      add_track_frame(scene, tracks_[i], track_frame(tracks_[i], frame), options_.scene);
    }
    target_.bind_region(r.x, r.y, r.w, r.h);
    renderer_.draw(scene, cam, {r.w, r.h});
  }
  Image image = target_.read();
  if (options_.labels && font_) {
    for (std::size_t c = 0; c < cells_.size(); ++c) {
      const Rect& r = cells_[c];
      std::string label;
      if (options_.arrangement == Arrangement::Grid) {
        label = tracks_[c].label;
      } else {
        for (const auto& t : tracks_) label += (label.empty() ? "" : " + ") + t.label;
      }
      font_->draw(image, font_->elide(label, kLabelPx, r.w - 20.0f), r.x + 10.0f, r.y + 8.0f, kLabelPx, kInk);
      char clock[48];
      std::snprintf(clock, sizeof(clock), "%.2f s", frame / fps_);
      const float w = font_->measure(clock, kLabelPx);
      font_->draw(image, clock, r.x + r.w - w - 10.0f, r.y + r.h - kLabelPx * 1.4f - 6.0f, kLabelPx, kMuted);
    }
    // Thin separators between grid cells.
    if (cells_.size() > 1)
      for (const Rect& r : cells_) {
        if (r.x > 0) image.fill_rect(r.x, r.y, 1, r.h, {0xdd, 0xdd, 0xda, 255});
        if (r.y > 0) image.fill_rect(r.x, r.y, r.w, 1, {0xdd, 0xdd, 0xda, 255});
      }
  }
  return image;
}

int write_frame_sequence(const std::filesystem::path& dir, Animator& animator) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (!std::filesystem::is_directory(dir)) fail(dir.string(), "frames", "cannot create the folder: " + ec.message());
  for (int f = 0; f < animator.num_frames(); ++f) {
    char name[32];
    std::snprintf(name, sizeof(name), "frame_%04d.png", f);
    write_png(dir / name, animator.render(f));
  }
  return animator.num_frames();
}

std::vector<Image> render_all_frames(Animator& animator) {
  std::vector<Image> frames;
  frames.reserve(static_cast<std::size_t>(animator.num_frames()));
  for (int f = 0; f < animator.num_frames(); ++f) frames.push_back(animator.render(f));
  return frames;
}

}  // namespace t2m::render
