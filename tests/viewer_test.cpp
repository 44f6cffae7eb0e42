// app/viewer: the generating panel's plain functions (histogram clicks, attention rows) without GL;
// then whole frames of the viewer UI (Dear ImGui panels over the scene) drawn into an OSMesa
// context, with the OpenGL 3 backend compiled against the project's glad loader: the panels and the
// scene show, the clock moves at 20 fps, the default frame (no model bundle given) matches its
// reference image, a viewer without motions opens, and samples generated with the fixture bundle
// arrive through the worker into the scene, the history and the export folder.
#include "app/viewer.h"
#include "app/imgui_input.h"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <thread>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <gtest/gtest.h>
#include <imgui.h>
#include <imgui_impl_opengl3.h>
#include <nlohmann/json.hpp>

#include "bundle_fixture.h"
#include "render/osmesa_context.h"
#include "shared_data.h"
#include "skeleton/atomic_file.h"
#include "skeleton/error.h"
#include "skeleton/npy.h"
#include "skeleton/skeleton_def.h"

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

// Frames of `viewer` until `done` holds (at most `limit` frames, 10 ms apart), feeding `queue`'s
// events through ImGuiInput as t2m view does; true when it held.
template <class Done>
bool frames_until(app::Viewer& viewer, OsmesaContext& context, glm::ivec2 size, render::InputQueue& queue,
                  app::ImGuiInput& input, Done done, int limit = 3000) {
  ImGuiIO& io = ImGui::GetIO();
  for (int i = 0; i < limit; ++i) {
    io.DisplaySize = ImVec2(static_cast<float>(size.x), static_cast<float>(size.y));
    io.DeltaTime = 1.0f / 60.0f;
    ImGui_ImplOpenGL3_NewFrame();
    input.apply(queue.take_frame());
    ImGui::NewFrame();
    viewer.build_ui(size);
    ImGui::Render();
    viewer.draw_scene(size, size);
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    context.swap_buffers();
    if (queue.empty() && done()) return true;
    if (queue.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// A click at (x, y) in window units: the pointer moves there, presses and releases at once.
void click(render::InputQueue& q, float x, float y) {
  q.push(render::InputEvent::move(x, y));
  q.push(render::InputEvent::button(0, true));
  q.push(render::InputEvent::button(0, false));
}

// A standing figure of `frames` frames drifting forward, on the t2m skeleton.
render::LoadedMotion synthetic_motion(int frames) {
  render::LoadedMotion m;
  m.skeleton = &skeleton_by_name("t2m");
  m.joints = JointMotion(frames, 22);
  for (int f = 0; f < frames; ++f)
    for (int j = 0; j < 22; ++j) m.joints.at(f, j) = glm::vec3(0.05f * (j % 3), 0.08f * j, 0.01f * f + 0.02f * j);
  m.label = "synthetic";
  m.kind = "joints";
  return m;
}

}  // namespace

// ---- plain functions -------------------------------------------------------------------------------

TEST(ViewerLogic, HistogramBarUnderTheMouse) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  struct Case {
    float x, left, width;
    int bars, bar;
  };
  const Case cases[] = {
      {10.0f, 10.0f, 100.0f, 50, 0},        // left edge
      {11.99f, 10.0f, 100.0f, 50, 0},       // inside the first bar (2 units wide)
      {12.0f, 10.0f, 100.0f, 50, 1},        // the second bar starts
      {109.99f, 10.0f, 100.0f, 50, 49},     // right edge, inside
      {110.0f, 10.0f, 100.0f, 50, -1},      // just outside
      {9.99f, 10.0f, 100.0f, 50, -1},       // left of it
      {50.0f, 10.0f, 0.0f, 50, -1},         // no width
      {50.0f, 10.0f, 100.0f, 0, -1},        // no bars
      {nan, 10.0f, 100.0f, 50, -1},         // no mouse
      {60.0f, 10.0f, 100.0f, 1, 0},         // one bar
  };
  for (const Case& c : cases)
    EXPECT_EQ(app::histogram_bar_at(c.x, c.left, c.width, c.bars), c.bar) << c.x << " " << c.width << " " << c.bars;
}

TEST(ViewerLogic, FramesAreSpacedOutWhileGenerating) {
  struct Case {
    double display;
    bool generating;
    double fps;
    double want;
  };
  const Case cases[] = {
      {1.0 / 60, false, 20.0, 1.0 / 60},  // idle: the screen's rate
      {1.0 / 60, true, 20.0, 1.0 / 20},   // generating: at most 20 frames a second
      {1.0 / 60, true, 0.0, 1.0 / 60},    // 0: no limit
      {1.0 / 60, true, -5.0, 1.0 / 60},   // negative: no limit either
      {1.0 / 10, true, 20.0, 1.0 / 10},   // a slower screen stays as slow
      {1.0 / 60, true, 60.0, 1.0 / 60},   // the limit at the screen's rate changes nothing
      {1.0 / 144, true, 1000.0, 1.0 / 144},
  };
  for (const Case& c : cases)
    EXPECT_DOUBLE_EQ(app::frame_interval_for(c.display, c.generating, c.fps), c.want)
        << c.display << " " << c.generating << " " << c.fps;
  EXPECT_EQ(app::ViewerOptions{}.fps_while_generating, 12.0);  // the measured default (bench/viewer_generate_while_playing.sh)
}

TEST(ViewerLogic, SceneIsDrawnAnewAtTheGeneratingRateOnly) {
  struct Case {
    bool have_scene, generating;
    double since, fps;
    bool want;
  };
  const Case cases[] = {
      {false, true, 0.0, 12.0, true},       // no scene yet: drawn whatever else
      {true, false, 0.0, 12.0, true},       // not generating: every frame
      {true, true, 1.0 / 60, 12.0, false},  // the frame Generate is clicked in: the last scene again
      {true, true, 0.5 / 12 - 1e-6, 12.0, false},
      {true, true, 0.5 / 12, 12.0, true},   // half the generating interval: due
      {true, true, 1.0 / 12, 12.0, true},   // the generating frames themselves: drawn
      {true, true, 1.0 / 60, 0.0, true},    // 0: no limit, every frame
      {true, true, 1.0 / 60, -3.0, true},   // negative: no limit either
  };
  for (const Case& c : cases)
    EXPECT_EQ(app::scene_due(c.have_scene, c.generating, c.since, c.fps), c.want)
        << c.have_scene << " " << c.generating << " " << c.since << " " << c.fps;
}

TEST(ViewerLogic, TheFrameAGenerationStartsInIsNotShown) {
  struct Case {
    bool started;
    double fps;
    bool must_show, want;
  };
  const Case cases[] = {
      {false, 12.0, false, true},  // no generation started: every frame
      {true, 12.0, false, false},  // the click's frame: the networks take the cores
      {true, 12.0, true, true},    // a frame that must show (the last of --quit-after, an export)
      {true, 0.0, false, true},    // --generating-fps 0: every frame, as before
      {true, -1.0, false, true},   // negative: no limit either
      {false, 0.0, true, true},
  };
  for (const Case& c : cases)
    EXPECT_EQ(app::frame_shown(c.started, c.fps, c.must_show), c.want) << c.started << " " << c.fps << " " << c.must_show;
}

TEST(ViewerLogic, BarClickFixesItsLength) {
  EXPECT_FALSE(app::length_of_bar(0, 4));   // an empty motion
  EXPECT_FALSE(app::length_of_bar(-1, 4));
  EXPECT_FALSE(app::length_of_bar(50, 4));  // 200 frames > 196
  EXPECT_FALSE(app::length_of_bar(3, 0));   // no unit
  EXPECT_EQ(app::length_of_bar(1, 4), 4);
  EXPECT_EQ(app::length_of_bar(16, 4), 64);  // 3.2 s at 20 fps
  EXPECT_EQ(app::length_of_bar(49, 4), 196);
}

TEST(ViewerLogic, AttentionRowOfTheCurrentFrame) {
  // 3 steps over 4 tokens (sos, two words, eos): weight = step * 10 + token.
  sampler::Sample s;
  s.codes = 3;
  s.frames = 12;
  for (int step = 0; step < 3; ++step)
    for (int tok = 0; tok < 4; ++tok) s.attention.push_back(static_cast<float>(step * 10 + tok));
  struct Case {
    int frame, step;
  };
  for (const Case c : {Case{0, 0}, Case{3, 0}, Case{4, 1}, Case{7, 1}, Case{8, 2}, Case{11, 2}, Case{40, 2}, Case{-3, 0}}) {
    EXPECT_EQ(app::attention_step(c.frame, 4, 3), c.step) << c.frame;
    const std::vector<float> row = app::attention_row(s, 4, c.frame, 4);
    ASSERT_EQ(row.size(), 4u);
    EXPECT_EQ(row[0], c.step * 10.0f);
    EXPECT_EQ(row[3], c.step * 10.0f + 3.0f);
  }
  EXPECT_EQ(app::attention_step(5, 4, 0), 0);
  EXPECT_TRUE(app::attention_row(s, 5, 0, 4).empty());  // cap_len does not match the weights
  EXPECT_TRUE(app::attention_row(s, 0, 0, 4).empty());
  sampler::TextInput text;
  text.tokens = {"a/DET", "man/NOUN"};
  text.cap_len = 4;
  EXPECT_EQ(app::attention_labels(text), (std::vector<std::string>{"<sos>", "a", "man", "<eos>"}));
}

TEST(ViewerLogic, DatasetCaptionsOfAHumanML3DMotion) {
  test::TempDir tmp;
  const fs::path root = tmp.path / "HumanML3D";
  fs::create_directories(root / "new_joints");
  fs::create_directories(root / "texts");
  write_file_atomic(root / "texts" / "000021.txt",
                    "a man walks forward.#a/DET man/NOUN walk/VERB forward/ADV#0.0#0.0\n"
                    "a person kicks.#a/DET person/NOUN kick/VERB#1.0#3.5\n"
                    "someone waves.#someone/PRON wave/VERB#2.0#40.0\n");
  write_file_atomic(root / "texts" / "bad.txt", "no fields here\n");
  const auto c = app::dataset_captions_of(root / "new_joints" / "000021.npy", 120, 20.0);
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c[0].caption, "a man walks forward.");
  EXPECT_EQ(c[0].frames, 120);  // untimed: the whole motion
  EXPECT_EQ(c[1].frames, 50);   // 1.0 .. 3.5 s at 20 fps
  EXPECT_EQ(c[2].frames, 120);  // a segment past the end is cut at the motion's end
  EXPECT_EQ(app::dataset_captions_of(root / "new_joint_vecs" / "000021.npy", 120, 20.0).size(), 3u);
  EXPECT_TRUE(app::dataset_captions_of(root / "new_joints" / "000022.npy", 120, 20.0).empty());  // no texts
  EXPECT_TRUE(app::dataset_captions_of(tmp.path / "walk.bvh", 120, 20.0).empty());             // no layout
  EXPECT_THROW(app::dataset_captions_of(root / "new_joints" / "bad.npy", 120, 20.0), Error);
}

// ---- frames ----------------------------------------------------------------------------------------

// An OSMesa context with Dear ImGui and its OpenGL 3 backend, for the viewer.
class ViewerFrame : public ::testing::Test {
 protected:
  const glm::ivec2 kSize{640, 400};
  void SetUp() override {
    context_ = std::make_unique<OsmesaContext>(kSize);
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;
    app::style_viewer();
    ASSERT_TRUE(ImGui_ImplOpenGL3_Init("#version 330 core"));
  }
  void TearDown() override {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui::DestroyContext();
  }
  std::unique_ptr<OsmesaContext> context_;
};

TEST_F(ViewerFrame, OpensWithoutMotionsOrModel) {
  app::Viewer viewer({}, kSize);
  EXPECT_EQ(viewer.num_motions(), 0);
  EXPECT_DOUBLE_EQ(viewer.frame_interval(1.0 / 60), 1.0 / 60);  // no worker: never generating
  EXPECT_FALSE(viewer.generate());
  EXPECT_NE(viewer.message().find("no model"), std::string::npos) << viewer.message();
  const Image shot = ui_frame(viewer, *context_, kSize, 1.0);
  EXPECT_GT(shot.at(kSize.x / 2, kSize.y - 20).r, 200);  // the playback panel
}

TEST_F(ViewerFrame, GeneratedSamplesArriveThroughTheWorker) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  if (!fs::exists("/usr/share/wordnet")) GTEST_SKIP() << "WordNet (wordnet-base) is not installed";
  test::TempDir tmp;
  auto fb = test::make_fixture_contents();
  bundle::write_bundle(tmp.path / "b", fb->contents);
  app::GenerationWorkerOptions o;
  o.bundle_dir = tmp.path / "b";
  o.sampler.threads = 1;
  app::GenerationWorker worker(o);
  app::Viewer viewer({}, kSize, {}, &worker);
  viewer.set_text("   ");
  EXPECT_FALSE(viewer.generate());  // blank: nothing sent
  viewer.set_text("a person walks forward and turns left");
  viewer.set_num_samples(3);
  viewer.set_seed(42);
  viewer.set_fixed_length(40);
  ASSERT_TRUE(viewer.generate());
  EXPECT_FALSE(viewer.frame_shown());     // the frame the generation starts in leaves the cores to it
  EXPECT_TRUE(viewer.frame_shown(true));  // unless it must reach the screen
  // The UI keeps drawing while the worker runs; the result is taken by a frame after it is done.
  ui_frame(viewer, *context_, kSize, 0.0);
  EXPECT_TRUE(viewer.frame_shown());  // the next frame is shown
  ASSERT_TRUE(worker.wait_idle(300.0));
  ui_frame(viewer, *context_, kSize, 0.0);
  const Image shot = ui_frame(viewer, *context_, kSize, 0.5);
  ASSERT_TRUE(viewer.current()) << viewer.message();
  EXPECT_EQ(viewer.num_motions(), 3);
  EXPECT_EQ(viewer.history_size(), 1u);
  EXPECT_EQ(viewer.seed(), 42u);
  EXPECT_EQ(viewer.clock().frame(), 10);  // plays from the start at 20 fps
  ASSERT_TRUE(viewer.current()->distribution);
  if (const char* keep = std::getenv("T2M_RENDER_KEEP")) write_png(fs::path(keep) / "viewer_generated.png", shot);
  // The same request again (a history entry reopened) gives the same samples.
  const auto first = viewer.current()->result.samples[2].joints.positions;
  ASSERT_TRUE(viewer.generate());
  ASSERT_TRUE(worker.wait_idle(300.0));
  ui_frame(viewer, *context_, kSize, 0.0);
  EXPECT_EQ(viewer.current()->result.samples[2].joints.positions, first);
  EXPECT_EQ(viewer.history_size(), 1u);  // the same entry, not a second one
  // Export of all samples: the files of `t2m sample` per sample and one key-frame figure.
  const fs::path out = tmp.path / "export" / "all";
  viewer.request_export(out, true);
  ui_frame(viewer, *context_, kSize, 0.0);
  EXPECT_NE(viewer.export_message().find("13 files"), std::string::npos) << viewer.export_message();
  for (int k = 0; k < 3; ++k) {
    const std::string stem = "sample_0" + std::to_string(k);
    for (const char* suffix : {"_features.npy", "_joints.npy", ".bvh", ".json"})
      EXPECT_TRUE(fs::exists(out / (stem + suffix))) << stem << suffix;
    const NpyArray joints = read_npy(out / (stem + "_joints.npy"));
    EXPECT_EQ(joints.shape, (std::vector<std::size_t>{40, 22, 3}));
  }
  const Image fig = read_png(out / "samples_keyframes.png");
  EXPECT_GT(fig.height, 3 * 100);  // three rows
  // A folder that cannot be made is a message, not a crash.
  write_file_atomic(tmp.path / "file", "x");
  viewer.request_export(tmp.path / "file" / "sub", false);
  ui_frame(viewer, *context_, kSize, 0.0);
  EXPECT_NE(viewer.export_message().find("export failed"), std::string::npos) << viewer.export_message();
}

TEST_F(ViewerFrame, WholeUiFrameDrawsIntoOsmesa) {
  const std::string path = "data/humanml3d/new_joints/012314.npy";
  T2M_REQUIRE_SHARED(path);
  const glm::ivec2 size = kSize;
  OsmesaContext& context = *context_;
  {
    // No worker: the Generate panel says generating is off; the motion plays.
    app::ViewerOptions options;
    options.text = "a person walks forward and then turns around";
    app::Viewer viewer({load_motion_file(test::shared_path(path))}, size, options);
    const Image shot = ui_frame(viewer, context, size, 1.0);
    // 1 s of wall time = 20 motion frames (two UI frames of 1/60 s add nothing: advance is explicit).
    EXPECT_EQ(viewer.clock().frame(), 20);
    if (const char* keep = std::getenv("T2M_RENDER_KEEP")) write_png(fs::path(keep) / "viewer_ui.png", shot);
    // The playback panel (light ImGui window) spans the bottom; the scene's chain colours show above it.
    const Rgba8 panel = shot.at(size.x / 2, size.y - 20);
    EXPECT_GT(panel.r, 200);
    int warm = 0, cool = 0;
    for (int y = 0; y < size.y - 120; ++y)
      for (int x = 0; x < size.x - 280; ++x) {  // the scene, left of the Generate panel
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
}

TEST_F(ViewerFrame, QuickTapsReachImGuiThroughTheQueue) {
  // Keys pressed and released between two frames (xdotool's 1 ms taps) each have their effect:
  // "ab", a BackSpace tap, "c" and an Enter tap, all queued before the first frame.
  ImGuiIO& io = ImGui::GetIO();
  io.KeyMap[ImGuiKey_Backspace] = GLFW_KEY_BACKSPACE;
  io.KeyMap[ImGuiKey_Enter] = GLFW_KEY_ENTER;
  render::InputQueue q;
  auto tap = [&](int key) {
    q.push(render::InputEvent::key(key, true));
    q.push(render::InputEvent::key(key, false));
  };
  auto type = [&](char c) {
    q.push(render::InputEvent::key(GLFW_KEY_A + (c - 'a'), true));
    q.push(render::InputEvent::character(static_cast<unsigned>(c)));
    q.push(render::InputEvent::key(GLFW_KEY_A + (c - 'a'), false));
  };
  app::ImGuiInput input;
  char text[32] = "";
  int entered = 0;
  for (int frame = 0; frame < 40; ++frame) {
    if (frame == 2) {  // the field has the keyboard (a user clicks it first): then the burst
      type('a');
      type('b');
      tap(GLFW_KEY_BACKSPACE);
      type('c');
      tap(GLFW_KEY_ENTER);
    }
    io.DisplaySize = ImVec2(320, 200);
    io.DeltaTime = 1.0f / 60.0f;
    ImGui_ImplOpenGL3_NewFrame();
    input.apply(q.take_frame());
    ImGui::NewFrame();
    ImGui::Begin("t");
    if (frame == 0) ImGui::SetKeyboardFocusHere();
    if (ImGui::InputText("##t", text, sizeof text, ImGuiInputTextFlags_EnterReturnsTrue)) ++entered;
    ImGui::End();
    ImGui::Render();
  }
  EXPECT_TRUE(q.empty());
  EXPECT_STREQ(text, "ac");
  EXPECT_EQ(entered, 1);
}

TEST_F(ViewerFrame, HistogramAndTokensFollowTheTypingBeforeAnyGeneration) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  if (!fs::exists("/usr/share/wordnet")) GTEST_SKIP() << "WordNet (wordnet-base) is not installed";
  test::TempDir tmp;
  auto fb = test::make_fixture_contents();
  bundle::CaptionWords cw;  // trained, as it were, on walking and kicking only
  cw.add_caption({"a/DET", "person/NOUN", "walk/VERB", "forward/ADV", "and/CCONJ", "kick/VERB", "up/ADV", "down/ADV"});
  fb->contents.caption_words = cw;
  bundle::write_bundle(tmp.path / "b", fb->contents);
  app::GenerationWorkerOptions o;
  o.bundle_dir = tmp.path / "b";
  o.sampler.threads = 1;
  app::GenerationWorker worker(o);
  app::ViewerOptions vo;
  vo.text = "";
  vo.estimate_delay_seconds = 0.05;
  app::Viewer viewer({}, kSize, vo, &worker);
  render::InputQueue q;
  app::ImGuiInput input;
  EXPECT_TRUE(frames_until(viewer, *context_, kSize, q, input, [] { return true; }, 3));
  EXPECT_FALSE(viewer.estimate());
  viewer.set_text("a person jumps up and down");
  ASSERT_TRUE(frames_until(viewer, *context_, kSize, q, input, [&] {
    return viewer.estimate() && viewer.estimate()->text == "a person jumps up and down";
  }));
  ASSERT_TRUE(viewer.estimate()->ok) << viewer.estimate()->error;
  frames_until(viewer, *context_, kSize, q, input, [] { return false; }, 3);  // the panel's scroll bar settles
  EXPECT_FALSE(viewer.current());  // nothing generated
  EXPECT_EQ(viewer.history_size(), 0u);
  ASSERT_EQ(viewer.estimate()->untrained.size(), 1u);
  EXPECT_EQ(viewer.estimate()->untrained[0].word, "jump");
  const auto state = nlohmann::json::parse(viewer.state_json());
  EXPECT_EQ(state["histogram"]["bars"], 50);
  EXPECT_EQ(state["estimate"]["tokens"][0], "a/DET");
  EXPECT_EQ(state["estimate"]["untrained"][0]["word"], "jump");
  EXPECT_TRUE(state["samples"].empty());
  ASSERT_TRUE(viewer.rects().count("histogram"));
  ASSERT_TRUE(viewer.rects().count("untrained"));
  // A click on bar 20 (through the queue, press and release between two frames) fixes 80 frames.
  const app::UiRect h = viewer.rects().at("histogram");
  click(q, h.x + (20 + 0.5f) * h.w / 50.0f, h.y + h.h * 0.5f);
  ASSERT_TRUE(frames_until(viewer, *context_, kSize, q, input, [&] { return viewer.fixed_length().has_value(); }, 20));
  EXPECT_EQ(*viewer.fixed_length(), 80);
  // Blank text: the histogram goes.
  viewer.set_text("  ");
  ASSERT_TRUE(frames_until(viewer, *context_, kSize, q, input, [&] { return !viewer.estimate(); }));
}

TEST_F(ViewerFrame, DrawsOnlyWhileSomethingChanges) {
  render::InputQueue q;
  app::ImGuiInput input;
  {
    app::Viewer idle({}, kSize);
    EXPECT_EQ(idle.wait_seconds(), 0.0);  // the first frames settle
    ASSERT_TRUE(frames_until(idle, *context_, kSize, q, input, [] { return false; }, 5) == false);
    EXPECT_TRUE(std::isinf(idle.wait_seconds()));  // an empty scene, no worker: sleep until an event
  }
  app::Viewer playing({synthetic_motion(60)}, kSize);
  frames_until(playing, *context_, kSize, q, input, [] { return false; }, 5);
  EXPECT_EQ(playing.wait_seconds(), 0.0);  // playing: every display frame
  playing.clock().pause();
  EXPECT_TRUE(std::isinf(playing.wait_seconds()));  // paused: nothing moves
}

TEST_F(ViewerFrame, PlaybackBarLabelsDoNotCollide) {
  for (const glm::ivec2 size : {glm::ivec2(1280, 720), glm::ivec2(1920, 1080), glm::ivec2(800, 600)}) {
    app::Viewer viewer({synthetic_motion(196)}, size);
    viewer.clock().seek(123.0f);
    ui_frame(viewer, *context_, size, 0.0);
    const auto& r = viewer.rects();
    const char* row[] = {"play", "loop", "speed_label", "speed", "frame_label"};
    for (const char* a : row) {
      ASSERT_TRUE(r.count(a)) << a;
      EXPECT_LE(r.at(a).x + r.at(a).w, size.x - 10.0f) << a << " runs out of the window at " << size.x;
      for (const char* b : row) {
        if (a == b) continue;
        EXPECT_FALSE(r.at(a).overlaps(r.at(b))) << a << " overlaps " << b << " at " << size.x << "x" << size.y;
      }
    }
    EXPECT_FALSE(r.at("timeline").overlaps(r.at("frame_label")));
  }
}

TEST_F(ViewerFrame, TimelineTabGeneratesPlaysSegmentsAndExports) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  if (!fs::exists("/usr/share/wordnet")) GTEST_SKIP() << "WordNet (wordnet-base) is not installed";
  test::TempDir tmp;
  auto fb = test::make_fixture_contents();
  bundle::write_bundle(tmp.path / "b", fb->contents);
  app::GenerationWorkerOptions o;
  o.bundle_dir = tmp.path / "b";
  o.sampler.threads = 1;
  app::GenerationWorker worker(o);
  app::ViewerOptions vo;
  vo.estimate_delay_seconds = 0.05;
  app::Viewer viewer({}, kSize, vo, &worker);
  render::InputQueue q;
  app::ImGuiInput input;
  viewer.set_timeline_mode(true);
  ASSERT_TRUE(frames_until(viewer, *context_, kSize, q, input, [&] { return viewer.rects().count("tl_text_0") > 0; }, 10));
  EXPECT_TRUE(viewer.timeline_mode());
  // One empty row: Generate refuses with the row's problem.
  EXPECT_FALSE(viewer.generate_timeline());
  EXPECT_EQ(viewer.message(), "row 1: the text is empty");
  app::TimelineRows& rows = viewer.timeline_rows();
  rows.row(0).text = "a man walks forward";
  rows.row(0).length = app::RowLength::Frames;
  rows.row(0).frames = 24;
  ASSERT_TRUE(rows.insert(1));
  rows.row(1).text = "a person kicks with his left leg";
  rows.row(1).length = app::RowLength::Seconds;
  rows.row(1).seconds = 1.2;
  // Each row's histogram arrives from the worker.
  ASSERT_TRUE(frames_until(viewer, *context_, kSize, q, input, [&] {
    const auto s = nlohmann::json::parse(viewer.state_json());
    return !s["timeline"]["rows"][0]["histogram"].is_null() && !s["timeline"]["rows"][1]["histogram"].is_null();
  }));
  EXPECT_TRUE(viewer.rects().count("tl_histogram_1"));
  // A text without a word the model knows: the worker's message, on its row; Generate refuses.
  rows.row(1).text = "xyzzy plugh";
  ASSERT_TRUE(frames_until(viewer, *context_, kSize, q, input, [&] {
    return nlohmann::json::parse(viewer.state_json())["timeline"]["rows"][1]["problem"] != "";
  }));
  EXPECT_EQ(nlohmann::json::parse(viewer.state_json())["timeline"]["rows"][1]["problem"].get<std::string>().rfind("row 2: ", 0), 0u);
  EXPECT_FALSE(viewer.generate_timeline());
  EXPECT_TRUE(viewer.rects().count("tl_problem_1"));
  rows.row(1).text = "a person kicks with his left leg";
  ASSERT_TRUE(frames_until(viewer, *context_, kSize, q, input, [&] {
    return nlohmann::json::parse(viewer.state_json())["timeline"]["ok"] == true;
  }));
  viewer.set_num_samples(2);
  viewer.set_seed(9);
  ASSERT_TRUE(viewer.generate_timeline()) << viewer.message();
  ASSERT_TRUE(frames_until(viewer, *context_, kSize, q, input, [&] { return viewer.current().has_value(); }));
  ASSERT_TRUE(viewer.current()->timeline);
  EXPECT_EQ(viewer.num_motions(), 2);
  EXPECT_EQ(viewer.history_size(), 1u);  // a timeline entry: its rows, transition, seed and count
  EXPECT_EQ(viewer.playing_segment(0), 0);
  ui_frame(viewer, *context_, kSize, 1.3);  // frame 26: the kick (segment 2 starts at frame 24)
  EXPECT_EQ(viewer.playing_segment(0), 1);
  EXPECT_EQ(viewer.playing_segment(1), 1);
  EXPECT_EQ(viewer.playing_segment(2), -1);
  EXPECT_TRUE(viewer.rects().count("playing_segment"));
  // Export: the CLI's files for the selected sample, the timeline file and key frames.
  const fs::path out = tmp.path / "export";
  viewer.request_export(out, false);
  ui_frame(viewer, *context_, kSize, 0.0);
  EXPECT_NE(viewer.export_message().find("6 files"), std::string::npos) << viewer.export_message();
  for (const char* f : {"timeline_00_features.npy", "timeline_00_joints.npy", "timeline_00.bvh", "timeline_00.json",
                        "timeline.txt", "timeline_00_keyframes.png"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_EQ(read_npy(out / "timeline_00_joints.npy").shape, (std::vector<std::size_t>{48, 22, 3}));
  const std::vector<timeline::SegmentSpec> back = timeline::read_timeline(out / "timeline.txt");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].text, "a person kicks with his left leg");
  EXPECT_EQ(back[1].length->value, 1.2);
  std::ifstream jf(out / "timeline_00.json");
  const auto meta = nlohmann::json::parse(jf);
  EXPECT_EQ(meta["boundaries"], nlohmann::json::array({24}));
  EXPECT_EQ(meta["seed"], 9);
  EXPECT_EQ(meta["timeline"], fs::absolute(out / "timeline.txt").string());
  // Reopened from the history after the rows, the seed and the tab changed: the rows come back and
  // the same samples are made, and the entry is not added twice.
  const auto first = viewer.current()->timeline->samples[1].joints.positions;
  rows.row(0).text = "a person waves with the right hand";
  ASSERT_TRUE(rows.remove(1));
  viewer.set_seed(3);
  viewer.set_timeline_mode(false);
  ASSERT_FALSE(viewer.reopen(1));  // past the end
  ASSERT_TRUE(viewer.reopen(0)) << viewer.message();
  EXPECT_TRUE(viewer.timeline_mode());
  ASSERT_EQ(viewer.timeline_rows().size(), 2u);
  EXPECT_EQ(viewer.timeline_rows().row(0).text, "a man walks forward");
  EXPECT_EQ(viewer.timeline_rows().row(1).seconds, 1.2);
  ASSERT_TRUE(worker.wait_idle(300.0));
  ASSERT_TRUE(frames_until(viewer, *context_, kSize, q, input, [&] {
    return viewer.current() && viewer.current()->timeline && viewer.seed() == 9u;
  }));
  EXPECT_EQ(viewer.current()->timeline->samples[1].joints.positions, first);
  EXPECT_EQ(viewer.history_size(), 1u);
}
