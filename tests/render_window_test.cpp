// render/glfw_context: the same renderer in a real GLFW window. Uses $DISPLAY when set; otherwise
// starts Xvfb (package xvfb) for the duration of the test, and skips when neither is available.
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include "render/camera.h"
#include "render/glfw_context.h"
#include "render/render_target.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "skeleton/error.h"

using namespace t2m;
using namespace t2m::render;

namespace {

// A private X server for this test program, stopped at exit.
class Xvfb {
 public:
  static bool ensure_display() {
    static Xvfb instance;
    return instance.ok_;
  }

 private:
  Xvfb() {
    if (const char* d = std::getenv("DISPLAY"); d && *d) {
      ok_ = true;
      return;
    }
    const char* candidates[] = {"/usr/bin/Xvfb", "/usr/local/bin/Xvfb"};
    std::string xvfb;
    for (const char* c : candidates)
      if (std::filesystem::exists(c)) xvfb = c;
    if (xvfb.empty()) return;
    const int display = 90 + static_cast<int>(::getpid() % 100);
    const std::string name = ":" + std::to_string(display);
    pid_ = ::fork();
    if (pid_ == 0) {
      ::execl(xvfb.c_str(), "Xvfb", name.c_str(), "-screen", "0", "640x480x24", "-nolisten", "tcp",
              static_cast<char*>(nullptr));
      ::_exit(127);
    }
    const std::string socket = "/tmp/.X11-unix/X" + std::to_string(display);
    for (int i = 0; i < 100 && !std::filesystem::exists(socket); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (!std::filesystem::exists(socket)) return;
    ::setenv("DISPLAY", name.c_str(), 1);
    ok_ = true;
  }
  ~Xvfb() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  pid_t pid_ = -1;
  bool ok_ = false;
};

}  // namespace

TEST(RenderWindow, InvalidWindowSizeIsAnError) {
  if (!Xvfb::ensure_display()) GTEST_SKIP() << "no display and no Xvfb (apt-get install xvfb)";
  WindowOptions o;
  o.size = {0, 0};
  EXPECT_THROW(GlfwContext{o}, Error);
}

TEST(RenderWindow, SceneRendersInAGlfwWindow) {
  if (!Xvfb::ensure_display()) GTEST_SKIP() << "no display and no Xvfb (apt-get install xvfb)";
  ASSERT_TRUE(GlfwContext::display_available());
  WindowOptions o;
  o.size = {200, 160};
  o.vsync = false;
  GlfwContext window(o);
  EXPECT_EQ(window.backend_name(), "GLFW");
  EXPECT_NE(window.gl_description().find("OpenGL"), std::string::npos);
  const glm::ivec2 fb = window.framebuffer_size();
  ASSERT_GT(fb.x, 0);

  // A standing skeleton from the target offsets, seen from the front.
  const SkeletonDef& s = t2m_skeleton();
  JointMotion m(1, s.num_joints);
  for (int j = 0; j < s.num_joints; ++j) m.at(0, j) = j == 0 ? glm::vec3(0, 0.95f, 0) : m.at(0, s.parents[j]) + s.target_offsets[j];
  MotionTrack t;
  t.motion = &m;
  t.skeleton = &s;
  SceneOptions opts;
  opts.trajectory = opts.contacts = opts.shadow = false;
  SceneDraw scene;
  add_track_frame(scene, t, 0.0f, opts);
  Camera cam;
  cam.set_preset(ViewPreset::Front);
  cam.frame_points(track_points(t, 0, 0), static_cast<float>(fb.x) / fb.y);

  SceneRenderer renderer;
  RenderTarget target(fb);
  for (int i = 0; i < 3; ++i) {  // a few frames, as the viewer would
    target.bind();
    renderer.draw(scene, cam, fb);
    target.blit_to_default();
    window.poll_events();
    if (i < 2) window.swap_buffers();
  }
  const Image shot = window.read_pixels();
  if (const char* keep = std::getenv("T2M_RENDER_KEEP")) write_png(std::string(keep) + "/window.png", shot);
  ASSERT_EQ(shot.width, fb.x);
  // The background at the top, the legs in their colours.
  const Rgba8 bg = to_rgba8(scene.background);
  const Rgba8 top = shot.at(2, 1);  // a corner: the head reaches the top edge in the middle
  EXPECT_LE(std::abs(top.r - bg.r) + std::abs(top.g - bg.g) + std::abs(top.b - bg.b), 8);
  auto at = [&](int a, int b) {
    glm::vec2 px;
    EXPECT_TRUE(project_to_pixel(cam, 0.5f * (m.at(0, a) + m.at(0, b)), fb.x, fb.y, px));
    return shot.at(static_cast<int>(px.x), static_cast<int>(px.y));
  };
  const Rgba8 left = at(1, 4), right = at(2, 5);
  EXPECT_GT(left.b, left.r + 40);
  EXPECT_GT(right.r, right.b + 40);
  window.swap_buffers();
}
