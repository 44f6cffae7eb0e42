// An orbit camera (target, yaw, pitch, distance) with pan, zoom, root following, view presets and
// framing that fits a set of points. Pure math: no GL, unit-tested on its own.
#pragma once

#include <string>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

namespace t2m::render {

enum class ViewPreset { Front, Side, Top, ThreeQuarter };

// Parses "front", "side", "top", "three-quarter"; throws t2m::Error otherwise.
ViewPreset view_preset_from_name(const std::string& name, const std::string& field = "view");

struct Camera {
  glm::vec3 target{0.0f, 0.9f, 0.0f};
  float yaw = 0.0f;      // radians about +Y; 0 looks along -Z (at a body that faces +Z)
  float pitch = 0.25f;   // radians above the horizon
  float distance = 4.0f; // metres from the target
  float fov_y = 0.6f;    // vertical field of view, radians
  float near_plane = 0.05f;
  float far_plane = 100.0f;

  glm::vec3 eye() const;
  glm::vec3 forward() const;  // unit, from the eye towards the target
  glm::vec3 right() const;    // unit, horizontal
  glm::vec3 up() const;       // unit, completes the frame
  glm::mat4 view() const;
  glm::mat4 projection(float aspect) const;

  // Mouse-style controls.
  void orbit(float d_yaw, float d_pitch);          // pitch clamped to (-89°, 89°)
  void pan(float dx, float dy);                    // along right/up, in units of the distance
  void zoom(float factor);                         // distance *= factor, clamped
  // Moves the target's horizontal position to the root's (keeps the height), for following a body.
  void follow(const glm::vec3& root, float smoothing = 0.0f);
  void set_preset(ViewPreset preset);

  // Keeps the orientation and field of view; chooses target and distance so every point is inside
  // the view at `aspect` with `margin` (fraction of the half-extent) to spare.
  void frame_points(const std::vector<glm::vec3>& points, float aspect, float margin = 0.08f);
  // The smallest distance at which every point is in view with the current target and orientation.
  float fit_distance(const std::vector<glm::vec3>& points, float aspect, float margin = 0.08f) const;
  // Near and far planes that suit the current distance.
  void fit_clip_planes();
};

// Projects a world point to pixel coordinates (x right, y down) of a width x height viewport;
// returns false when the point is behind the camera.
bool project_to_pixel(const Camera& camera, const glm::vec3& world, int width, int height, glm::vec2& pixel);

}  // namespace t2m::render
