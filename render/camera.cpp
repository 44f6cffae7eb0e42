#include "render/camera.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/gtc/matrix_transform.hpp>

#include "skeleton/error.h"

namespace t2m::render {
namespace {
constexpr float kMaxPitch = 1.5533f;  // 89 degrees: the view matrix degenerates at the pole
constexpr float kMinDistance = 0.1f;
constexpr float kMaxDistance = 80.0f;
}  // namespace

ViewPreset view_preset_from_name(const std::string& name, const std::string& field) {
  if (name == "front") return ViewPreset::Front;
  if (name == "side") return ViewPreset::Side;
  if (name == "top") return ViewPreset::Top;
  if (name == "three-quarter" || name == "3/4") return ViewPreset::ThreeQuarter;
  fail("", field, "unknown view '" + name + "' (expected front, side, top or three-quarter)");
}

glm::vec3 Camera::forward() const {
  // yaw 0, pitch 0: looking along -Z. Positive pitch lifts the eye, so the view tilts down.
  return glm::vec3(-std::sin(yaw) * std::cos(pitch), -std::sin(pitch), -std::cos(yaw) * std::cos(pitch));
}

glm::vec3 Camera::right() const { return glm::vec3(std::cos(yaw), 0.0f, -std::sin(yaw)); }
glm::vec3 Camera::up() const { return glm::cross(right(), forward()); }
glm::vec3 Camera::eye() const { return target - forward() * distance; }
glm::mat4 Camera::view() const { return glm::lookAt(eye(), target, up()); }

glm::mat4 Camera::projection(float aspect) const {
  return glm::perspective(fov_y, std::max(aspect, 1e-3f), near_plane, far_plane);
}

void Camera::orbit(float d_yaw, float d_pitch) {
  yaw = std::remainder(yaw + d_yaw, 2.0f * static_cast<float>(M_PI));
  pitch = std::clamp(pitch + d_pitch, -kMaxPitch, kMaxPitch);
}

void Camera::pan(float dx, float dy) { target += (right() * dx + up() * dy) * distance; }

void Camera::zoom(float factor) {
  if (!(factor > 0.0f)) return;
  distance = std::clamp(distance * factor, kMinDistance, kMaxDistance);
}

void Camera::follow(const glm::vec3& root, float smoothing) {
  const float keep = std::clamp(smoothing, 0.0f, 1.0f);
  target.x = keep * target.x + (1.0f - keep) * root.x;
  target.z = keep * target.z + (1.0f - keep) * root.z;
}

void Camera::set_preset(ViewPreset preset) {
  switch (preset) {
    case ViewPreset::Front: yaw = 0.0f; pitch = 0.12f; break;
    case ViewPreset::Side: yaw = static_cast<float>(M_PI) / 2.0f; pitch = 0.12f; break;  // from +X
    case ViewPreset::Top: yaw = 0.0f; pitch = 1.45f; break;  // nearly straight down, keeps "up" stable
    case ViewPreset::ThreeQuarter: yaw = 0.55f; pitch = 0.32f; break;
  }
}

void Camera::frame_points(const std::vector<glm::vec3>& points, float aspect, float margin) {
  if (points.empty()) return;
  const glm::vec3 f = forward(), r = right(), u = up();
  const float ty = std::tan(fov_y * 0.5f) / (1.0f + margin);
  const float tx = ty * std::max(aspect, 1e-3f);
  // Exact tight framing: with the eye at c + a r + b u - d f, a point with camera-plane coordinates
  // (x, y) and depth z (relative to c) is in view when |x - a| <= (z + d) tx and |y - b| <= (z + d) ty.
  // Per axis that gives d >= (A + B) / (2 tx) with a = (A - B) / 2, where A = max(x - z tx) and
  // B = max(-x - z tx); the larger of the two axes' distances wins and both stay centred.
  glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
  for (const auto& p : points) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  const glm::vec3 c = (lo + hi) * 0.5f;
  float A = -1e30f, B = -1e30f, C = -1e30f, D = -1e30f;
  for (const auto& p : points) {
    const glm::vec3 d = p - c;
    const float x = glm::dot(d, r), y = glm::dot(d, u), z = glm::dot(d, f);
    A = std::max(A, x - z * tx);
    B = std::max(B, -x - z * tx);
    C = std::max(C, y - z * ty);
    D = std::max(D, -y - z * ty);
  }
  const float dx = (A + B) / (2.0f * tx), dy = (C + D) / (2.0f * ty);
  target = c + r * ((A - B) * 0.5f) + u * ((C - D) * 0.5f);
  distance = std::clamp(std::max(dx, dy), kMinDistance, kMaxDistance);
  fit_clip_planes();
}

float Camera::fit_distance(const std::vector<glm::vec3>& points, float aspect, float margin) const {
  const glm::vec3 f = forward(), r = right(), u = up();
  const float tan_y = std::tan(fov_y * 0.5f) / (1.0f + margin);
  const float tan_x = tan_y * std::max(aspect, 1e-3f);
  float needed = kMinDistance;
  for (const auto& p : points) {
    const glm::vec3 d = p - target;
    const float x = glm::dot(d, r), y = glm::dot(d, u), z = glm::dot(d, f);
    needed = std::max(needed, std::abs(x) / tan_x - z);
    needed = std::max(needed, std::abs(y) / tan_y - z);
  }
  return std::min(needed, kMaxDistance);
}

void Camera::fit_clip_planes() {
  near_plane = std::max(0.01f, distance * 0.02f);
  far_plane = distance * 20.0f + 40.0f;
}

bool project_to_pixel(const Camera& camera, const glm::vec3& world, int width, int height, glm::vec2& pixel) {
  const glm::vec4 clip = camera.projection(static_cast<float>(width) / height) * camera.view() * glm::vec4(world, 1.0f);
  if (clip.w <= 1e-6f) return false;
  const glm::vec3 ndc = glm::vec3(clip) / clip.w;
  pixel = {(ndc.x * 0.5f + 0.5f) * width, (1.0f - (ndc.y * 0.5f + 0.5f)) * height};
  return true;
}

}  // namespace t2m::render
