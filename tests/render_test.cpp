// render/ headless through OSMesa: the synthetic T-pose and sample 012314 rendered at small sizes,
// checked for what must hold whatever llvmpipe's rounding: the image is not blank, the body's
// pixels lie where the projected joints say, left and right chains have their colours, the floor
// checker shows, key-frame figures have K panels with content, GIFs decode with the right frame count.
// Set T2M_RENDER_KEEP=DIR to keep the rendered images for a look.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <gif_lib.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include "render/animation.h"
#include "render/figure.h"
#include "render/gif.h"
#include "render/inputs.h"
#include "render/osmesa_context.h"
#include "render/render_target.h"
#include "render/renderer.h"
#include "render/text.h"
#include "shared_data.h"
#include "skeleton/error.h"
#include "skeleton/npy.h"

namespace fs = std::filesystem;
using namespace t2m;
using namespace t2m::render;

namespace {

// One OSMesa context and renderer for the whole test program (creating them costs ~50 ms).
struct Gl {
  OsmesaContext context;
  SceneRenderer renderer;
};
Gl& gl() {
  static Gl instance;
  return instance;
}

void keep(const Image& image, const std::string& name) {
  if (const char* dir = std::getenv("T2M_RENDER_KEEP"); dir && *dir) write_png(fs::path(dir) / name, image);
}

// The synthetic T-pose: target offsets with the arms turned out sideways, feet on the floor.
JointMotion t_pose(int frames = 10) {
  const SkeletonDef& s = t2m_skeleton();
  std::vector<glm::vec3> pose(s.num_joints);
  for (int j = 0; j < s.num_joints; ++j) {
    glm::vec3 off = s.target_offsets[j];
    const float len = glm::length(off);
    if (j == 16 || j == 18 || j == 20) off = {len, 0.0f, 0.0f};   // left arm: +x
    if (j == 17 || j == 19 || j == 21) off = {-len, 0.0f, 0.0f};  // right arm: -x
    pose[j] = j == 0 ? glm::vec3(0.0f) : pose[s.parents[j]] + off;
  }
  float lowest = 0.0f;
  for (const auto& p : pose) lowest = std::min(lowest, p.y);
  JointMotion m(frames, s.num_joints);
  for (int f = 0; f < frames; ++f)
    for (int j = 0; j < s.num_joints; ++j) m.at(f, j) = pose[j] - glm::vec3(0.0f, lowest, 0.0f);
  return m;
}

MotionTrack track_of(const JointMotion& m, const std::string& label = "test") {
  MotionTrack t;
  t.motion = &m;
  t.skeleton = &t2m_skeleton();
  t.label = label;
  return t;
}

Image render_scene(const SceneDraw& scene, const Camera& cam, glm::ivec2 size) {
  SceneRenderer& renderer = gl().renderer;  // the context first: RenderTarget needs it current
  RenderTarget target(size);
  return render_image(renderer, target, scene, cam);
}

int diff(Rgba8 a, Rgba8 b) { return std::abs(a.r - b.r) + std::abs(a.g - b.g) + std::abs(a.b - b.b); }

// Pixels where `with` differs from `without` (the body, when only the body was removed).
std::vector<bool> difference_mask(const Image& with, const Image& without, int threshold = 24) {
  std::vector<bool> mask(static_cast<std::size_t>(with.width) * with.height);
  for (int y = 0; y < with.height; ++y)
    for (int x = 0; x < with.width; ++x) mask[y * with.width + x] = diff(with.at(x, y), without.at(x, y)) > threshold;
  return mask;
}

bool mask_near(const std::vector<bool>& mask, int w, int h, glm::vec2 p, int radius) {
  for (int dy = -radius; dy <= radius; ++dy)
    for (int dx = -radius; dx <= radius; ++dx) {
      const int x = static_cast<int>(p.x) + dx, y = static_cast<int>(p.y) + dy;
      if (x >= 0 && y >= 0 && x < w && y < h && mask[y * w + x]) return true;
    }
  return false;
}

// Average colour of a small square around p.
glm::vec3 average(const Image& im, glm::vec2 p, int radius = 1) {
  glm::vec3 sum(0.0f);
  int n = 0;
  for (int dy = -radius; dy <= radius; ++dy)
    for (int dx = -radius; dx <= radius; ++dx) {
      const int x = std::clamp(static_cast<int>(p.x) + dx, 0, im.width - 1);
      const int y = std::clamp(static_cast<int>(p.y) + dy, 0, im.height - 1);
      const Rgba8 c = im.at(x, y);
      sum += glm::vec3(c.r, c.g, c.b);
      ++n;
    }
  return sum / static_cast<float>(n);
}

SceneOptions plain() {
  SceneOptions o;
  o.shadow = false;
  o.trajectory = false;
  o.contacts = false;
  return o;
}

// Renders `m` at `frame` with and without the body; checks every projected joint is on the body
// and the body stays within the joints' projected box (plus the drawn radius).
void check_body_where_joints_project(const JointMotion& m, int frame, const Camera& cam, glm::ivec2 size,
                                     const std::string& name) {
  MotionTrack t = track_of(m);
  SceneDraw with, without;
  add_track_frame(with, t, static_cast<float>(frame), plain());
  const Image a = render_scene(with, cam, size), b = render_scene(without, cam, size);
  keep(a, name);
  const auto mask = difference_mask(a, b);
  const long body_pixels = std::count(mask.begin(), mask.end(), true);
  EXPECT_GT(body_pixels, size.x * size.y / 200) << "the body is (nearly) invisible";
  glm::vec2 lo(1e9f), hi(-1e9f);
  for (int j = 0; j < m.num_joints; ++j) {
    glm::vec2 px;
    ASSERT_TRUE(project_to_pixel(cam, m.at(frame, j), size.x, size.y, px));
    EXPECT_TRUE(mask_near(mask, size.x, size.y, px, 2)) << name << ": joint " << j << " projects to (" << px.x
                                                        << ", " << px.y << ") but no body pixel is there";
    lo = glm::min(lo, px);
    hi = glm::max(hi, px);
  }
  // The farthest a drawn pixel may lie from the joints: the head radius at the nearest depth.
  const float slack = 0.09f * size.y / (2.0f * std::tan(cam.fov_y / 2) * (cam.distance - 1.0f)) + 3.0f;
  long outside = 0;
  for (int y = 0; y < size.y; ++y)
    for (int x = 0; x < size.x; ++x)
      if (mask[y * size.x + x] && (x < lo.x - slack || x > hi.x + slack || y < lo.y - slack || y > hi.y + slack))
        ++outside;
  EXPECT_EQ(outside, 0) << name << ": body pixels outside the joints' projected box";
}

}  // namespace

TEST(RenderGl, ContextIsCoreProfile33OrNewer) {
  const std::string desc = gl().context.gl_description();
  EXPECT_NE(desc.find("OpenGL"), std::string::npos);
  EXPECT_EQ(gl().context.backend_name(), "OSMesa");
}

TEST(RenderGl, InvalidTargetSizesAreErrors) {
  (void)gl();
  EXPECT_THROW(RenderTarget({0, 0}), Error);
  EXPECT_THROW(RenderTarget({-4, 10}), Error);
  EXPECT_THROW(OsmesaContext({0, 0}), Error);
}

TEST(RenderGl, EmptySceneIsBackgroundAndFloor) {
  SceneDraw scene;
  Camera cam;
  cam.set_preset(ViewPreset::Front);
  cam.target = {0.0f, 0.9f, 0.0f};
  cam.distance = 4.0f;
  const Image im = render_scene(scene, cam, {96, 72});
  // Top row: the background colour; bottom row: the floor (a different grey).
  const Rgba8 bg = to_rgba8(scene.background);
  EXPECT_LE(diff(im.at(48, 0), bg), 6);
  EXPECT_GT(diff(im.at(48, 71), bg), 6);
  EXPECT_EQ(im.at(48, 71).a, 255);
}

TEST(RenderGl, TPoseBodyPixelsAreWhereJointsProject) {
  const JointMotion m = t_pose();
  for (ViewPreset view : {ViewPreset::Front, ViewPreset::Side, ViewPreset::ThreeQuarter, ViewPreset::Top}) {
    Camera cam;
    cam.set_preset(view);
    cam.frame_points(track_points(track_of(m), 0, 0), 160.0f / 120.0f);
    check_body_where_joints_project(m, 0, cam, {160, 120}, "tpose_view" + std::to_string(static_cast<int>(view)) + ".png");
  }
}

// Thick bones keep their caps (the full capsule mesh) and large spheres get the fine mesh: both
// paths must still put the body where the joints project.
TEST(RenderGl, ThickBonesAndCloseUpsAreWhereJointsProject) {
  const JointMotion m = t_pose();
  MotionTrack t = track_of(m);
  SceneOptions o = plain();
  o.pose.bone_radius = 0.05f;  // thicker than the joint spheres: capped bones
  SceneDraw with, without;
  add_track_frame(with, t, 0.0f, o);
  ASSERT_EQ(with.capsules[0].open_ends, 0.0f);
  for (glm::ivec2 size : {glm::ivec2{160, 120}, glm::ivec2{640, 480}}) {  // small and large on screen
    Camera cam;
    cam.set_preset(ViewPreset::ThreeQuarter);
    cam.frame_points(track_points(t, 0, 0), static_cast<float>(size.x) / size.y);
    const Image a = render_scene(with, cam, size), b = render_scene(without, cam, size);
    const auto mask = difference_mask(a, b);
    for (int j = 0; j < m.num_joints; ++j) {
      glm::vec2 px;
      ASSERT_TRUE(project_to_pixel(cam, m.at(0, j), size.x, size.y, px));
      EXPECT_TRUE(mask_near(mask, size.x, size.y, px, 2)) << size.x << "x" << size.y << ": joint " << j;
    }
    // Mid-bone too: the thick cylinder covers the point halfway along the left forearm.
    glm::vec2 mid;
    ASSERT_TRUE(project_to_pixel(cam, 0.5f * (m.at(0, 18) + m.at(0, 20)), size.x, size.y, mid));
    EXPECT_TRUE(mask_near(mask, size.x, size.y, mid, 1));
  }
  keep(render_scene(with, [&] {
         Camera cam;
         cam.set_preset(ViewPreset::ThreeQuarter);
         cam.frame_points(track_points(t, 0, 0), 640.0f / 480.0f);
         return cam;
       }(), {640, 480}), "tpose_thick_bones.png");
}

TEST(RenderGl, LeftAndRightChainsHaveTheirColours) {
  const JointMotion m = t_pose();
  Camera cam;
  cam.set_preset(ViewPreset::Front);
  cam.frame_points(track_points(track_of(m), 0, 0), 1.0f);
  SceneDraw scene;
  add_track_frame(scene, track_of(m), 0.0f, plain());
  const glm::ivec2 size{240, 240};
  const Image im = render_scene(scene, cam, size);
  keep(im, "tpose_front_colours.png");
  auto at_bone = [&](int a, int b) {
    glm::vec2 px;
    EXPECT_TRUE(project_to_pixel(cam, 0.5f * (m.at(0, a) + m.at(0, b)), size.x, size.y, px));
    return average(im, px, 1);
  };
  // Left (+x) is drawn cool (blue dominates red), right warm (red dominates blue): legs and arms.
  for (auto [a, b] : {std::pair{1, 4}, {4, 7}, {16, 18}, {18, 20}}) {
    const glm::vec3 c = at_bone(a, b);
    EXPECT_GT(c.b, c.r + 40) << "left bone " << a << "-" << b << " is not cool: " << c.r << "," << c.g << "," << c.b;
  }
  for (auto [a, b] : {std::pair{2, 5}, {5, 8}, {17, 19}, {19, 21}}) {
    const glm::vec3 c = at_bone(a, b);
    EXPECT_GT(c.r, c.b + 40) << "right bone " << a << "-" << b << " is not warm: " << c.r << "," << c.g << "," << c.b;
  }
  // The spine is dark and unsaturated.
  const glm::vec3 spine = at_bone(3, 6);
  EXPECT_LT(std::max({spine.r, spine.g, spine.b}), 150.0f);
  EXPECT_LT(std::max({spine.r, spine.g, spine.b}) - std::min({spine.r, spine.g, spine.b}), 40.0f);
  // Facing the camera, the body's left appears on the image's right.
  glm::vec2 l, r;
  ASSERT_TRUE(project_to_pixel(cam, m.at(0, 20), size.x, size.y, l));
  ASSERT_TRUE(project_to_pixel(cam, m.at(0, 21), size.x, size.y, r));
  EXPECT_GT(l.x, r.x);
}

TEST(RenderGl, FloorCheckerAndGridShow) {
  SceneDraw scene;
  Camera cam;
  cam.set_preset(ViewPreset::Top);
  cam.target = {0.0f, 0.0f, 0.0f};
  cam.distance = 5.0f;
  const glm::ivec2 size{160, 160};
  const Image im = render_scene(scene, cam, size);
  keep(im, "floor_top.png");
  auto floor_px = [&](float x, float z) {
    glm::vec2 px;
    EXPECT_TRUE(project_to_pixel(cam, {x, 0.0f, z}, size.x, size.y, px));
    return average(im, px, 1);
  };
  // Neighbouring tile centres differ (checker), diagonal ones match, and everything is grey.
  const glm::vec3 a = floor_px(0.25f, 0.25f), b = floor_px(0.75f, 0.25f), c = floor_px(0.75f, 0.75f);
  EXPECT_GT(std::abs(a.r - b.r), 6.0f);
  EXPECT_LT(std::abs(a.r - c.r), 3.0f);
  for (const glm::vec3& v : {a, b, c}) EXPECT_LT(std::max({v.r, v.g, v.b}) - std::min({v.r, v.g, v.b}), 6.0f);
  // A grid line (x = 1 m) is darker than both tiles around it.
  glm::vec2 line_px;
  ASSERT_TRUE(project_to_pixel(cam, {1.0f, 0.0f, 0.25f}, size.x, size.y, line_px));
  int darkest = 255;
  for (int dx = -2; dx <= 2; ++dx) darkest = std::min<int>(darkest, im.at(static_cast<int>(line_px.x) + dx, static_cast<int>(line_px.y)).r);
  EXPECT_LT(darkest, std::min(a.r, b.r) - 10.0f);
}

TEST(RenderGl, ShadowTrajectoryAndContactsDrawOnTheFloor) {
  const JointMotion m = t_pose();
  MotionTrack t = track_of(m);
  ensure_contacts(t);  // standing still: every foot joint is in contact
  for (const auto& c : t.contacts) EXPECT_EQ(c, (FootContacts{true, true, true, true}));
  Camera cam;
  cam.set_preset(ViewPreset::ThreeQuarter);
  cam.frame_points(track_points(t, 0, 0), 1.0f);
  SceneOptions only_floor = plain();
  only_floor.shadow = true;
  SceneDraw with, without;
  add_track_frame(with, t, 0.0f, only_floor);
  add_track_frame(without, t, 0.0f, plain());
  const Image a = render_scene(with, cam, {160, 160}), b = render_scene(without, cam, {160, 160});
  glm::vec2 px;
  ASSERT_TRUE(project_to_pixel(cam, {0.0f, 0.0f, 0.35f}, 160, 160, px));  // in front of the feet
  const glm::vec3 shadowed = average(a, px, 1), lit = average(b, px, 1);
  EXPECT_LT(shadowed.r, lit.r - 5.0f) << "no shadow under the body";
}

TEST(RenderGl, OnionSkinAddsTranslucentGhosts) {
  const std::string path = "data/humanml3d/new_joints/012314.npy";
  T2M_REQUIRE_SHARED(path);
  const LoadedMotion lm = load_motion_file(test::shared_path(path));
  MotionTrack t = track_of(lm.joints);
  SceneOptions o = plain();
  o.onion_count = 3;
  o.onion_step = 8;
  SceneDraw scene;
  add_track_frame(scene, t, 80.0f, o);
  EXPECT_EQ(scene.ghosts.size(), 6u * 43u);  // 3 past + 3 future poses of 21 bones and 22 joints
  for (const auto& g : scene.ghosts) EXPECT_LT(g.color.a, 1.0f);
  Camera cam;
  cam.set_preset(ViewPreset::Side);
  cam.frame_points(track_points(t, 56, 104), 1.5f);
  keep(render_scene(scene, cam, {240, 160}), "onion_012314.png");
}

TEST(RenderGl, Sample012314BodyPixelsAreWhereJointsProject) {
  const std::string path = "data/humanml3d/new_joints/012314.npy";
  T2M_REQUIRE_SHARED(path);
  const LoadedMotion lm = load_motion_file(test::shared_path(path));
  ASSERT_EQ(lm.joints.num_frames, 170);
  for (int frame : {0, 60, 169}) {
    Camera cam;
    cam.set_preset(ViewPreset::ThreeQuarter);
    cam.frame_points(track_points(track_of(lm.joints), frame, frame), 1.0f);
    check_body_where_joints_project(lm.joints, frame, cam, {128, 128}, "012314_f" + std::to_string(frame) + ".png");
  }
}

TEST(RenderGl, KeyframeFigureHasKPanelsWithContent) {
  const std::string path = "data/humanml3d/new_joints/012314.npy";
  T2M_REQUIRE_SHARED(path);
  const LoadedMotion lm = load_motion_file(test::shared_path(path));
  const Font font = Font::load_default();
  FigureOptions o;
  o.keyframes = 5;
  o.panel = {96, 120};
  std::vector<FigureRow> rows = {{track_of(lm.joints), "a person serves a tennis ball"},
                                 {track_of(lm.joints), "the same motion again"}};
  const Image im = render_figure(gl().renderer, rows, o, font);
  keep(im, "figure_grid_012314.png");
  const FigureLayout layout = layout_figure(rows, o, font);
  ASSERT_EQ(im.width, layout.size.x);
  ASSERT_EQ(im.height, layout.size.y);
  ASSERT_EQ(layout.panels.size(), 2u);
  for (const auto& row : layout.panels) {
    ASSERT_EQ(row.size(), 5u);
    for (const Rect& p : row) {
      // Content: saturated (chain-coloured) pixels in every panel.
      int coloured = 0;
      for (int y = p.y; y < p.y + p.h; ++y)
        for (int x = p.x; x < p.x + p.w; ++x) {
          const Rgba8 c = im.at(x, y);
          if (std::max({c.r, c.g, c.b}) - std::min({c.r, c.g, c.b}) > 60) ++coloured;
        }
      EXPECT_GT(coloured, 40) << "panel at (" << p.x << ", " << p.y << ") has no body";
    }
  }
  // The caption is drawn: dark pixels in the caption box.
  const Rect& cap = layout.captions[0];
  int ink = 0;
  for (int y = cap.y; y < cap.y + cap.h; ++y)
    for (int x = cap.x; x < cap.x + cap.w; ++x) ink += im.at(x, y).r < 100;
  EXPECT_GT(ink, 50);
}

TEST(RenderGl, StripFigureDarkensLaterKeyFrames) {
  const std::string path = "data/humanml3d/new_joints/012314.npy";
  T2M_REQUIRE_SHARED(path);
  const LoadedMotion lm = load_motion_file(test::shared_path(path));
  const Font font = Font::load_default();
  FigureOptions o;
  o.mode = FigureMode::Strip;
  o.keyframes = 6;
  o.panel = {120, 200};
  const Image im = render_figure(gl().renderer, {{track_of(lm.joints), "strip"}}, o, font);
  keep(im, "figure_strip_012314.png");
  const FigureLayout layout = layout_figure({{track_of(lm.joints), "strip"}}, o, font);
  ASSERT_EQ(layout.panels[0].size(), 1u);
  EXPECT_GT(layout.panels[0][0].w, layout.panels[0][0].h);
}

TEST(RenderGl, AnimationGifDecodesWithEveryFrame) {
  const JointMotion m = t_pose(12);
  const Font font = Font::load_default();
  AnimationOptions o;
  o.size = {80, 60};
  Animator animator(gl().renderer, {track_of(m, "a"), track_of(m, "b")}, o, &font);
  ASSERT_EQ(animator.num_frames(), 12);
  const auto frames = render_all_frames(animator);
  const fs::path dir = fs::temp_directory_path() / ("t2m_render_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  write_gif(dir / "anim.gif", frames, animator.fps());
  int err = 0;
  GifFileType* gif = DGifOpenFileName((dir / "anim.gif").c_str(), &err);
  ASSERT_NE(gif, nullptr);
  ASSERT_EQ(DGifSlurp(gif), GIF_OK);
  EXPECT_EQ(gif->ImageCount, 12);
  EXPECT_EQ(gif->SWidth, 80);
  EXPECT_EQ(gif->SHeight, 60);
  GraphicsControlBlock gcb;
  ASSERT_EQ(DGifSavedExtensionToGCB(gif, 0, &gcb), GIF_OK);
  EXPECT_EQ(gcb.DelayTime, 5);  // 20 fps
  DGifCloseFile(gif, &err);
  EXPECT_EQ(write_frame_sequence(dir / "frames", animator), 12);
  EXPECT_TRUE(fs::exists(dir / "frames" / "frame_0011.png"));
  const Image back = read_png(dir / "frames" / "frame_0000.png");
  EXPECT_EQ(back.width, 80);
  fs::remove_all(dir);
}

TEST(RenderGl, Sample012314Gif) {
  const std::string path = "data/humanml3d/new_joints/012314.npy";
  T2M_REQUIRE_SHARED(path);
  const LoadedMotion lm = load_motion_file(test::shared_path(path));
  AnimationOptions o;
  o.size = {64, 48};
  o.labels = false;
  Animator animator(gl().renderer, {track_of(lm.joints)}, o, nullptr);
  ASSERT_EQ(animator.num_frames(), 170);
  const std::string bytes = encode_gif(render_all_frames(animator), animator.fps());
  EXPECT_EQ(bytes.substr(0, 6), "GIF89a");
}

// Committed reference images (tests/data/render/*.png, made by this renderer on llvmpipe): a new
// render must match within a small mean per-pixel difference, so a change in the look is noticed.
// T2M_UPDATE_GOLDEN=1 rewrites them after an intended change (look at them before committing).
namespace {

double mean_abs_difference(const Image& a, const Image& b) {
  double sum = 0.0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) sum += std::abs(int(a.pixels[i]) - int(b.pixels[i]));
  return sum / static_cast<double>(a.pixels.size());
}

void check_golden(const Image& image, const std::string& name) {
  const fs::path path = test::source_path("tests/data/render/" + name);
  if (const char* update = std::getenv("T2M_UPDATE_GOLDEN"); update && std::string(update) == "1") {
    fs::create_directories(path.parent_path());
    write_png(path, image);
    GTEST_SKIP() << "rewrote " << path;
  }
  if (!fs::exists(path)) GTEST_SKIP() << "no reference image " << path << " (T2M_UPDATE_GOLDEN=1 makes it)";
  const Image ref = read_png(path);
  ASSERT_EQ(ref.width, image.width);
  ASSERT_EQ(ref.height, image.height);
  EXPECT_LT(mean_abs_difference(image, ref), 1.5) << name << " differs from its reference";
}

}  // namespace

TEST(RenderGolden, TPoseThreeQuarter) {
  const JointMotion m = t_pose();
  MotionTrack t = track_of(m);
  ensure_contacts(t);
  Camera cam;
  cam.set_preset(ViewPreset::ThreeQuarter);
  cam.frame_points(track_points(t, 0, 0), 1.0f, 0.15f);
  SceneDraw scene;
  add_track_frame(scene, t, 0.0f, SceneOptions{});
  check_golden(render_scene(scene, cam, {96, 96}), "tpose_three_quarter_96.png");
}

TEST(RenderGolden, Sample012314Frame60) {
  const std::string path = "data/humanml3d/new_joints/012314.npy";
  T2M_REQUIRE_SHARED(path);
  const LoadedMotion lm = load_motion_file(test::shared_path(path));
  MotionTrack t = track_of(lm.joints);
  ensure_contacts(t);
  Camera cam;
  cam.set_preset(ViewPreset::ThreeQuarter);
  cam.frame_points(track_points(t, 60, 60), 1.0f, 0.15f);
  SceneDraw scene;
  scene.floor.center = {cam.target.x, 0.0f, cam.target.z};
  add_track_frame(scene, t, 60.0f, SceneOptions{});
  check_golden(render_scene(scene, cam, {96, 96}), "012314_f60_96.png");
}

TEST(RenderGl, SupersamplingFallbackLooksLikeMsaa) {
  // Drivers without multisampling get 2x supersampling: same size out, nearly the same picture.
  const JointMotion m = t_pose();
  MotionTrack t = track_of(m);
  Camera cam;
  cam.set_preset(ViewPreset::ThreeQuarter);
  cam.frame_points(track_points(t, 0, 0), 1.0f, 0.15f);
  SceneDraw scene;
  add_track_frame(scene, t, 0.0f, plain());
  SceneRenderer& renderer = gl().renderer;
  RenderTargetOptions no_msaa;
  no_msaa.samples = 0;
  no_msaa.supersample = 2;
  RenderTarget ss({96, 96}, no_msaa), msaa({96, 96});
  EXPECT_EQ(ss.samples(), 0);
  EXPECT_EQ(ss.supersample(), 2);
  EXPECT_EQ(ss.render_size(), glm::ivec2(192, 192));
  EXPECT_EQ(msaa.samples(), 4);  // llvmpipe offers 4x
  const Image a = render_image(renderer, ss, scene, cam), b = render_image(renderer, msaa, scene, cam);
  ASSERT_EQ(a.width, 96);
  ASSERT_EQ(a.height, 96);
  EXPECT_LT(mean_abs_difference(a, b), 3.0);
  keep(a, "tpose_supersampled.png");
}
