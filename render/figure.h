// Key-frame figures in the style of the paper's Figure 1: one row per motion (a sample or a prompt)
// under its caption, K evenly spaced key frames per row, each panel framed on its pose at one
// scale for the whole figure; or a strip mode with the key frames on one floor, later ones darker.
#pragma once

#include <string>
#include <vector>

#include <glm/vec2.hpp>

#include "render/camera.h"
#include "render/image.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "render/text.h"

namespace t2m::render {

enum class FigureMode { Grid, Strip };
// "grid" | "strip"; throws t2m::Error naming `field` otherwise.
FigureMode figure_mode_from_name(const std::string& name, const std::string& field = "mode");

// A frame to show and mark in a row: where a timeline's segment starts.
struct FrameMark {
  int frame = 0;
  std::string label;  // e.g. "2 turns left"
};

struct FigureRow {
  MotionTrack track;
  std::string caption;            // the prompt, or the file name
  std::vector<FrameMark> marks = {};  // each becomes one of the row's key frames, drawn marked
};

struct FigureOptions {
  FigureMode mode = FigureMode::Grid;
  int keyframes = 8;
  glm::ivec2 panel{220, 280};     // grid panel size; strip: the row's height is panel.y
  int width = 0;                  // whole figure width; 0: from the panels
  ViewPreset view = ViewPreset::ThreeQuarter;
  bool frame_labels = true;       // the time under each key frame
  std::string title;              // optional line above everything
  SceneOptions scene;             // trajectory/shadow/contacts switches and pose style
};

// K frame indices spread evenly over [0, F-1], first and last included (K is capped at F).
std::vector<int> keyframe_indices(int num_frames, int keyframes);
// The key frames of a row: keyframe_indices, with each mark's frame (inside the motion) taking the
// place of the nearest key frame not yet taken by a mark (more marks than key frames: every mark,
// ascending). Sorted, without repeats.
std::vector<int> row_keyframes(const FigureRow& row, int keyframes);

struct Rect {
  int x = 0, y = 0, w = 0, h = 0;
};

// Where everything goes, computed without GL (and unit-tested).
struct FigureLayout {
  glm::ivec2 size{0, 0};
  std::vector<std::vector<Rect>> panels;     // [row][column]
  std::vector<Rect> captions;                // one per row
  std::vector<std::vector<std::string>> caption_lines;
  Rect title;
  float caption_px = 0.0f, label_px = 0.0f, title_px = 0.0f;
};

FigureLayout layout_figure(const std::vector<FigureRow>& rows, const FigureOptions& options, const Font& font);

// Checks the rows and options (non-empty, keyframes >= 1, panel size > 0, each track drawable);
// throws t2m::Error naming the motion.
void validate_figure(const std::vector<FigureRow>& rows, const FigureOptions& options);

// Renders the figure with the current context's renderer; `font` draws the captions.
Image render_figure(SceneRenderer& renderer, const std::vector<FigureRow>& rows, const FigureOptions& options,
                    const Font& font);

}  // namespace t2m::render
