// t2m view: the interactive viewer window (GLFW + Dear ImGui) around app/viewer.h, generating from
// text with a model bundle on a GenerationWorker thread. A missing or broken bundle is reported in
// the window and on the console, and the window still opens (--motion files play). Without a
// display it points to `t2m render`.
//
// The loop draws only when something changes: input (queued, render/input_queue.h, and handed to
// ImGui a frame at a time so no key is lost), a window event, a worker's result (its on_change
// wakes the wait), playback (at most one frame per screen refresh) or a due timer; otherwise it
// sleeps in glfwWaitEvents.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include "app/bundle_option.h"
#include "app/commands.h"
#include "app/generation_worker.h"
#include "app/imgui_input.h"
#include "app/viewer.h"
#include "render/animation.h"
#include "render/glfw_context.h"
#include "render/input_queue.h"
#include "render/inputs.h"
#include "skeleton/atomic_file.h"
#include "skeleton/error.h"

namespace t2m::app {
namespace {

struct ViewArgs {
  std::vector<std::string> motions;
  std::string size = "1280x720", layout = "grid", screenshot;
  std::string bundle, text, state_file;
  int threads = 0;
  double fps_while_generating = ViewerOptions{}.fps_while_generating;
  int num_samples = 0;             // 0: the panel's default
  std::uint64_t seed = 0;
  bool seed_given = false;  // else a random seed per Generate
  bool generate = false;  // generate `text` once at start
  int quit_after = 0;     // frames; 0: run until closed
};

// The worker for the bundle: a bad state (no bundle installed, a broken one) becomes a worker that
// reports it, so the window opens either way.
std::unique_ptr<GenerationWorker> make_worker(const ViewArgs& a) {
  std::filesystem::path dir;
  try {
    dir = resolve_bundle_dir(a.bundle);
  } catch (const Error& e) {
    std::fprintf(stderr, "viewer: generating is off: %s\n", e.what());
    return GenerationWorker::unavailable(e.what());
  }
  GenerationWorkerOptions o;
  o.bundle_dir = dir;
  o.sampler.threads = a.threads;
  o.on_change = [] { render::GlfwContext::wake(); };  // a result or estimate: draw it
  o.load_on_request = true;                           // after the first frame (below)
  return std::make_unique<GenerationWorker>(o);
}

// RAII for the ImGui context and its two backends.
struct ImGuiSession {
  explicit ImGuiSession(render::GlfwContext& window) {
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini next to wherever the user started us
    // A blinking text cursor would need a frame every half second: the cursor stays on.
    ImGui::GetIO().ConfigInputTextCursorBlink = false;
    style_viewer();
    // Without the backend's callbacks: the window queues events and ImGuiInput hands them over.
    if (!ImGui_ImplGlfw_InitForOpenGL(static_cast<GLFWwindow*>(window.native_window()), false))
      fail("", "viewer", "Dear ImGui's GLFW backend failed to start");
    if (!ImGui_ImplOpenGL3_Init("#version 330 core")) fail("", "viewer", "Dear ImGui's OpenGL 3 backend failed to start");
  }
  ~ImGuiSession() {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
  }
};

void run_view(const ViewArgs& a) {
  const glm::ivec2 size = render::parse_size(a.size);
  ViewerOptions options;
  options.overlay = render::arrangement_from_name(a.layout, "--layout") == render::Arrangement::Overlay;
  options.text = a.text.empty() ? "a person walks forward and then turns around" : a.text;
  options.fps_while_generating = a.fps_while_generating;
  if (!render::GlfwContext::display_available())
    fail("", "display", "no display available (DISPLAY is not set or cannot be opened); use `t2m render` to render "
                        "figures, frames or a GIF headless");
  std::vector<render::LoadedMotion> motions;
  for (const auto& m : a.motions) motions.push_back(render::load_motion_file(m));
  // A dataset motion's captions become the descriptions on offer, their real length marked.
  if (!motions.empty()) {
    try {
      options.dataset_captions = dataset_captions_of(a.motions[0], motions[0].joints.num_frames, motions[0].joints.fps);
    } catch (const Error& e) {
      std::fprintf(stderr, "viewer: the motion's captions are left out: %s\n", e.what());  // it still plays
    }
  }
  if (!options.dataset_captions.empty() && a.text.empty()) options.text = options.dataset_captions[0].caption;

  render::WindowOptions wo;
  wo.title = "T2M Studio";
  if (!motions.empty())
    wo.title += " — " + motions[0].label + (motions.size() > 1 ? " + " + std::to_string(motions.size() - 1) : "");
  wo.size = size;
  render::GlfwContext window(wo);
  std::printf("viewer: %s\n", window.gl_description().c_str());
  render::InputQueue queue;
  window.queue_input(&queue);
  ImGuiSession imgui(window);
  ImGuiInput input;
  // Declared before the viewer so it outlives it; its destructor joins the sampling thread.
  std::unique_ptr<GenerationWorker> worker = make_worker(a);
  Viewer viewer(std::move(motions), window.window_size(), options, worker.get());
  if (a.num_samples > 0) viewer.set_num_samples(a.num_samples);
  if (a.seed_given) viewer.set_seed(a.seed);
  if (a.generate && !viewer.generate()) std::fprintf(stderr, "viewer: %s\n", viewer.message().c_str());

  using Clock = std::chrono::steady_clock;
  const double frame_interval = 1.0 / std::max(window.refresh_rate(), 1);
  constexpr double kMaxWait = 60.0;
  const std::string state_file = !a.state_file.empty() ? a.state_file
                                 : std::getenv("T2M_VIEW_STATE_FILE") ? std::getenv("T2M_VIEW_STATE_FILE")
                                                                      : "";
  std::string last_state;
  auto last = Clock::now();
  auto last_drawn = Clock::now() - std::chrono::seconds(1);
  for (int frame = 0; !window.should_close(); ++frame) {
    if (a.quit_after > 0) {
      window.poll_events();  // fixed frames for screenshots: no waiting
    } else {
      double wait = viewer.wait_seconds();
      if (!queue.empty()) wait = 0.0;
      if (wait > 0.0) {
        window.wait_events(std::min(wait, kMaxWait));
      } else {
        // Something moves: no more frames than the screen shows, still woken by input.
        const double left =
            viewer.frame_interval(frame_interval) - std::chrono::duration<double>(Clock::now() - last_drawn).count();
        window.wait_events(left);
      }
      if (window.should_close()) break;
    }
    if (window.take_damage()) viewer.note_input();
    last_drawn = Clock::now();
    const auto now = Clock::now();
    // Motion time follows the wall clock (20 fps motion whatever the display rate); a fixed step when
    // quitting after N frames, so screenshots are reproducible.
    viewer.advance(a.quit_after > 0 ? 1.0 / 60.0 : std::chrono::duration<double>(now - last).count());
    last = now;
    const std::vector<render::InputEvent> events = queue.take_frame();
    if (!events.empty()) viewer.note_input();
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    input.apply(events);
    ImGui::NewFrame();
    viewer.build_ui(window.window_size());
    ImGui::Render();
    const bool last_frame = a.quit_after > 0 && frame + 1 >= a.quit_after;
    if (viewer.frame_shown(last_frame)) {  // not the frame a generation starts in: the cores go to it
      viewer.draw_scene(window.framebuffer_size(), window.window_size());
      ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
      if (last_frame && !a.screenshot.empty()) {
        const render::Image shot = window.read_pixels();
        render::write_png(a.screenshot, shot);
        std::printf("screenshot: %s (%dx%d)\n", a.screenshot.c_str(), shot.width, shot.height);
      }
      window.swap_buffers();
    }
    // The first frame is on screen (or skipped for a generation, which waits for the model): the
    // model may take the cores now. Loading beside that frame delayed it by 15-40 ms.
    worker->start_loading();
    if (!state_file.empty()) {
      // For scripted users: the UI's state after each frame that changed it.
      std::string state = viewer.state_json();
      if (state != last_state) {
        write_file_atomic(state_file, state + "\n");
        last_state = std::move(state);
      }
    }
    if (last_frame) window.request_close();
  }
}

}  // namespace

void add_view_command(CLI::App& root) {
  auto args = std::make_shared<ViewArgs>();
  auto* cmd = root.add_subcommand("view", "Interactive viewer: generate from text, play motions side by side (needs a display)");
  cmd->add_option("--motion", args->motions, "motion file (joints/features .npy or .bvh); repeatable");
  add_bundle_option(cmd, args->bundle);
  cmd->add_option("--text", args->text, "the description the Generate panel starts with");
  cmd->add_flag("--generate", args->generate, "generate the --text at start");
  cmd->add_option("-n,--num-samples", args->num_samples, "samples the Generate panel starts with")
      ->check(CLI::Range(1, kViewerMaxSamples));
  auto* seed = cmd->add_option("--seed", args->seed, "a fixed seed for the Generate panel (default: a random one each time)");
  cmd->add_option("--threads", args->threads, "threads for the networks (default: all cores)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--generating-fps", args->fps_while_generating,
                  "frames drawn per second at most while generating, so the networks keep the cores (0: the "
                  "display's rate)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--size", args->size, "window size WxH")->capture_default_str();
  cmd->add_option("--layout", args->layout, "several motions: grid or overlay")->capture_default_str();
  cmd->add_option("--screenshot", args->screenshot, "with --quit-after: save the last frame as PNG");
  cmd->add_option("--quit-after", args->quit_after, "close after this many frames (tests, screenshots)");
  cmd->add_option("--state-file", args->state_file,
                  "rewrite this JSON file with the UI's state whenever it changes (scripted users, tests; "
                  "default: $T2M_VIEW_STATE_FILE)");
  cmd->callback([args, seed] {
    args->seed_given = seed->count() > 0;
    run_view(*args);
  });
}

}  // namespace t2m::app
