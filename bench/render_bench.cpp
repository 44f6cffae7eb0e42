// render/ on llvmpipe through OSMesa: frames per second of the viewer scene (1, 4, 8 skeletons side by
// side at 1280x720, with 4x MSAA and without; target >= 60 with 8) and the time of a 4 x 8 key-frame figure (target < 1 s).
// Uses sample 012314 from shared/ (set T2M_SHARED); skips when it is absent.
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "render/animation.h"
#include "render/figure.h"
#include "render/gl.h"
#include "render/inputs.h"
#include "render/osmesa_context.h"
#include "render/render_target.h"
#include "render/renderer.h"
#include "render/text.h"

namespace {

using namespace t2m::render;

std::filesystem::path sample_path() {
  const char* env = std::getenv("T2M_SHARED");
  const std::filesystem::path shared = env && *env ? env : T2M_SHARED_DIR;
  return shared / "data/humanml3d/new_joints/012314.npy";
}

struct World {
  OsmesaContext context;
  SceneRenderer renderer;
  LoadedMotion motion = load_motion_file(sample_path());
};

World* world() {
  static World* w = std::filesystem::exists(sample_path()) ? new World() : nullptr;
  return w;
}

MotionTrack track(const World& w) {
  MotionTrack t;
  t.motion = &w.motion.joints;
  t.skeleton = w.motion.skeleton;
  t.label = w.motion.label;
  return t;
}

void BM_ViewerScene(benchmark::State& state) {
  World* w = world();
  if (!w) {
    state.SkipWithError("sample 012314 absent (set T2M_SHARED)");
    return;
  }
  const int n = static_cast<int>(state.range(0));
  const glm::ivec2 size(1280, 720);
  std::vector<MotionTrack> tracks(n, track(*w));
  for (auto& t : tracks) ensure_contacts(t);
  const auto cells = grid_cells(n, size);
  RenderTargetOptions msaa;
  msaa.samples = static_cast<int>(state.range(1));
  msaa.supersample = 1;
  RenderTarget target(size, msaa);
  SceneOptions options;
  int frame = 0;
  for (auto _ : state) {
    for (int i = 0; i < n; ++i) {
      Camera cam;
      cam.set_preset(ViewPreset::ThreeQuarter);
      cam.frame_points(track_points(tracks[i], frame, frame), static_cast<float>(cells[i].w) / cells[i].h, 0.3f);
      SceneDraw scene;
      scene.floor.center = {cam.target.x, 0.0f, cam.target.z};
      add_track_frame(scene, tracks[i], static_cast<float>(frame), options);
      target.bind_region(cells[i].x, cells[i].y, cells[i].w, cells[i].h);
      w->renderer.draw(scene, cam, {cells[i].w, cells[i].h});
    }
    glFinish();
    frame = (frame + 1) % w->motion.joints.num_frames;
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["msaa"] = target.samples();
}
BENCHMARK(BM_ViewerScene)
    ->ArgsProduct({{1, 4, 8}, {4, 0}})  // skeletons; MSAA samples
    ->ArgNames({"skeletons", "msaa"})
    ->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_KeyframeFigure4x8(benchmark::State& state) {
  World* w = world();
  if (!w) {
    state.SkipWithError("sample 012314 absent (set T2M_SHARED)");
    return;
  }
  const Font font = Font::load_default();
  std::vector<FigureRow> rows(4, FigureRow{track(*w), "a person serves a tennis ball"});
  FigureOptions options;
  options.keyframes = 8;
  for (auto _ : state) {
    Image image = render_figure(w->renderer, rows, options, font);
    benchmark::DoNotOptimize(image.pixels.data());
  }
}
BENCHMARK(BM_KeyframeFigure4x8)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
