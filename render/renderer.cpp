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

constexpr int kSlices = 14;   // around a capsule (llvmpipe pays per vertex: keep it lean)
constexpr int kStacks = 4;    // per hemisphere

struct CapsuleVertex {
  glm::vec3 dir;
  float end;
};

// A unit capsule as rings from the a-pole to the b-pole; the two equator rings (end 0 and end 1)
// make the cylinder, so any bone length uses the same mesh.
void build_capsule(std::vector<CapsuleVertex>& vertices, std::vector<unsigned>& indices) {
  const float pi = static_cast<float>(M_PI);
  int rings = 0;
  for (int half = 0; half < 2; ++half) {
    for (int s = 0; s <= kStacks; ++s) {
      // half 0: latitude -90..0 (end a); half 1: 0..90 (end b)
      const float lat = half == 0 ? -pi / 2 + pi / 2 * s / kStacks : pi / 2 * s / kStacks;
      for (int k = 0; k <= kSlices; ++k) {
        const float lon = 2.0f * pi * k / kSlices;
        vertices.push_back({{std::cos(lat) * std::cos(lon), std::sin(lat), std::cos(lat) * std::sin(lon)},
                            static_cast<float>(half)});
      }
      ++rings;
    }
  }
  const int row = kSlices + 1;
  for (int r = 0; r + 1 < rings; ++r)
    for (int k = 0; k < kSlices; ++k) {
      const unsigned a = r * row + k, b = a + 1, c = a + row, d = c + 1;
      indices.insert(indices.end(), {a, c, b, b, c, d});
    }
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
  GLsizei capsule_index_count = 0;
  GLuint quad_vbo = 0;
  GLuint floor_vao = 0;
  GLuint disc_vao = 0, disc_instances = 0;
  GLuint ribbon_vao = 0, ribbon_vbo = 0;

  Impl() {
    std::vector<CapsuleVertex> vertices;
    std::vector<unsigned> indices;
    build_capsule(vertices, indices);
    capsule_index_count = static_cast<GLsizei>(indices.size());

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
    glBindBuffer(GL_ARRAY_BUFFER, capsule_instances);
    float_attrib(2, 4, sizeof(Capsule), offsetof(Capsule, a), true);  // a + radius
    float_attrib(3, 4, sizeof(Capsule), offsetof(Capsule, b), true);  // b + pad
    float_attrib(4, 4, sizeof(Capsule), offsetof(Capsule, color), true);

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

  void draw_capsules(const std::vector<Capsule>& capsules) {
    if (capsules.empty()) return;
    glBindVertexArray(capsule_vao);
    upload(capsule_instances, capsules);
    glDrawElementsInstanced(GL_TRIANGLES, capsule_index_count, GL_UNSIGNED_INT, nullptr,
                            static_cast<GLsizei>(capsules.size()));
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
  r.draw_capsules(scene.capsules);
  if (!scene.ghosts.empty()) {
    glEnable(GL_BLEND);
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    r.draw_capsules(scene.ghosts);
    glDisable(GL_BLEND);
  }
  glBindVertexArray(0);
  check_gl("drawing the scene");
}

Image render_image(SceneRenderer& renderer, RenderTarget& target, const SceneDraw& scene, const Camera& camera) {
  target.bind();
  renderer.draw(scene, camera, target.size());
  return target.read();
}

}  // namespace t2m::render
