// Frame-by-frame rendering of one or several motions on one shared clock: side by side in a
// labelled grid or overlaid in one scene, the camera following the roots or framing the whole
// motion. Produces images for a PNG frame sequence or a GIF (render/gif.h).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <glm/vec2.hpp>

#include "render/camera.h"
#include "render/figure.h"
#include "render/image.h"
#include "render/render_target.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "render/text.h"

namespace t2m::render {

enum class Arrangement { Grid, Overlay };
// "grid" | "overlay"; throws t2m::Error naming `field` otherwise.
Arrangement arrangement_from_name(const std::string& name, const std::string& field = "layout");

struct AnimationOptions {
  glm::ivec2 size{640, 480};
  Arrangement arrangement = Arrangement::Grid;
  ViewPreset view = ViewPreset::ThreeQuarter;
  bool follow = true;        // follow each root; false: frame the whole motion once
  bool labels = true;        // each cell's label and the clock
  SceneOptions scene;
};

// Cells of a near-square grid for n panels filling `size` (row-major, top-left first).
std::vector<Rect> grid_cells(int n, glm::ivec2 size);

// Checks the size (1..8192 per side) and the tracks; throws t2m::Error.
void validate_animation(const std::vector<MotionTrack>& tracks, const AnimationOptions& options);

class Animator {
 public:
  // `font` may be null when labels are off.
  Animator(SceneRenderer& renderer, std::vector<MotionTrack> tracks, const AnimationOptions& options,
           const Font* font);
  int num_frames() const { return num_frames_; }  // of the longest motion, at fps()
  float fps() const { return fps_; }
  // Frame `frame` of the shared clock (shorter motions hold their last pose).
  Image render(int frame);
  // The camera of cell `cell` at `frame` (exposed for tests that project joints).
  Camera camera(int cell, int frame) const;
  const std::vector<Rect>& cells() const { return cells_; }

 private:
  float track_frame(const MotionTrack& track, int frame) const;
  SceneRenderer& renderer_;
  std::vector<MotionTrack> tracks_;
  AnimationOptions options_;
  const Font* font_;
  std::vector<Rect> cells_;
  std::vector<Camera> base_cameras_;  // per cell: orientation, distance, fixed target
  int num_frames_ = 0;
  float fps_ = 20.0f;
  RenderTarget target_;
};

// Writes frame_0000.png ... into `dir` (created if missing); returns the number written.
int write_frame_sequence(const std::filesystem::path& dir, Animator& animator);
// All frames in memory (for GIFs).
std::vector<Image> render_all_frames(Animator& animator);

}  // namespace t2m::render
