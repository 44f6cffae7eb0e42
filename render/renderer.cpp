#include "render/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <glm/geometric.hpp>

#include "render/context.h"
#include "render/gl.h"
#include "render/shader.h"

namespace t2m::render {
namespace {

// llvmpipe pays per triangle (and four times over with 4x MSAA), so each body part gets the mesh it
// needs: spheres with few slices when small on screen, bones as open cylinders when their ends sit
// inside the joint spheres, full capsules only when the caps would show.
constexpr int kCapsuleSlices = 14;     // around a capsule with visible caps
constexpr int kCapsuleStacks = 4;      // per hemisphere
constexpr int kCylinderSlices = 10;    // the silhouette is straight: slices only shape the shading
constexpr int kCoarseSphereSlices = 10, kCoarseSphereStacks = 5;
constexpr int kFineSphereSlices = 20, kFineSphereStacks = 10;
constexpr float kFineSpherePixels = 9.0f;  // projected radius from which a sphere gets the fine mesh

struct CapsuleVertex {
  glm::vec3 dir;
  float end;
};

struct Ring {
  float latitude;  // -pi/2 (the a-pole) .. pi/2 (the b-pole)
  float end;       // 0: around end a, 1: around end b
};

struct MeshRange {
  std::size_t first_index = 0;
  GLsizei count = 0;
};

// Appends rings of unit directions in the capsule frame (y along the axis), joined by triangles wound
// counter-clockwise seen from outside (the bodies are drawn with back faces culled); rings at a pole
// are joined by one triangle per slice instead of two.
MeshRange add_rings(std::vector<CapsuleVertex>& vertices, std::vector<unsigned>& indices,
                    const std::vector<Ring>& rings, int slices) {
  const float pi = static_cast<float>(M_PI);
  MeshRange range{indices.size(), 0};
  const unsigned base = static_cast<unsigned>(vertices.size());
  for (const Ring& ring : rings)
    for (int k = 0; k <= slices; ++k) {
      const float lon = 2.0f * pi * k / slices;
      vertices.push_back({{std::cos(ring.latitude) * std::cos(lon), std::sin(ring.latitude),
                           std::cos(ring.latitude) * std::sin(lon)},
                          ring.end});
    }
  const unsigned row = static_cast<unsigned>(slices + 1);
  auto is_pole = [&](std::size_t r) { return std::abs(std::abs(rings[r].latitude) - pi / 2) < 1e-4f; };
  for (std::size_t r = 0; r + 1 < rings.size(); ++r)
    for (int k = 0; k < slices; ++k) {
      const unsigned a = base + static_cast<unsigned>(r) * row + k, b = a + 1, c = a + row, d = c + 1;
      if (!is_pole(r)) indices.insert(indices.end(), {a, c, b});
      if (!is_pole(r + 1)) indices.insert(indices.end(), {b, c, d});
    }
  range.count = static_cast<GLsizei>(indices.size() - range.first_index);
  return range;
}

// A unit capsule: the a-hemisphere, then the b-hemisphere; the two equator rings (end 0 and end 1)
// make the cylinder, so any bone length uses the same mesh.
std::vector<Ring> capsule_rings() {
  const float pi = static_cast<float>(M_PI);
  std::vector<Ring> rings;
  for (int s = 0; s <= kCapsuleStacks; ++s) rings.push_back({-pi / 2 + pi / 2 * s / kCapsuleStacks, 0.0f});
  for (int s = 0; s <= kCapsuleStacks; ++s) rings.push_back({pi / 2 * s / kCapsuleStacks, 1.0f});
  return rings;
}

std::vector<Ring> sphere_rings(int stacks) {
  const float pi = static_cast<float>(M_PI);
  std::vector<Ring> rings;
  for (int s = 0; s <= stacks; ++s) rings.push_back({-pi / 2 + pi * s / stacks, 0.0f});
  return rings;
}

void float_attrib(GLuint index, int size, std::size_t stride, std::size_t offset, bool instanced) {
  glEnableVertexAttribArray(index);
  glVertexAttribPointer(index, size, GL_FLOAT, GL_FALSE, static_cast<GLsizei>(stride),
                        reinterpret_cast<const void*>(offset));
  glVertexAttribDivisor(index, instanced ? 1 : 0);
}

template <typename T>
void upload(GLuint buffer, const std::vector<T>& data) {
  glBindBuffer(GL_ARRAY_BUFFER, buffer);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(T)), data.data(), GL_STREAM_DRAW);
}

}  // namespace

struct SceneRenderer::Impl {
  ShaderProgram body{"body.vert", "body.frag"};
  ShaderProgram floor{"floor.vert", "floor.frag"};
  ShaderProgram disc{"disc.vert", "disc.frag"};
  ShaderProgram ribbon{"ribbon.vert", "ribbon.frag"};
  GLuint capsule_vao = 0, capsule_vbo = 0, capsule_ibo = 0, capsule_instances = 0;
  MeshRange capsule_mesh, cylinder_mesh, coarse_sphere_mesh, fine_sphere_mesh;
  // Per-frame scratch: the instances regrouped by mesh (kept to reuse their storage).
  std::vector<Capsule> grouped;
  std::vector<Capsule> groups[4];
  GLuint quad_vbo = 0;
  GLuint floor_vao = 0;
  GLuint disc_vao = 0, disc_instances = 0;
  GLuint ribbon_vao = 0, ribbon_vbo = 0;

  Impl() {
    std::vector<CapsuleVertex> vertices;
    std::vector<unsigned> indices;
    capsule_mesh = add_rings(vertices, indices, capsule_rings(), kCapsuleSlices);
    cylinder_mesh = add_rings(vertices, indices, {{0.0f, 0.0f}, {0.0f, 1.0f}}, kCylinderSlices);
    coarse_sphere_mesh = add_rings(vertices, indices, sphere_rings(kCoarseSphereStacks), kCoarseSphereSlices);
    fine_sphere_mesh = add_rings(vertices, indices, sphere_rings(kFineSphereStacks), kFineSphereSlices);

    glGenVertexArrays(1, &capsule_vao);
    glBindVertexArray(capsule_vao);
    glGenBuffers(1, &capsule_vbo);
    glBindBuffer(GL_ARRAY_BUFFER, capsule_vbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(CapsuleVertex)), vertices.data(),
                 GL_STATIC_DRAW);
    float_attrib(0, 3, sizeof(CapsuleVertex), offsetof(CapsuleVertex, dir), false);
    float_attrib(1, 1, sizeof(CapsuleVertex), offsetof(CapsuleVertex, end), false);
    glGenBuffers(1, &capsule_ibo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, capsule_ibo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(indices.size() * sizeof(unsigned)),
                 indices.data(), GL_STATIC_DRAW);
    glGenBuffers(1, &capsule_instances);
    point_instances(0);

    const float quad[] = {-1, -1, 1, -1, 1, 1, -1, -1, 1, 1, -1, 1};
    glGenBuffers(1, &quad_vbo);
    glBindBuffer(GL_ARRAY_BUFFER, quad_vbo);
    glBufferData(GL_ARRAY_BUFFER, sizeof(quad), quad, GL_STATIC_DRAW);

    glGenVertexArrays(1, &floor_vao);
    glBindVertexArray(floor_vao);
    glBindBuffer(GL_ARRAY_BUFFER, quad_vbo);
    float_attrib(0, 2, 2 * sizeof(float), 0, false);

    glGenVertexArrays(1, &disc_vao);
    glBindVertexArray(disc_vao);
    glBindBuffer(GL_ARRAY_BUFFER, quad_vbo);
    float_attrib(0, 2, 2 * sizeof(float), 0, false);
    glGenBuffers(1, &disc_instances);
    glBindBuffer(GL_ARRAY_BUFFER, disc_instances);
    float_attrib(1, 4, sizeof(Disc), offsetof(Disc, center), true);  // centre + radius
    float_attrib(2, 4, sizeof(Disc), offsetof(Disc, color), true);
    float_attrib(3, 4, sizeof(Disc), offsetof(Disc, softness), true);

    glGenVertexArrays(1, &ribbon_vao);
    glBindVertexArray(ribbon_vao);
    glGenBuffers(1, &ribbon_vbo);
    glBindBuffer(GL_ARRAY_BUFFER, ribbon_vbo);
    float_attrib(0, 3, sizeof(RibbonVertex), offsetof(RibbonVertex, position), false);
    float_attrib(1, 4, sizeof(RibbonVertex), offsetof(RibbonVertex, color), false);
    glBindVertexArray(0);
    check_gl("building the scene meshes");
  }

  ~Impl() {
    const GLuint vaos[] = {capsule_vao, floor_vao, disc_vao, ribbon_vao};
    glDeleteVertexArrays(4, vaos);
    const GLuint buffers[] = {capsule_vbo, capsule_ibo, capsule_instances, quad_vbo, disc_instances, ribbon_vbo};
    glDeleteBuffers(6, buffers);
  }

  void point_instances(std::size_t first) {
    const std::size_t base = first * sizeof(Capsule);
    glBindBuffer(GL_ARRAY_BUFFER, capsule_instances);
    float_attrib(2, 4, sizeof(Capsule), base + offsetof(Capsule, a), true);  // a + radius
    float_attrib(3, 4, sizeof(Capsule), base + offsetof(Capsule, b), true);  // b + open_ends
    float_attrib(4, 4, sizeof(Capsule), base + offsetof(Capsule, color), true);
  }

  // Sorts the instances by mesh (spheres small and large on screen, open bones, capped bones), uploads
  // them once and draws each group instanced. `pixels_per_metre` is the scale at unit view depth.
  void draw_capsules(const std::vector<Capsule>& capsules, glm::vec3 eye, glm::vec3 forward, float pixels_per_metre) {
    if (capsules.empty()) return;
    for (auto& g : groups) g.clear();
    for (const Capsule& c : capsules) {
      int group;
      if (c.a == c.b) {
        const float depth = glm::dot(c.a - eye, forward);
        const bool small = depth > 1e-3f && c.radius * pixels_per_metre / depth < kFineSpherePixels;
        group = small ? 0 : 1;
      } else {
        group = c.open_ends > 0.5f ? 2 : 3;
      }
      groups[group].push_back(c);
    }
    grouped.clear();
    for (const auto& g : groups) grouped.insert(grouped.end(), g.begin(), g.end());
    glBindVertexArray(capsule_vao);
    upload(capsule_instances, grouped);
    const MeshRange* meshes[4] = {&coarse_sphere_mesh, &fine_sphere_mesh, &cylinder_mesh, &capsule_mesh};
    std::size_t first = 0;
    for (int g = 0; g < 4; ++g) {
      const std::size_t n = groups[g].size();
      if (n == 0) continue;
      point_instances(first);
      glDrawElementsInstanced(GL_TRIANGLES, meshes[g]->count, GL_UNSIGNED_INT,
                              reinterpret_cast<const void*>(meshes[g]->first_index * sizeof(unsigned)),
                              static_cast<GLsizei>(n));
      first += n;
    }
  }
};

SceneRenderer::SceneRenderer() : impl_(std::make_unique<Impl>()) {}
SceneRenderer::~SceneRenderer() = default;

void SceneRenderer::draw(const SceneDraw& scene, const Camera& camera, glm::ivec2 viewport) {
  Impl& r = *impl_;
  const float aspect = static_cast<float>(viewport.x) / static_cast<float>(std::max(viewport.y, 1));
  const glm::mat4 view_proj = camera.projection(aspect) * camera.view();
  const glm::vec3 eye = camera.eye();

  GLint vp[4] = {0, 0, viewport.x, viewport.y};
  glGetIntegerv(GL_VIEWPORT, vp);
  const glm::vec4 gl_viewport(vp[0], vp[1], vp[2], vp[3]);
  const float vignette = scene.floor.vignette;
  glClearColor(scene.background.r, scene.background.g, scene.background.b, scene.background.a);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glDisable(GL_CULL_FACE);
  glDisable(GL_BLEND);

  if (scene.floor.visible) {
    const FloorStyle& f = scene.floor;
    r.floor.use();
    r.floor.set("u_view_proj", view_proj);
    r.floor.set("u_viewport", gl_viewport);
    r.floor.set("u_vignette", vignette);
    r.floor.set("u_center", f.center);
    r.floor.set("u_extent", f.extent);
    r.floor.set("u_tile", f.tile);
    r.floor.set("u_line_every", f.line_every);
    r.floor.set("u_light", f.light);
    r.floor.set("u_dark", f.dark);
    r.floor.set("u_line", f.line);
    r.floor.set("u_background", glm::vec3(scene.background));
    r.floor.set("u_eye", eye);
    glBindVertexArray(r.floor_vao);
    glDrawArrays(GL_TRIANGLES, 0, 6);
  }

  // Floor decals: blended, depth-tested against the floor but not written, so bodies still cover them.
  glEnable(GL_BLEND);
  glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  glDepthMask(GL_FALSE);
  if (!scene.ribbons.empty()) {
    r.ribbon.use();
    r.ribbon.set("u_view_proj", view_proj);
    r.ribbon.set("u_viewport", gl_viewport);
    r.ribbon.set("u_vignette", vignette);
    r.ribbon.set("u_center", scene.floor.center);
    r.ribbon.set("u_extent", scene.floor.visible ? scene.floor.extent : 1e6f);
    glBindVertexArray(r.ribbon_vao);
    upload(r.ribbon_vbo, scene.ribbons);
    glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(scene.ribbons.size()));
  }
  if (!scene.discs.empty()) {
    r.disc.use();
    r.disc.set("u_view_proj", view_proj);
    r.disc.set("u_viewport", gl_viewport);
    r.disc.set("u_vignette", vignette);
    r.disc.set("u_center", scene.floor.center);
    r.disc.set("u_extent", scene.floor.visible ? scene.floor.extent : 1e6f);
    glBindVertexArray(r.disc_vao);
    upload(r.disc_instances, scene.discs);
    glDrawArraysInstanced(GL_TRIANGLES, 0, 6, static_cast<GLsizei>(scene.discs.size()));
  }
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);

  // Light rig fixed to the camera, so every view is lit the same way.
  const glm::vec3 cam_r = camera.right(), cam_u = camera.up(), cam_f = camera.forward();
  r.body.use();
  r.body.set("u_view_proj", view_proj);
  r.body.set("u_eye", eye);
  r.body.set("u_light_dir", glm::normalize(-0.45f * cam_r + 0.8f * cam_u - 0.55f * cam_f + glm::vec3(0, 0.3f, 0)));
  r.body.set("u_fill_dir", glm::normalize(0.8f * cam_r + 0.1f * cam_u - 0.5f * cam_f));
  r.body.set("u_floor_y", scene.floor.center.y);
  // Every body mesh is closed (open cylinders end inside spheres): back faces never show.
  glEnable(GL_CULL_FACE);
  glCullFace(GL_BACK);
  glFrontFace(GL_CCW);
  const float pixels_per_metre =
      static_cast<float>(vp[3]) / (2.0f * std::tan(camera.fov_y * 0.5f));
  r.draw_capsules(scene.capsules, eye, cam_f, pixels_per_metre);
  if (!scene.ghosts.empty()) {
    glEnable(GL_BLEND);
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    r.draw_capsules(scene.ghosts, eye, cam_f, pixels_per_metre);
    glDisable(GL_BLEND);
  }
  glDisable(GL_CULL_FACE);
  glBindVertexArray(0);
  check_gl("drawing the scene");
}

Image render_image(SceneRenderer& renderer, RenderTarget& target, const SceneDraw& scene, const Camera& camera) {
  target.bind();
  renderer.draw(scene, camera, target.size());
  return target.read();
}

}  // namespace t2m::render
