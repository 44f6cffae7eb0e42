// The viewer's window contents without the window: Dear ImGui panels (view, playback, generate),
// mouse and key controls, and the motions drawn side by side or overlaid on one clock. The platform
// part (GLFW events, swapping) stays in cmd_view.cpp, so a whole UI frame can also be drawn into an
// OSMesa context (tests).
//
// Typing: the tokens and the length histogram follow the description as it is typed (an estimate
// asked of the worker once the text has rested for ViewerOptions::estimate_delay_seconds), so the
// length can be inspected and fixed before anything is generated.
//
// Drawing on demand: wait_seconds() says how long the window may sleep before the next frame is
// needed (0 while something moves), so an idle or paused viewer costs nothing.
//
// Generating: the Generate panel sends requests to a GenerationWorker (app/generation_worker.h) and
// takes its results each frame, so the window never waits on the networks. Its Timeline tab holds
// rows of (text, length) with a histogram each, estimated on the worker as they are typed; Generate
// there sends N samples of the whole timeline (app/timeline_panel.h has the rows' logic), and
// playback names the segment each sample is in and shows that segment's words' attention. Without a worker, or
// with one whose bundle failed to load, the panel says why and the loaded motions still play.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <glm/vec2.hpp>

#include "app/generation_worker.h"
#include "app/timeline_panel.h"
#include "model/sampler.h"
#include "render/camera.h"
#include "render/figure.h"  // Rect
#include "render/inputs.h"
#include "render/playback.h"
#include "render/render_target.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "render/text.h"

namespace t2m::app {

inline constexpr int kViewerMaxSamples = 8;

// ---- the generating panel's logic, plain functions (unit-tested without GL) ------------------------

// The bar under x when `bars` equal bars span [left, left + width); -1 outside.
int histogram_bar_at(float x, float left, float width, int bars);
// The fixed length (frames) a click on bar `cls` (cls codes) chooses; unset below the sampler's
// minimum (class 0 would be an empty motion) or above its maximum.
std::optional<int> length_of_bar(int cls, int unit_length);
// The generator step whose attention is shown at motion frame `frame`: frame / unit_length, clamped
// to the sample's codes (a motion holds its last pose past its end).
int attention_step(int frame, int unit_length, int codes);
// The attention weights over the cap_len tokens (sos, words, eos) at that step.
std::vector<float> attention_row(const sampler::Sample& sample, int cap_len, int frame, int unit_length);
// Display names of those cap_len entries: "<sos>", the word of each "word/UPOS" token, "<eos>".
std::vector<std::string> attention_labels(const sampler::TextInput& text);

// One caption of a dataset motion opened in the viewer (texts/<id>.txt of a HumanML3D-layout folder).
struct DatasetCaption {
  std::string caption;
  int frames = 0;  // the real length it describes: the whole motion, or its from..to segment
};

struct ViewerOptions {
  bool overlay = false;  // several motions in one scene instead of side by side
  std::string text;      // the description the Generate panel starts with
  double estimate_delay_seconds = 0.25;  // typing pause before the histogram is re-estimated
  // Captions of the (first) loaded dataset motion: offered as the description, their real length
  // marked on the histogram (the paper's Fig. 6).
  std::vector<DatasetCaption> dataset_captions;
  // At most this many frames a second while the worker generates (0: the display's rate). Drawing
  // competes with the networks for the cores: on the project's 2 cores a software-rendered window
  // playing at 60 fps takes 1.3 of them, and each frame drawn during a 60 ms generation of the
  // bundled model cost it ~25 ms (bench/viewer_generate_while_playing.sh: 20 fps 1.5x, 15 fps 1.7x,
  // 12 fps 1.1-1.2x). Playback goes on, coarser, for the fraction of a second a generation takes.
  double fps_while_generating = 12.0;
};

// The captions of a motion file in a HumanML3D-layout folder (<root>/new_joints/<id>.npy or
// new_joint_vecs/<id>.npy, or any file <root>/<sub>/<id>.* with <root>/texts/<id>.txt): each with the
// length it describes, the whole motion (`frames` at `fps`) or its from..to segment. Empty when
// there is no such file; throws t2m::Error naming the file for a malformed one.
std::vector<DatasetCaption> dataset_captions_of(const std::filesystem::path& motion_file, int frames, double fps);

// A screen rectangle in window units (x, y, w, h), for the state dump.
struct UiRect {
  float x = 0, y = 0, w = 0, h = 0;
  bool overlaps(const UiRect& o) const { return x < o.x + o.w && o.x < x + w && y < o.y + o.h && o.y < y + h; }
};

// The shortest time between two drawn frames: the screen's refresh interval, or 1 / fps_while_generating
// while a generation runs (when that is longer and fps_while_generating > 0).
double frame_interval_for(double display_interval, bool generating, double fps_while_generating);

// Whether a frame draws the 3D scene anew (true) or shows the last one again under a fresh UI. While
// a generation runs (and fps_while_generating > 0), the scene is drawn anew once at least half of
// 1 / fps_while_generating has passed since the last one: a software-rendered scene frame takes both
// cores for ~13-18 ms on the project's 2, so the frames of a long generation move the scene at
// fps_while_generating only, and a frame that must show early (an export, the last of --quit-after)
// shows the last scene again. No scene yet: always true.
bool scene_due(bool have_scene, bool generating, double seconds_since_scene, double fps_while_generating);

// Whether a frame is drawn and shown at all. The frame in which a generation starts is not
// (fps_while_generating > 0; a frame that must reach the screen, as the last one of --quit-after
// with its screenshot, always is): its changes (the pressed button, the progress bar) show in the
// next frame, which comes with the result or 1 / fps_while_generating later. Drawn, it took both
// cores for 6-13 ms on the project's 2 (llvmpipe renders a frame when it is shown) right as the
// networks started, and the viewer's 8-sample Generate took 1.3-1.7x `t2m sample`'s time.
bool frame_shown(bool generation_started, double fps_while_generating, bool must_show);

// The viewer's Dear ImGui look (light, rounded); call after ImGui::CreateContext().
void style_viewer();

class Viewer {
 public:
  // Needs a current GL context; `window` is the size in window units (initial framing). `motions`
  // may be empty (generate first). `worker` may be null (no generating) and must outlive the viewer.
  Viewer(std::vector<render::LoadedMotion> motions, glm::ivec2 window, const ViewerOptions& options = {},
         GenerationWorker* worker = nullptr);

  // Between ImGui::NewFrame() and ImGui::Render(): takes finished results, panels, labels, keys, mouse.
  void build_ui(glm::ivec2 window);
  // After build_ui: whether this frame is drawn and shown (frame_shown; a pending export always is).
  // When not, skip draw_scene, ImGui's drawing and the buffer swap.
  bool frame_shown(bool must_show = false) const;
  // Draws the scene into framebuffer 0 (resolved from the MSAA target) and runs a pending export;
  // then draw ImGui on top.
  void draw_scene(glm::ivec2 framebuffer, glm::ivec2 window);
  // Advances motion time by wall-clock seconds.
  void advance(double seconds) { clock_.advance(seconds); }
  // How long the window may wait for events before it must draw again: 0 while playing or while
  // ImGui settles after a change, the time left until a due estimate, a slow tick while the worker
  // runs (the progress bar), infinity when nothing will change without an event.
  double wait_seconds() const;
  // The shortest time between two drawn frames: `display_interval` (the screen's refresh), longer
  // while the worker generates (ViewerOptions::fps_while_generating).
  double frame_interval(double display_interval) const;
  // An input event reached the UI this frame: draw a few more frames while ImGui settles (hover,
  // scrolling, windows sizing themselves).
  void note_input() { settle_frames_ = std::max(settle_frames_, 3); }

  // The UI's state as JSON (text, tokens, histogram, lengths, samples, export, the panels' widget
  // rectangles), for scripted users and tests: t2m view rewrites it whenever it changes.
  std::string state_json() const;
  // Widget rectangles of the last build_ui (window units), by name ("histogram", "generate", ...).
  const std::map<std::string, UiRect>& rects() const { return rects_; }
  // The estimate the histogram and tokens show (the typed text's), if any.
  const std::optional<TextEstimate>& estimate() const { return estimate_; }
  std::optional<int> fixed_length() const { return fixed_length_; }
  int num_samples() const { return num_samples_; }

  // What the Generate button does: sends the description with the panel's settings to the worker.
  // False (with the reason in the panel) when there is no worker or the text is blank.
  bool generate();
  // The panel's settings, as the widgets set them.
  void set_text(const std::string& text);
  void set_num_samples(int n);
  void set_seed(std::uint64_t seed);  // fixed seed
  void set_fixed_length(std::optional<int> frames);
  // The Timeline tab: shown (true) or the single-prompt tab; its rows; what its Generate does (false,
  // with the reason, when there is no worker or a row has a problem).
  void set_timeline_mode(bool on);
  bool timeline_mode() const { return mode_ == Mode::Timeline; }
  TimelineRows& timeline_rows() { return rows_; }
  bool generate_timeline();
  // The segment sample `k` of the current timeline result plays now (-1: no timeline result).
  int playing_segment(int k) const;

  // What the Export button does: the selected sample or all of the current result into `dir` (made
  // if missing), with the panel's file choices; runs in the next draw_scene (it renders with GL).
  void request_export(const std::filesystem::path& dir, bool all);
  const std::string& export_message() const { return export_message_; }

  render::PlaybackClock& clock() { return clock_; }
  render::Camera& camera() { return camera_; }
  const std::optional<GenerationOutcome>& current() const { return current_; }
  const std::string& message() const { return message_; }
  int num_motions() const { return static_cast<int>(motions_.size()); }
  int selected() const { return selected_; }
  std::uint64_t seed() const { return seed_; }
  std::size_t history_size() const { return history_.size(); }
  // Generates history entry `i` again (newest first): a prompt's text, seed, count and length, or a
  // timeline's rows (back in the Timeline tab), transition, seed and count; the same samples as
  // before. False past the end or when nothing can be sent.
  bool reopen(std::size_t i);

 private:
  struct HistoryEntry {
    std::string text;  // a timeline's: its segments' texts joined by ", then "
    std::uint64_t seed = 0;
    int num_samples = 1;
    std::optional<int> length_frames;
    std::vector<timeline::SegmentSpec> timeline;  // non-empty: a timeline's segments
    std::string transition;                       // of a timeline
    bool same_as(const HistoryEntry& o) const;
  };
  enum class ExportWhat { Selected, All };
  enum class Mode { Prompt, Timeline };
  // A timeline row's text as typed and its estimate (the histogram), debounced like the description's.
  struct RowFollow {
    std::string typed;
    std::chrono::steady_clock::time_point typed_at{};
    bool due = false;
    std::uint64_t asked = 0;
    std::optional<TextEstimate> estimate;
  };

  void set_motions(std::vector<render::LoadedMotion> motions, glm::ivec2 window);
  std::vector<render::Rect> cells(glm::ivec2 size, float scale) const;
  float side_width(glm::ivec2 window) const;
  void take_results(glm::ivec2 window);
  void scene_panel();
  void playback_panel(glm::ivec2 window);
  void generate_panel(glm::ivec2 window);
  bool prompt_widget();  // true: Enter in the description
  void timeline_widget();
  void row_histogram(TimelineRow& row, const RowFollow& follow, std::size_t index);
  void follow_rows();
  TimelineTiming timing() const;
  std::vector<render::LoadedMotion> generated_motions() const;
  int result_count() const;
  void timeline_attention_widget();
  void segment_marks(float x0, float y0, float x1, float y1);  // over the playback slider
  void tokens_widget(const sampler::TextInput& text);
  void length_widget();
  void progress_widget(const GenerationStatus& status);
  void samples_widget();
  void attention_widget();
  void export_widget();
  void history_widget();
  void run_export();
  void handle_input();
  void follow_text();  // debounced estimates of the typed text
  void note_rect(const char* name);
  const sampler::LengthDistribution* shown_distribution() const;
  void untrained_widget(const std::vector<bundle::WordCoverage>& words);
  void captions_widget();

  std::vector<render::LoadedMotion> motions_;       // what the scene shows
  std::vector<render::LoadedMotion> file_motions_;  // from --motion, to go back to
  bool showing_generated_ = false;
  std::vector<render::MotionTrack> tracks_;
  render::PlaybackClock clock_;
  render::Camera camera_;
  render::SceneOptions scene_;
  bool follow_ = true;
  bool overlay_ = false;
  render::SceneRenderer renderer_;
  std::unique_ptr<render::RenderTarget> target_;
  bool software_gl_ = false;  // llvmpipe, softpipe, swrast: MSAA off unless asked for
  bool msaa_auto_ = true;     // MSAA on a GPU, none on a software rasteriser
  bool msaa_on_ = true;    // when not automatic
  int target_samples_ = -1;
  std::chrono::steady_clock::time_point scene_drawn_at_{};  // when target_ last got a scene (scene_due)
  glm::ivec2 last_window_{0, 0};

  // Generating.
  using SteadyClock = std::chrono::steady_clock;
  GenerationWorker* worker_ = nullptr;
  char text_[512] = {};
  int num_samples_ = 3;
  std::string transition_ = timeline::kDefaultTransition;  // of the Timeline tab
  bool random_seed_ = true;
  std::uint64_t seed_ = 0;
  std::mt19937_64 seed_source_;
  std::optional<int> fixed_length_;  // frames; unset: sampled per sample
  std::uint64_t pending_id_ = 0;
  // The last request's timing as the user sees it (bench/viewer_generate_while_playing.sh): from
  // Generate to its motions set in the scene, and the frames drawn meanwhile.
  struct GenerationTiming {
    std::uint64_t id = 0;
    int samples = 0;
    double seconds = 0.0;         // Generate -> motions in the scene
    double worker_seconds = 0.0;  // the worker's own time for it (GenerationOutcome::seconds)
    int frames = 0;               // UI frames drawn while it was pending
    double pool_solo_share = 0.0;  // of the runtime pool's stages, run on the worker thread alone
  };
  // Frames drawn per second, over spans of at least a second (the state's "fps").
  SteadyClock::time_point fps_since_{};
  int fps_frames_ = 0;
  double fps_ = 0.0;
  SteadyClock::time_point generate_at_{};
  int frames_while_generating_ = 0;
  std::optional<GenerationTiming> last_timing_;
  std::optional<GenerationOutcome> current_;
  int selected_ = 0;
  std::string message_;  // the last error or notice, shown in the panel
  bool problem_reported_ = false;
  std::vector<HistoryEntry> history_;
  // The typed text's estimate.
  double estimate_delay_ = 0.25;
  double fps_while_generating_ = 12.0;
  std::string typed_;                      // the text as of the last frame
  SteadyClock::time_point typed_at_{};     // when it last changed
  bool estimate_due_ = false;              // changed since the last estimate was asked for
  std::uint64_t estimate_id_ = 0;          // the newest asked for
  std::optional<TextEstimate> estimate_;   // the newest received
  int settle_frames_ = 3;                  // frames still to draw after a change (ImGui settles)
  std::map<std::string, UiRect> rects_;
  std::vector<DatasetCaption> captions_;
  int caption_ = -1;                       // the chosen dataset caption

  // The Timeline tab.
  Mode mode_ = Mode::Prompt;
  bool select_tab_ = false;  // set_timeline_mode: select the tab on the next frame
  TimelineRows rows_;
  std::map<std::uint64_t, RowFollow> follows_;  // by row id

  // Export.
  char export_dir_[512] = "t2m_export";
  int export_what_ = 0;  // ExportWhat
  bool export_joints_ = true, export_features_ = true, export_bvh_ = true, export_png_ = true, export_gif_ = false;
  bool export_glb_ = false;
  int export_fps_ = 20;  // of the joints, BVH and glTF files
  bool export_requested_ = false;
  bool generation_started_ = false;  // by this frame's build_ui (frame_shown)
  std::string export_message_;
  std::unique_ptr<render::Font> font_;
};

}  // namespace t2m::app
