// Draws a SceneDraw with OpenGL 3.3 core into the bound framebuffer: the floor, the floor decals
// (shadows, trajectories, contact markers), the instanced bodies and the translucent ghosts.
// Needs a current context with GL loaded (render/context.h); knows nothing of windows or OSMesa.
#pragma once

#include <memory>

#include <glm/vec2.hpp>

#include "render/camera.h"
#include "render/image.h"
#include "render/render_target.h"
#include "render/scene.h"

namespace t2m::render {

class SceneRenderer {
 public:
  SceneRenderer();  // compiles the shaders and builds the meshes in the current context
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  // Clears the current viewport (scissored region) to the background and draws the scene.
  // `viewport` is the pixel size of that viewport, for the aspect ratio.
  void draw(const SceneDraw& scene, const Camera& camera, glm::ivec2 viewport);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Draws into the whole target and reads it back.
Image render_image(SceneRenderer& renderer, RenderTarget& target, const SceneDraw& scene, const Camera& camera);

}  // namespace t2m::render
