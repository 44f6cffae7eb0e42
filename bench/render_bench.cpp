// render/ on llvmpipe through OSMesa: frames per second of the viewer scene (1, 4, 8 skeletons side by
// side at 1280x720, with 4x MSAA and without; target >= 60 with 8) and the time of a 4 x 8 key-frame
// figure (target < 1 s). A viewer frame does what app/viewer.cpp does per frame: clear the target, draw
// every cell, resolve onto the window's framebuffer and present (glFinish under OSMesa).
// The CPU column is the whole process (llvmpipe's worker threads included): on a loaded machine it is
// the steadier number. Counters record LP_NUM_THREADS (llvmpipe's worker count; unset: one per core)
// and the cores. Uses sample 012314 from shared/ (set T2M_SHARED); skips when it is absent.
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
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

constexpr int kWidth = 1280, kHeight = 720;

std::filesystem::path sample_path() {
  const char* env = std::getenv("T2M_SHARED");
  const std::filesystem::path shared = env && *env ? env : T2M_SHARED_DIR;
  return shared / "data/humanml3d/new_joints/012314.npy";
}

struct World {
  OsmesaContext context{{kWidth, kHeight}};  // the "window" the viewer presents into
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

void record_machine(benchmark::State& state) {
  const char* lp = std::getenv("LP_NUM_THREADS");
  state.counters["lp_threads"] = lp && *lp ? std::atof(lp) : -1.0;  // -1: unset (llvmpipe uses every core)
  state.counters["cores"] = static_cast<double>(std::thread::hardware_concurrency());
}

void BM_ViewerScene(benchmark::State& state) {
  World* w = world();
  if (!w) {
    state.SkipWithError("sample 012314 absent (set T2M_SHARED)");
    return;
  }
  const int n = static_cast<int>(state.range(0));
  const glm::ivec2 size(kWidth, kHeight);
  std::vector<MotionTrack> tracks(n, track(*w));
  for (auto& t : tracks) ensure_contacts(t);
  const auto cells = grid_cells(n, size);
  RenderTargetOptions msaa;
  msaa.samples = static_cast<int>(state.range(1));
  msaa.supersample = 1;
  RenderTarget target(size, msaa);
  SceneOptions options;
  const glm::vec4 bg = SceneDraw{}.background;
  int frame = 0;
  auto draw_frame = [&] {
    target.bind();
    glClearColor(bg.r, bg.g, bg.b, bg.a);
    glClear(GL_COLOR_BUFFER_BIT);
    for (int i = 0; i < n; ++i) {
      Camera cam;
      cam.set_preset(ViewPreset::ThreeQuarter);
      cam.frame_points(track_points(tracks[i], frame, frame), static_cast<float>(cells[i].w) / cells[i].h, 0.3f);
      SceneDraw scene;
      add_track_frame(scene, tracks[i], static_cast<float>(frame), options);
      scene.floor.center = {cam.target.x, 0.0f, cam.target.z};
      scene.floor.extent = std::max(6.0f, cam.distance * 1.5f);
      target.bind_region(cells[i].x, cells[i].y, cells[i].w, cells[i].h);
      w->renderer.draw(scene, cam, {cells[i].w, cells[i].h});
    }
    target.blit_to_default();
    w->context.swap_buffers();
    frame = (frame + 1) % w->motion.joints.num_frames;
  };
  draw_frame();  // llvmpipe compiles its shader variants on first use: keep that out of the timing
  for (auto _ : state) draw_frame();
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["msaa"] = target.samples();
  record_machine(state);
}
BENCHMARK(BM_ViewerScene)
    ->ArgsProduct({{1, 4, 8}, {4, 0}})  // skeletons; MSAA samples
    ->ArgNames({"skeletons", "msaa"})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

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
  render_figure(w->renderer, rows, options, font);  // warm-up, as above
  for (auto _ : state) {
    Image image = render_figure(w->renderer, rows, options, font);
    benchmark::DoNotOptimize(image.pixels.data());
  }
  record_machine(state);
}
BENCHMARK(BM_KeyframeFigure4x8)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

}  // namespace
