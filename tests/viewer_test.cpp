// app/viewer: one whole frame of the viewer UI (Dear ImGui panels over the scene) drawn into an
// OSMesa context, with the OpenGL 3 backend compiled against the project's glad loader: the panels
// and the scene show, the clock moves at 20 fps, and the frame matches its reference image.
#include "app/viewer.h"

#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <imgui.h>
#include <imgui_impl_opengl3.h>

#include "render/osmesa_context.h"
#include "shared_data.h"
#include "skeleton/error.h"

namespace fs = std::filesystem;
using namespace t2m;
using namespace t2m::render;

namespace {

// One UI frame of `viewer` at `size` after `seconds` of playback, read back from OSMesa.
Image ui_frame(app::Viewer& viewer, OsmesaContext& context, glm::ivec2 size, double seconds) {
  ImGuiIO& io = ImGui::GetIO();
  io.DisplaySize = ImVec2(static_cast<float>(size.x), static_cast<float>(size.y));
  io.DeltaTime = 1.0f / 60.0f;
  viewer.advance(seconds);
  for (int i = 0; i < 2; ++i) {  // the second frame has the auto-sized panels at their size
    ImGui_ImplOpenGL3_NewFrame();
    ImGui::NewFrame();
    viewer.build_ui(size);
    ImGui::Render();
    viewer.draw_scene(size, size);
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
  }
  context.swap_buffers();
  return context.read_pixels();
}

}  // namespace

TEST(Viewer, NoMotionsIsAnError) {
  OsmesaContext context({16, 16});
  EXPECT_THROW(app::Viewer({}, {640, 360}), Error);
}

TEST(Viewer, WholeUiFrameDrawsIntoOsmesa) {
  const std::string path = "data/humanml3d/new_joints/012314.npy";
  T2M_REQUIRE_SHARED(path);
  const glm::ivec2 size(640, 400);
  OsmesaContext context(size);
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;
  app::style_viewer();
  ASSERT_TRUE(ImGui_ImplOpenGL3_Init("#version 330 core"));
  {
    app::Viewer viewer({load_motion_file(test::shared_path(path))}, size);
    const Image shot = ui_frame(viewer, context, size, 1.0);
    // 1 s of wall time = 20 motion frames (two UI frames of 1/60 s add nothing: advance is explicit).
    EXPECT_EQ(viewer.clock().frame(), 20);
    if (const char* keep = std::getenv("T2M_RENDER_KEEP")) write_png(fs::path(keep) / "viewer_ui.png", shot);
    // The playback panel (light ImGui window) spans the bottom; the scene's chain colours show above it.
    const Rgba8 panel = shot.at(size.x / 2, size.y - 20);
    EXPECT_GT(panel.r, 200);
    int warm = 0, cool = 0;
    for (int y = 0; y < size.y - 120; ++y)
      for (int x = 0; x < size.x; ++x) {
        const Rgba8 c = shot.at(x, y);
        warm += c.r > c.b + 60;
        cool += c.b > c.r + 60;
      }
    EXPECT_GT(warm, 200);
    EXPECT_GT(cool, 200);
    // The committed reference (T2M_UPDATE_GOLDEN=1 rewrites it).
    const fs::path ref_path = test::source_path("tests/data/render/viewer_ui_640x400.png");
    if (const char* u = std::getenv("T2M_UPDATE_GOLDEN"); u && std::string(u) == "1") {
      write_png(ref_path, shot);
    } else if (fs::exists(ref_path)) {
      const Image ref = read_png(ref_path);
      ASSERT_EQ(ref.width, shot.width);
      double sum = 0.0;
      for (std::size_t i = 0; i < ref.pixels.size(); ++i) sum += std::abs(int(ref.pixels[i]) - int(shot.pixels[i]));
      EXPECT_LT(sum / ref.pixels.size(), 1.5) << "the viewer frame differs from " << ref_path;
    }
  }
  ImGui_ImplOpenGL3_Shutdown();
  ImGui::DestroyContext();
}
