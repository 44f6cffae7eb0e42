#include "render/figure.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <glm/geometric.hpp>

#include "render/render_target.h"
#include "skeleton/error.h"

namespace t2m::render {
namespace {

constexpr int kMargin = 20;
constexpr int kRowGap = 16;
constexpr int kPanelGap = 6;
constexpr float kFigureFov = 0.42f;  // a long lens: little perspective, as a figure wants
constexpr float kCaptionPx = 17.0f;
constexpr float kLabelPx = 12.0f;
constexpr float kTitlePx = 21.0f;
constexpr float kLineSpacing = 1.35f;
const Rgba8 kInk{0x2b, 0x2f, 0x36, 255};
const Rgba8 kMuted{0x80, 0x84, 0x8c, 255};
const Rgba8 kMark{0xd0, 0x5a, 0x1e, 255};  // where a segment starts
const glm::vec4 kPaper{1.0f, 1.0f, 1.0f, 1.0f};

// The key frames of one strip row laid on one floor: the camera looks across the direction of travel
// and the poses are pushed apart along the screen's horizontal where they would overlap.
struct StripPlan {
  std::vector<int> frames;
  std::vector<glm::vec3> offsets;  // added to each key pose
  float yaw = 0.0f;
  float aspect = 2.0f;             // width / height the row wants
  bool spread = false;             // true when offsets moved poses (the trajectory would then lie)
};

std::vector<glm::vec3> pose_points(const JointMotion& m, int frame, glm::vec3 offset) {
  std::vector<glm::vec3> pts(m.frame(frame), m.frame(frame) + m.num_joints);
  for (auto& p : pts) p += offset;
  return pts;
}

StripPlan plan_strip(const FigureRow& row, const FigureOptions& options) {
  const JointMotion& m = *row.track.motion;
  StripPlan plan;
  plan.frames = row_keyframes(row, options.keyframes);
  Camera cam;
  cam.set_preset(options.view);
  const glm::vec3 travel = m.at(m.num_frames - 1, 0) - m.at(0, 0);
  const glm::vec2 d(travel.x, travel.z);
  if (glm::length(d) > 0.6f) cam.yaw = std::atan2(-d.y, d.x);  // camera right = direction of travel
  plan.yaw = cam.yaw;
  const glm::vec3 r = cam.right();
  float shift = 0.0f, prev_hi = 0.0f;
  float lo_all = 1e9f, hi_all = -1e9f, y_hi = 0.0f;
  for (std::size_t i = 0; i < plan.frames.size(); ++i) {
    float lo = 1e9f, hi = -1e9f;
    for (int j = 0; j < m.num_joints; ++j) {
      const float s = glm::dot(m.at(plan.frames[i], j), r);
      lo = std::min(lo, s);
      hi = std::max(hi, s);
      y_hi = std::max(y_hi, m.at(plan.frames[i], j).y);
    }
    // Neighbours may overlap by a fifth of a body, as in the paper's strips, but not more; once a
    // pose has been pushed, every later one keeps at least that shift.
    const float width = std::max(hi - lo, 0.3f);
    if (i > 0) shift = std::max(shift, prev_hi - 0.2f * width + 0.05f - lo);
    plan.offsets.push_back(r * shift);
    if (shift > 1e-4f) plan.spread = true;
    prev_hi = hi + shift;
    lo_all = std::min(lo_all, lo + shift);
    hi_all = std::max(hi_all, hi + shift);
  }
  plan.aspect = std::clamp((hi_all - lo_all + 0.8f) / (y_hi + 0.5f), 1.2f, 6.0f);
  return plan;
}

std::string time_label(int frame, float fps) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f s", frame / std::max(fps, 1e-3f));
  return buf;
}

SceneDraw base_scene(float floor_y) {
  SceneDraw scene;
  scene.background = kPaper;
  scene.floor.center = {0.0f, floor_y, 0.0f};
  scene.floor.vignette = 0.16f;
  return scene;
}

void draw_centered(Image& image, const Font& font, const std::string& text, const Rect& r, float px, Rgba8 c) {
  const std::string t = font.elide(text, px, static_cast<float>(r.w));
  const float w = font.measure(t, px);
  font.draw(image, t, r.x + (r.w - w) * 0.5f, static_cast<float>(r.y), px, c);
}

}  // namespace

FigureMode figure_mode_from_name(const std::string& name, const std::string& field) {
  if (name == "grid") return FigureMode::Grid;
  if (name == "strip") return FigureMode::Strip;
  fail("", field, "unknown figure mode '" + name + "' (expected grid or strip)");
}

std::vector<int> keyframe_indices(int num_frames, int keyframes) {
  std::vector<int> out;
  if (num_frames <= 0 || keyframes <= 0) return out;
  const int k = std::min(keyframes, num_frames);
  if (k == 1) return {0};
  for (int i = 0; i < k; ++i)
    out.push_back(static_cast<int>(std::lround(static_cast<double>(i) * (num_frames - 1) / (k - 1))));
  return out;
}

std::vector<int> row_keyframes(const FigureRow& row, int keyframes) {
  const int frames = row.track.motion ? row.track.motion->num_frames : 0;
  std::vector<int> out = keyframe_indices(frames, keyframes);
  std::vector<int> marks;
  for (const FrameMark& m : row.marks)
    if (m.frame >= 0 && m.frame < frames) marks.push_back(m.frame);
  std::sort(marks.begin(), marks.end());
  marks.erase(std::unique(marks.begin(), marks.end()), marks.end());
  std::vector<bool> taken(out.size(), false);
  for (int f : marks) {
    int best = -1;
    for (std::size_t i = 0; i < out.size(); ++i)
      if (!taken[i] && (best < 0 || std::abs(out[i] - f) < std::abs(out[static_cast<std::size_t>(best)] - f)))
        best = static_cast<int>(i);
    if (best < 0) {
      out.push_back(f);
      taken.push_back(true);
    } else {
      out[static_cast<std::size_t>(best)] = f;
      taken[static_cast<std::size_t>(best)] = true;
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

namespace {
// The mark of `frame` in the row, if any.
const FrameMark* mark_at(const FigureRow& row, int frame) {
  for (const FrameMark& m : row.marks)
    if (m.frame == frame) return &m;
  return nullptr;
}
}  // namespace

void validate_figure(const std::vector<FigureRow>& rows, const FigureOptions& options) {
  if (rows.empty()) fail("", "motions", "a figure needs at least one motion");
  if (options.keyframes < 1) fail("", "keyframes", "must be at least 1, got " + std::to_string(options.keyframes));
  if (options.keyframes > 64) fail("", "keyframes", "at most 64, got " + std::to_string(options.keyframes));
  if (options.panel.x < 16 || options.panel.y < 16 || options.panel.x > 4096 || options.panel.y > 4096)
    fail("", "size", "panel size must be between 16 and 4096 pixels, got " + std::to_string(options.panel.x) + "x" +
                         std::to_string(options.panel.y));
  if (options.width < 0 || options.width > 16384) fail("", "size", "figure width out of range");
  for (const auto& row : rows) validate_track(row.track);
}

FigureLayout layout_figure(const std::vector<FigureRow>& rows, const FigureOptions& options, const Font& font) {
  FigureLayout L;
  L.caption_px = kCaptionPx;
  L.label_px = kLabelPx;
  L.title_px = kTitlePx;
  int columns = 0;
  for (const auto& row : rows)
    columns = std::max(columns, static_cast<int>(row_keyframes(row, options.keyframes).size()));
  columns = std::max(columns, 1);

  glm::ivec2 panel = options.panel;
  int content_w = 0;
  std::vector<StripPlan> plans;
  if (options.mode == FigureMode::Grid) {
    if (options.width > 0) {
      const int pw = std::max((options.width - 2 * kMargin - kPanelGap * (columns - 1)) / columns, 16);
      panel = {pw, std::max(16, static_cast<int>(std::lround(pw * static_cast<double>(options.panel.y) / options.panel.x)))};
    }
    content_w = panel.x * columns + kPanelGap * (columns - 1);
  } else {
    float aspect = 1.2f;
    for (const auto& row : rows) {
      plans.push_back(plan_strip(row, options));
      aspect = std::max(aspect, plans.back().aspect);
    }
    content_w = options.width > 0 ? options.width - 2 * kMargin
                                  : std::min(static_cast<int>(std::lround(panel.y * aspect)), columns * panel.x);
    content_w = std::max(content_w, 64);
  }

  int y = kMargin;
  if (!options.title.empty()) {
    L.title = {kMargin, y, content_w, static_cast<int>(kTitlePx * kLineSpacing)};
    y += L.title.h + 8;
  }
  const int line_h = static_cast<int>(std::lround(kCaptionPx * kLineSpacing));
  const int label_h = options.frame_labels ? static_cast<int>(std::lround(kLabelPx * 1.6f)) : 0;
  for (const auto& row : rows) {
    auto lines = row.caption.empty() ? std::vector<std::string>{} : font.wrap(row.caption, kCaptionPx, content_w);
    if (lines.size() > 3) {  // long prompts: three lines, the last one elided
      std::string rest = lines[2];
      for (std::size_t i = 3; i < lines.size(); ++i) rest += " " + lines[i];
      lines.resize(3);
      lines[2] = font.elide(rest, kCaptionPx, content_w);
    }
    L.captions.push_back({kMargin, y, content_w, line_h * static_cast<int>(lines.size())});
    L.caption_lines.push_back(lines);
    y += L.captions.back().h + (lines.empty() ? 0 : 4);
    std::vector<Rect> panels;
    if (options.mode == FigureMode::Grid) {
      const int n = static_cast<int>(row_keyframes(row, options.keyframes).size());
      for (int c = 0; c < n; ++c) panels.push_back({kMargin + c * (panel.x + kPanelGap), y, panel.x, panel.y});
    } else {
      panels.push_back({kMargin, y, content_w, panel.y});
    }
    L.panels.push_back(panels);
    y += panel.y + label_h + kRowGap;
  }
  L.size = {content_w + 2 * kMargin, y - kRowGap + kMargin};
  return L;
}

Image render_figure(SceneRenderer& renderer, const std::vector<FigureRow>& rows, const FigureOptions& options,
                    const Font& font) {
  validate_figure(rows, options);
  const FigureLayout L = layout_figure(rows, options, font);
  Image figure(L.size.x, L.size.y, to_rgba8(kPaper));
  if (!options.title.empty()) font.draw(figure, options.title, L.title.x, L.title.y, kTitlePx, kInk);
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t i = 0; i < L.caption_lines[r].size(); ++i)
      font.draw(figure, L.caption_lines[r][i], L.captions[r].x,
                L.captions[r].y + static_cast<float>(i) * kCaptionPx * kLineSpacing, kCaptionPx, kInk);

  std::vector<MotionTrack> tracks;
  for (const auto& row : rows) {
    tracks.push_back(row.track);
    if (options.scene.contacts) ensure_contacts(tracks.back());
  }

  if (options.mode == FigureMode::Grid) {
    // One camera per panel, centred on its pose; one distance for the whole figure, so sizes compare.
    const glm::ivec2 panel_size(L.panels[0][0].w, L.panels[0][0].h);
    const float aspect = static_cast<float>(panel_size.x) / panel_size.y;
    std::vector<std::vector<Camera>> cameras(rows.size());
    float distance = 0.0f;
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const JointMotion& m = *tracks[r].motion;
      const auto frames = row_keyframes(rows[r], options.keyframes);
      float y_lo = 1e9f, y_hi = -1e9f;
      for (int f : frames)
        for (int j = 0; j < m.num_joints; ++j) {
          y_lo = std::min(y_lo, m.at(f, j).y);
          y_hi = std::max(y_hi, m.at(f, j).y);
        }
      y_lo = std::min(y_lo, options.scene.floor_y);
      for (int f : frames) {
        Camera cam;
        cam.set_preset(options.view);
        cam.fov_y = kFigureFov;
        auto pts = pose_points(m, f, tracks[r].offset);
        // Some floor around the feet, so the pool of floor shows before the panel fades out.
        const glm::vec3 root = pts[0];
        for (float dx : {-0.45f, 0.45f})
          for (float dz : {-0.45f, 0.45f}) pts.push_back({root.x + dx, options.scene.floor_y, root.z + dz});
        cam.frame_points(pts, aspect, 0.12f);
        cam.target.y = 0.5f * (y_lo + y_hi);  // a common height keeps the floor level across the row
        pts.push_back({pts[0].x, y_lo, pts[0].z});
        pts.push_back({pts[0].x, y_hi, pts[0].z});
        distance = std::max(distance, cam.fit_distance(pts, aspect, 0.12f));
        cameras[r].push_back(cam);
      }
    }
    RenderTarget target(panel_size);
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const auto frames = row_keyframes(rows[r], options.keyframes);
      for (std::size_t c = 0; c < frames.size(); ++c) {
        Camera cam = cameras[r][c];
        cam.distance = distance;
        cam.fit_clip_planes();
        SceneDraw scene = base_scene(options.scene.floor_y);
        scene.floor.center = {cam.target.x, options.scene.floor_y, cam.target.z};
        scene.floor.extent = 2.4f;  // a pool of floor under each pose, fading into the paper
        add_track_frame(scene, tracks[r], static_cast<float>(frames[c]), options.scene);
        const Rect& p = L.panels[r][c];
        figure.paste(render_image(renderer, target, scene, cam), p.x, p.y);
        const FrameMark* mark = mark_at(rows[r], frames[c]);
        if (mark) {  // a bar down the panel's left edge and the segment's label in its corner
          figure.fill_rect(p.x, p.y, 3, p.h, kMark);
          font.draw(figure, font.elide(mark->label, kLabelPx, static_cast<float>(p.w - 12)), p.x + 8.0f, p.y + 4.0f,
                    kLabelPx, kMark);
        }
        if (options.frame_labels)
          draw_centered(figure, font, time_label(frames[c], tracks[r].motion->fps), {p.x, p.y + p.h + 3, p.w, 16},
                        kLabelPx, mark ? kMark : kMuted);
      }
    }
    return figure;
  }

  // Strip: the key frames on one floor, early ones pale and later ones darker.
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const MotionTrack& track = tracks[r];
    const JointMotion& m = *track.motion;
    const StripPlan plan = plan_strip(rows[r], options);
    const Rect& p = L.panels[r][0];
    const float aspect = static_cast<float>(p.w) / p.h;
    Camera cam;
    cam.set_preset(options.view);
    cam.fov_y = kFigureFov;
    cam.yaw = plan.yaw;
    cam.pitch = std::min(cam.pitch, 0.22f);
    std::vector<glm::vec3> pts;
    for (std::size_t i = 0; i < plan.frames.size(); ++i) {
      auto pose = pose_points(m, plan.frames[i], track.offset + plan.offsets[i]);
      for (const auto& q : pose) {
        pts.push_back(q);
        pts.push_back({q.x, options.scene.floor_y, q.z});
      }
    }
    cam.frame_points(pts, aspect, 0.06f);
    SceneDraw scene = base_scene(options.scene.floor_y);
    scene.floor.center = {cam.target.x, options.scene.floor_y, cam.target.z};
    float reach = 0.0f;  // the floor must reach past the outermost pose before it fades
    for (const auto& q : pts) reach = std::max(reach, glm::distance(glm::vec2(q.x, q.z), glm::vec2(cam.target.x, cam.target.z)));
    scene.floor.extent = std::max(3.0f, (reach + 0.8f) / 0.6f);
    if (options.scene.trajectory && !plan.spread) {
      std::vector<glm::vec3> path;
      for (int t = 0; t < m.num_frames; ++t) path.push_back(m.at(t, 0) + track.offset);
      add_floor_path(scene, path, 0.024f, {0.24f, 0.26f, 0.30f, 0.25f}, {0.24f, 0.26f, 0.30f, 0.75f},
                     options.scene.floor_y);
    }
    const int n = static_cast<int>(plan.frames.size());
    for (int i = 0; i < n; ++i) {
      const float t = n > 1 ? static_cast<float>(i) / (n - 1) : 1.0f;
      PoseStyle style = options.scene.pose;
      style.offset = track.offset + plan.offsets[i];
      style.lighten = 0.55f * (1.0f - t);
      style.darken = 0.22f * t;
      const auto pose = pose_points(m, plan.frames[i], glm::vec3(0.0f));
      if (options.scene.shadow) add_blob_shadow(scene, *track.skeleton, pose.data(), style.offset, options.scene.floor_y);
      add_pose(scene, *track.skeleton, pose.data(), style);
    }
    RenderTarget target({p.w, p.h});
    figure.paste(render_image(renderer, target, scene, cam), p.x, p.y);
    if (options.frame_labels) {
      float free_from = -1e9f;  // labels that would overlap the previous one are left out
      for (int i = 0; i < n; ++i) {
        glm::vec2 px;
        const glm::vec3 root = m.at(plan.frames[i], 0) + track.offset + plan.offsets[i];
        if (!project_to_pixel(cam, {root.x, options.scene.floor_y, root.z}, p.w, p.h, px)) continue;
        const FrameMark* mark = mark_at(rows[r], plan.frames[i]);
        const std::string label = mark ? mark->label : time_label(plan.frames[i], m.fps);
        const float w = font.measure(label, kLabelPx);
        const float left = p.x + px.x - w * 0.5f;
        if (left < free_from && !mark) continue;
        if (mark) figure.fill_rect(static_cast<int>(p.x + px.x) - 1, p.y + p.h - 10, 3, 10, kMark);
        font.draw(figure, label, left, static_cast<float>(p.y + p.h + 3), kLabelPx, mark ? kMark : kMuted);
        free_from = left + w + 8.0f;
      }
    }
  }
  return figure;
}

}  // namespace t2m::render
