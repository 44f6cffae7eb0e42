#include "app/viewer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>

#include <imgui.h>
#include <nlohmann/json.hpp>

#include "app/sample_export.h"
#include "app/timeline_export.h"
#include "model/dataset/text_lines.h"
#include "app/sample_motion.h"
#include "render/animation.h"
#include "render/gif.h"
#include "render/context.h"
#include "render/gl.h"
#include "skeleton/atomic_file.h"
#include "skeleton/error.h"

namespace t2m::app {
namespace {

namespace fs = std::filesystem;

constexpr float kOrbitPerPixel = 0.006f;
constexpr float kPanPerPixel = 0.0012f;
constexpr float kZoomPerWheel = 0.9f;
constexpr float kPlaybackHeight = 92.0f;  // the playback panel; the scene uses the window above it
constexpr float kPanelMargin = 10.0f;
constexpr float kSideFraction = 0.34f;    // the Generate panel's share of the width, within:
constexpr float kSideMinWidth = 260.0f;
constexpr float kSideMaxWidth = 400.0f;
constexpr float kHistogramHeight = 64.0f;
constexpr int kSmallWindowWidth = 1600;  // below this the open View panel would cover the first sample
constexpr std::size_t kMaxHistory = 50;
const glm::ivec2 kGifSize{480, 360};
constexpr float kDefaultDistance = 4.0f;  // an empty scene: the floor seen from a person's distance

const ImVec4 kUnknownColour(0.80f, 0.16f, 0.12f, 1.0f);
const ImVec4 kCutColour(0.80f, 0.45f, 0.05f, 1.0f);
const ImVec4 kProblemColour(0.75f, 0.10f, 0.10f, 1.0f);
const ImU32 kBarColour = IM_COL32(120, 140, 170, 255);
const ImU32 kBarHover = IM_COL32(70, 100, 150, 255);
const ImU32 kFixedColour = IM_COL32(214, 120, 20, 255);
const ImU32 kSampledColour = IM_COL32(200, 40, 40, 255);
const ImU32 kSelectedColour = IM_COL32(30, 110, 200, 255);
const ImU32 kRealLengthColour = IM_COL32(20, 140, 60, 255);
const ImVec4 kUntrainedColour(0.72f, 0.42f, 0.0f, 1.0f);
constexpr int kSettleFrames = 3;             // frames drawn after a change, for ImGui's layout to settle
constexpr double kBusyTickSeconds = 0.1;     // the progress bar's refresh while the worker runs
constexpr float kRowHistogramHeight = 26.0f;  // a timeline row's histogram: small, one per row
const ImU32 kSegmentColour = IM_COL32(150, 60, 170, 255);  // segment starts and the playing segment

std::string word_of(const std::string& token) { return token.substr(0, token.find('/')); }

// Bundles' lengths are in frames; the UI speaks seconds.
double seconds_of_frames(int frames, double fps) { return frames / fps; }

}  // namespace

// ---- plain functions ---------------------------------------------------------------------------

int histogram_bar_at(float x, float left, float width, int bars) {
  if (bars <= 0 || !(width > 0.0f) || !(x >= left) || !(x < left + width)) return -1;
  const int bar = static_cast<int>((x - left) / width * static_cast<float>(bars));
  return std::clamp(bar, 0, bars - 1);
}

std::optional<int> length_of_bar(int cls, int unit_length) {
  if (unit_length <= 0) return std::nullopt;
  const int frames = cls * unit_length;
  if (frames < sampler::kMinFrames || frames > sampler::kMaxFrames) return std::nullopt;
  return frames;
}

int attention_step(int frame, int unit_length, int codes) {
  if (codes <= 0 || unit_length <= 0) return 0;
  return std::clamp(frame / unit_length, 0, codes - 1);
}

std::vector<float> attention_row(const sampler::Sample& sample, int cap_len, int frame, int unit_length) {
  if (cap_len <= 0 || sample.codes <= 0 ||
      sample.attention.size() != static_cast<std::size_t>(sample.codes) * static_cast<std::size_t>(cap_len))
    return {};
  const int step = attention_step(frame, unit_length, sample.codes);
  const auto first = sample.attention.begin() + static_cast<std::ptrdiff_t>(step) * cap_len;
  return std::vector<float>(first, first + cap_len);
}

std::vector<std::string> attention_labels(const sampler::TextInput& text) {
  std::vector<std::string> out;
  out.push_back("<sos>");
  for (const auto& t : text.tokens) out.push_back(word_of(t));
  out.push_back("<eos>");
  out.resize(static_cast<std::size_t>(std::max(text.cap_len, 0)), "");
  return out;
}

std::vector<DatasetCaption> dataset_captions_of(const fs::path& motion_file, int frames, double fps) {
  std::string id = motion_file.filename().string();
  id = id.substr(0, id.find('.'));
  const fs::path texts = motion_file.parent_path().parent_path() / "texts" / (id + ".txt");
  std::error_code ec;
  if (id.empty() || !fs::is_regular_file(texts, ec)) return {};
  std::vector<DatasetCaption> out;
  for (const dataset::TextLine& line : dataset::read_text_file(texts)) {
    DatasetCaption c;
    c.caption = line.caption;
    // A timed caption (from < to) describes a segment: its length, as the official loader cuts it.
    c.frames = line.to > line.from ? static_cast<int>(std::lround((line.to - line.from) * fps)) : frames;
    c.frames = std::clamp(c.frames, 0, frames);
    out.push_back(std::move(c));
  }
  return out;
}

void style_viewer() {
  ImGui::StyleColorsLight();
  ImGuiStyle& style = ImGui::GetStyle();
  style.WindowRounding = 6.0f;
  style.FrameRounding = 4.0f;
  style.WindowBorderSize = 0.0f;
}

// ---- the viewer ----------------------------------------------------------------------------------

Viewer::Viewer(std::vector<render::LoadedMotion> motions, glm::ivec2 window, const ViewerOptions& options,
               GenerationWorker* worker)
    : overlay_(options.overlay), worker_(worker), seed_source_(std::random_device{}()) {
  std::snprintf(text_, sizeof text_, "%s", options.text.c_str());
  estimate_delay_ = std::max(options.estimate_delay_seconds, 0.0);
  fps_while_generating_ = std::max(options.fps_while_generating, 0.0);
  captions_ = options.dataset_captions;
  for (std::size_t i = 0; i < captions_.size(); ++i)
    if (captions_[i].caption == options.text) caption_ = static_cast<int>(i);
  // The starting text is estimated at once (no typing to wait for).
  typed_ = text_;
  typed_at_ = SteadyClock::now() - std::chrono::duration_cast<SteadyClock::duration>(
                                       std::chrono::duration<double>(estimate_delay_));
  estimate_due_ = true;
  software_gl_ = render::is_software_renderer();
  file_motions_ = motions;
  last_window_ = window;
  set_motions(std::move(motions), window);
}

void Viewer::set_motions(std::vector<render::LoadedMotion> motions, glm::ivec2 window) {
  motions_ = std::move(motions);
  tracks_.clear();
  int frames = 1;
  for (const auto& m : motions_) {
    render::MotionTrack t = render::track_of(m);
    render::validate_track(t);
    render::ensure_contacts(t);
    tracks_.push_back(std::move(t));
    frames = std::max(frames, m.joints.num_frames);
  }
  const bool was_playing = clock_.playing();
  const float speed = clock_.speed();
  const bool loop = clock_.loop();
  clock_ = render::PlaybackClock(frames, motions_.empty() ? 20.0f : motions_[0].joints.fps);
  clock_.set_speed(speed);
  clock_.set_loop(loop);
  if (!was_playing) clock_.pause();
  camera_.set_preset(render::ViewPreset::ThreeQuarter);
  if (tracks_.empty()) {
    camera_.target = glm::vec3(0.0f, 0.9f, 0.0f);
    camera_.distance = kDefaultDistance;
    camera_.fit_clip_planes();
    return;
  }
  // One distance at which every pose of every motion fits its cell around its root, so following
  // the root never cuts a body off.
  const auto c = cells(window, 1.0f);
  const float aspect = static_cast<float>(c[0].w) / std::max(c[0].h, 1);
  float distance = 0.0f, height = 0.0f;
  for (const auto& t : tracks_)
    for (const auto& p : t.motion->positions) height = std::max(height, p.y);
  camera_.target.y = height * 0.5f;
  for (const auto& t : tracks_)
    for (int f = 0; f < t.motion->num_frames; f += 4) {
      const glm::vec3 root = t.motion->at(f, 0);
      camera_.target.x = root.x;
      camera_.target.z = root.z;
      std::vector<glm::vec3> pts(t.motion->frame(f), t.motion->frame(f) + t.motion->num_joints);
      pts.push_back({root.x, 0.0f, root.z});
      pts.push_back({root.x, height, root.z});
      distance = std::max(distance, camera_.fit_distance(pts, aspect, 0.25f));
    }
  camera_.distance = distance;
  camera_.fit_clip_planes();
}

float Viewer::side_width(glm::ivec2 window) const {
  return std::clamp(window.x * kSideFraction, kSideMinWidth, kSideMaxWidth);
}

std::vector<render::Rect> Viewer::cells(glm::ivec2 size, float scale) const {
  // `size` is in pixels, `scale` pixels per window unit; the panels are laid out in window units.
  const int reserved_y = static_cast<int>((kPlaybackHeight + 2.0f * kPanelMargin) * scale);
  const glm::ivec2 window(static_cast<int>(size.x / scale), static_cast<int>(size.y / scale));
  const int reserved_x = static_cast<int>((side_width(window) + kPanelMargin) * scale);
  const glm::ivec2 area(std::max(size.x - reserved_x, 16), std::max(size.y - reserved_y, 16));
  if (overlay_ || tracks_.size() <= 1) return {{0, 0, area.x, area.y}};
  return render::grid_cells(static_cast<int>(tracks_.size()), area);
}

// ---- generating ------------------------------------------------------------------------------------

void Viewer::set_text(const std::string& text) { std::snprintf(text_, sizeof text_, "%s", text.c_str()); }
void Viewer::set_num_samples(int n) { num_samples_ = std::clamp(n, 1, kViewerMaxSamples); }
void Viewer::set_seed(std::uint64_t seed) {
  random_seed_ = false;
  seed_ = seed;
}
void Viewer::set_fixed_length(std::optional<int> frames) { fixed_length_ = frames; }
void Viewer::request_export(const std::filesystem::path& dir, bool all) {
  std::snprintf(export_dir_, sizeof export_dir_, "%s", dir.string().c_str());
  export_what_ = static_cast<int>(all ? ExportWhat::All : ExportWhat::Selected);
  export_requested_ = true;
}

bool Viewer::generate() {
  if (!worker_) {
    message_ = "no model bundle: generating is off";
    return false;
  }
  const std::string text = text_;
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    message_ = "type a description first";
    return false;
  }
  if (random_seed_) seed_ = seed_source_() >> 1;  // shown, so the result can be reproduced
  GenerationRequest r;
  r.text = text;
  r.num_samples = num_samples_;
  r.seed = seed_;
  r.length_frames = fixed_length_;
  worker_->cancel();  // the newest request is the one the user waits for
  generate_at_ = SteadyClock::now();
  frames_while_generating_ = 0;
  pending_id_ = worker_->submit(r);
  generation_started_ = true;
  message_.clear();
  return true;
}

void Viewer::set_timeline_mode(bool on) {
  mode_ = on ? Mode::Timeline : Mode::Prompt;
  select_tab_ = true;
}

TimelineTiming Viewer::timing() const {
  TimelineTiming t;
  const sampler::LengthDistribution* d = shown_distribution();
  for (const auto& [id, f] : follows_)
    if (!d && f.estimate && f.estimate->ok && f.estimate->distribution) d = &*f.estimate->distribution;
  if (d) {
    t.fps = d->fps;
    t.unit_length = d->unit_length;
  }
  return t;
}

bool Viewer::generate_timeline() {
  if (!worker_) {
    message_ = "no model bundle: generating is off";
    return false;
  }
  for (const std::string& p : row_problems(rows_, timing()))
    if (!p.empty()) {
      message_ = p;
      return false;
    }
  if (random_seed_) seed_ = seed_source_() >> 1;
  const timeline::TimelineRequest tr = timeline_request(rows_, num_samples_, seed_, transition_);
  GenerationRequest r;
  r.num_samples = tr.num_samples;
  r.seed = tr.seed;
  r.timeline = tr.segments;
  r.transition = tr.transition;
  for (const auto& seg : tr.segments) r.text += (r.text.empty() ? "" : ", then ") + seg.text;  // a label
  worker_->cancel();
  pending_id_ = worker_->submit(r);
  generation_started_ = true;
  message_.clear();
  return true;
}

int Viewer::result_count() const {
  if (!current_) return 0;
  return static_cast<int>(current_->timeline ? current_->timeline->samples.size() : current_->result.samples.size());
}

int Viewer::playing_segment(int k) const {
  if (!current_ || !current_->timeline || k < 0 || k >= result_count()) return -1;
  const timeline::TimelineSample& s = current_->timeline->samples[static_cast<std::size_t>(k)];
  return segment_at(s.segments, std::min(clock_.frame(), std::max(s.frames - 1, 0)));
}

std::vector<render::LoadedMotion> Viewer::generated_motions() const {
  std::vector<render::LoadedMotion> motions;
  if (!current_) return motions;
  const std::string skeleton = worker_->skeleton();
  char label[96];
  if (current_->timeline) {
    for (const auto& s : current_->timeline->samples) {
      std::snprintf(label, sizeof label, "timeline %d  %.1f s", s.index + 1, seconds_of_frames(s.frames, s.features.fps));
      motions.push_back(loaded_from_generated(s.features, s.joints, skeleton, label));
    }
    return motions;
  }
  for (const auto& s : current_->result.samples) {
    std::snprintf(label, sizeof label, "sample %d  %.1f s", s.index + 1, seconds_of_frames(s.frames, s.features.fps));
    motions.push_back(loaded_from_sample(s, skeleton, label));
  }
  return motions;
}

void Viewer::take_results(glm::ivec2 window) {
  if (!worker_) return;
  if (std::optional<TextEstimate> e = worker_->poll_estimate()) {
    if (e->id == estimate_id_) {
      estimate_ = std::move(*e);
      settle_frames_ = kSettleFrames;
    }
  }
  for (const TimelineRow& row : rows_.rows()) {
    RowFollow& f = follows_[row.id];
    if (std::optional<TextEstimate> e = worker_->poll_estimate(row.id))
      if (e->id == f.asked) {
        f.estimate = std::move(*e);
        settle_frames_ = kSettleFrames;
      }
  }
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    // The worker's word on the text: shown on the row, and Generate waits for a fix.
    TimelineRow& row = rows_.row(i);
    const RowFollow& f = follows_[row.id];
    row.text_error = f.estimate && !f.estimate->ok && f.estimate->text == row.text ? f.estimate->error : "";
  }
  while (std::optional<GenerationOutcome> out = worker_->poll()) {
    if (out->id != pending_id_) continue;  // superseded
    pending_id_ = 0;
    if (!out->ok) {
      message_ = out->error;
      std::fprintf(stderr, "viewer: %s\n", out->error.c_str());
      continue;
    }
    {
      HistoryEntry h;
      h.text = out->request.text;
      h.seed = out->request.seed;
      h.num_samples = out->request.num_samples;
      if (out->timeline) {
        h.timeline = out->request.timeline;
        h.transition = out->request.transition;
      } else {
        h.length_frames = out->request.length_frames;
      }
      history_.erase(std::remove_if(history_.begin(), history_.end(), [&](const HistoryEntry& e) { return e.same_as(h); }),
                     history_.end());
      history_.insert(history_.begin(), h);
      if (history_.size() > kMaxHistory) history_.pop_back();
    }
    current_ = std::move(*out);
    settle_frames_ = kSettleFrames;
    selected_ = 0;
    showing_generated_ = true;
    set_motions(generated_motions(), window);
    clock_.seek(0.0f);
    clock_.play();
    last_timing_ = GenerationTiming{current_->id, result_count(),
                                    std::chrono::duration<double>(SteadyClock::now() - generate_at_).count(),
                                    current_->seconds, frames_while_generating_,
                                    current_->pool_stages ? static_cast<double>(current_->pool_solo) /
                                                                static_cast<double>(current_->pool_stages)
                                                          : 0.0};
  }
}

// ---- following the text, drawing on demand, the state dump -----------------------------------------

void Viewer::follow_text() {
  const std::string text = text_;
  const auto now = SteadyClock::now();
  if (text != typed_) {
    typed_ = text;
    typed_at_ = now;
    estimate_due_ = true;
  }
  if (!estimate_due_ || !worker_) return;
  if (std::chrono::duration<double>(now - typed_at_).count() < estimate_delay_) return;
  estimate_due_ = false;
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    estimate_.reset();
    estimate_id_ = 0;
    settle_frames_ = kSettleFrames;
    return;
  }
  estimate_id_ = worker_->estimate(text);  // on the worker, ahead of any queued generation
}

void Viewer::follow_rows() {
  const auto now = SteadyClock::now();
  for (const TimelineRow& row : rows_.rows()) {
    RowFollow& f = follows_[row.id];
    if (row.text != f.typed) {
      f.typed = row.text;
      f.typed_at = now;
      f.due = true;
    }
    if (!f.due || !worker_) continue;
    if (std::chrono::duration<double>(now - f.typed_at).count() < estimate_delay_) continue;
    f.due = false;
    if (row.text.find_first_not_of(" \t\r\n") == std::string::npos) {
      f.estimate.reset();
      f.asked = 0;
      settle_frames_ = kSettleFrames;
      continue;
    }
    f.asked = worker_->estimate(row.text, row.id);  // on the worker, never here
  }
  // Rows removed: forget them.
  for (auto it = follows_.begin(); it != follows_.end();)
    it = std::any_of(rows_.rows().begin(), rows_.rows().end(), [&](const TimelineRow& r) { return r.id == it->first; })
             ? std::next(it)
             : follows_.erase(it);
}

double Viewer::wait_seconds() const {
  if (settle_frames_ > 0 || export_requested_) return 0.0;
  if (clock_.playing() && clock_.num_frames() > 1) return 0.0;
  double wait = std::numeric_limits<double>::infinity();
  if (estimate_due_ && worker_) {
    const double since = std::chrono::duration<double>(SteadyClock::now() - typed_at_).count();
    wait = std::max(estimate_delay_ - since, 0.0);
  }
  for (const auto& [id, f] : follows_)
    if (f.due && worker_) {
      const double since = std::chrono::duration<double>(SteadyClock::now() - f.typed_at).count();
      wait = std::min(wait, std::max(estimate_delay_ - since, 0.0));
    }
  if (worker_) {
    const GenerationStatus st = worker_->status();
    if (st.busy() || st.phase == GenerationPhase::Loading) wait = std::min(wait, kBusyTickSeconds);
  }
  return wait;
}

double frame_interval_for(double display_interval, bool generating, double fps_while_generating) {
  if (!generating || !(fps_while_generating > 0.0)) return display_interval;
  return std::max(display_interval, 1.0 / fps_while_generating);
}

bool scene_due(bool have_scene, bool generating, double seconds_since_scene, double fps_while_generating) {
  if (!have_scene || !generating || !(fps_while_generating > 0.0)) return true;
  return seconds_since_scene >= 0.5 / fps_while_generating;
}

bool frame_shown(bool generation_started, double fps_while_generating, bool must_show) {
  return must_show || !generation_started || !(fps_while_generating > 0.0);
}

bool Viewer::frame_shown(bool must_show) const {
  return app::frame_shown(generation_started_, fps_while_generating_, must_show || export_requested_);
}

double Viewer::frame_interval(double display_interval) const {
  return frame_interval_for(display_interval, worker_ && worker_->status().busy(), fps_while_generating_);
}

void Viewer::note_rect(const char* name) {
  const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
  rects_[name] = UiRect{a.x, a.y, b.x - a.x, b.y - a.y};
}

const sampler::LengthDistribution* Viewer::shown_distribution() const {
  // The typed text's estimate; the last generated one until an estimate arrives.
  if (estimate_ && estimate_->ok && estimate_->distribution) return &*estimate_->distribution;
  if (current_ && current_->distribution) return &*current_->distribution;
  return nullptr;
}

std::string Viewer::state_json() const {
  using nlohmann::json;
  json j;
  j["text"] = std::string(text_);
  if (worker_) {
    const GenerationStatus st = worker_->status();
    j["phase"] = phase_name(st.phase);
    j["busy"] = st.busy();
  } else {
    j["phase"] = phase_name(GenerationPhase::Unavailable);
    j["busy"] = false;
  }
  auto coverage = [](const std::vector<bundle::WordCoverage>& words) {
    json a = json::array();
    for (const auto& c : words) a.push_back({{"word", c.word}, {"nearest", c.nearest}});
    return a;
  };
  if (estimate_) {
    json e;
    e["text"] = estimate_->text;
    e["ok"] = estimate_->ok;
    e["error"] = estimate_->error;
    e["tokens"] = estimate_->input.tokens;
    e["unknown"] = estimate_->input.unknown_words;
    e["untrained"] = coverage(estimate_->untrained);
    e["coverage_known"] = estimate_->coverage_known;
    j["estimate"] = e;
  } else {
    j["estimate"] = nullptr;
  }
  if (const sampler::LengthDistribution* d = shown_distribution()) {
    j["histogram"] = {{"bars", d->probabilities.size()}, {"unit_length", d->unit_length}, {"fps", d->fps},
                      {"most_likely_class", d->most_likely_class()}};
  } else {
    j["histogram"] = nullptr;
  }
  j["fixed_length"] = fixed_length_ ? json(*fixed_length_) : json(nullptr);
  j["num_samples"] = num_samples_;
  j["seed"] = seed_;
  j["random_seed"] = random_seed_;
  json samples = json::array();
  if (current_) {
    j["generated_text"] = current_->result.text.text;
    j["untrained"] = coverage(current_->untrained);
    for (const auto& smp : current_->result.samples)
      samples.push_back({{"frames", smp.frames}, {"length_sampled", smp.length_sampled}});
  }
  // The Timeline tab: its rows with their problems and histograms, and a timeline result's samples
  // with their segments and the one each plays now.
  j["mode"] = mode_ == Mode::Timeline ? "timeline" : "prompt";
  {
    const TimelineTiming t = timing();
    const std::vector<std::string> problems = row_problems(rows_, t);
    json rows = json::array();
    for (std::size_t i = 0; i < rows_.size(); ++i) {
      const TimelineRow& r = rows_.rows()[i];
      const auto f = follows_.find(r.id);
      const bool hist = f != follows_.end() && f->second.estimate && f->second.estimate->ok &&
                        f->second.estimate->distribution && f->second.estimate->text == r.text;
      rows.push_back({{"text", r.text},
                      {"length", r.length == RowLength::Automatic ? "automatic"
                                 : r.length == RowLength::Seconds ? "seconds"
                                                                  : "frames"},
                      {"seconds", r.seconds},
                      {"frames", r.frames},
                      {"problem", problems[i]},
                      {"histogram", hist ? json(f->second.estimate->distribution->probabilities.size()) : json(nullptr)}});
    }
    j["timeline"] = {{"rows", rows}, {"ok", timeline_ok(rows_, t)}};
  }
  if (current_ && current_->timeline) {
    json tl = json::array();
    for (const auto& smp : current_->timeline->samples) {
      json starts = json::array();
      for (const auto& g : smp.segments) starts.push_back(g.start_frame);
      tl.push_back({{"frames", smp.frames}, {"starts", starts}, {"playing_segment", playing_segment(smp.index)}});
      samples.push_back({{"frames", smp.frames}, {"length_sampled", false}});
    }
    json texts = json::array();
    for (const auto& t : current_->timeline->texts) texts.push_back(t.text);
    j["timeline_result"] = {{"samples", tl}, {"texts", texts}};
  } else {
    j["timeline_result"] = nullptr;
  }
  j["samples"] = samples;
  j["selected"] = selected_;
  j["motions"] = motions_.size();
  j["playing"] = clock_.playing();
  j["num_frames"] = clock_.num_frames();
  j["message"] = message_;
  j["export_message"] = export_message_;
  j["export_dir"] = std::string(export_dir_);
  j["history"] = history_.size();
  j["fps"] = fps_;  // frames drawn per second over the last span of a second or more
  if (last_timing_) {
    const GenerationTiming& t = *last_timing_;
    j["last_generation"] = {{"id", t.id},
                            {"samples", t.samples},
                            {"seconds", t.seconds},
                            {"worker_seconds", t.worker_seconds},
                            {"frames_drawn", t.frames},
                            {"pool_solo_share", t.pool_solo_share},
                            {"fps", t.seconds > 0.0 ? t.frames / t.seconds : 0.0}};
  } else {
    j["last_generation"] = nullptr;
  }
  j["idle"] = wait_seconds() > 0.0;  // settled: nothing will change until an event
  json captions = json::array();
  for (const auto& c : captions_) captions.push_back({{"caption", c.caption}, {"frames", c.frames}});
  j["dataset_captions"] = captions;
  j["dataset_caption"] = caption_;
  json rects = json::object();
  for (const auto& [name, r] : rects_) rects[name] = {r.x, r.y, r.w, r.h};
  j["rects"] = rects;
  return j.dump();
}

// ---- panels ---------------------------------------------------------------------------------------

void Viewer::playback_panel(glm::ivec2 window) {
  ImGui::SetNextWindowPos(ImVec2(kPanelMargin, window.y - kPlaybackHeight - kPanelMargin), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(window.x - 2.0f * kPanelMargin, kPlaybackHeight), ImGuiCond_Always);
  ImGui::Begin("Playback", nullptr, ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoCollapse);
  // One row of controls, each placed after the previous one's full extent (label included) with a
  // gap, so no label runs into the next control at any window width.
  const float gap = ImGui::GetStyle().ItemSpacing.x * 3.0f;
  if (ImGui::Button(clock_.playing() ? "Pause" : "Play", ImVec2(64, 0))) clock_.toggle();
  note_rect("play");
  ImGui::SameLine();
  if (ImGui::ArrowButton("##back", ImGuiDir_Left)) clock_.step(-1);
  ImGui::SameLine();
  if (ImGui::ArrowButton("##fwd", ImGuiDir_Right)) clock_.step(1);
  ImGui::SameLine(0.0f, gap);
  bool loop = clock_.loop();
  if (ImGui::Checkbox("Loop", &loop)) clock_.set_loop(loop);
  note_rect("loop");
  ImGui::SameLine(0.0f, gap);
  ImGui::AlignTextToFramePadding();
  ImGui::TextUnformatted("Speed");
  note_rect("speed_label");
  ImGui::SameLine();
  float speed = clock_.speed();
  ImGui::SetNextItemWidth(120.0f);
  if (ImGui::SliderFloat("##speed", &speed, render::PlaybackClock::kMinSpeed, render::PlaybackClock::kMaxSpeed, "%.2fx"))
    clock_.set_speed(speed);
  note_rect("speed");
  ImGui::SameLine(0.0f, gap);
  char where[160];
  std::snprintf(where, sizeof where, "frame %d / %d    %.2f s / %.2f s    %.4g fps", clock_.frame(),
                clock_.num_frames() - 1, clock_.seconds(), clock_.duration(), clock_.fps());
  // A narrow window drops the rate rather than clip the position.
  if (ImGui::GetCursorPosX() + ImGui::CalcTextSize(where).x > ImGui::GetWindowContentRegionMax().x)
    std::snprintf(where, sizeof where, "frame %d / %d  %.2f s", clock_.frame(), clock_.num_frames() - 1,
                  clock_.seconds());
  ImGui::TextUnformatted(where);
  note_rect("frame_label");
  float position = clock_.position();
  ImGui::SetNextItemWidth(-1.0f);
  if (ImGui::SliderFloat("##timeline", &position, 0.0f, static_cast<float>(clock_.num_frames() - 1), "")) {
    clock_.pause();
    clock_.seek(position);
  }
  note_rect("timeline");
  segment_marks(ImGui::GetItemRectMin().x, ImGui::GetItemRectMin().y, ImGui::GetItemRectMax().x,
                ImGui::GetItemRectMax().y);
  ImGui::End();
}

void Viewer::segment_marks(float x0, float y0, float x1, float y1) {
  // The selected timeline sample's segment starts over the playback slider, where its grab's centre
  // would stand at that frame (ImGui's slider: 2 px padding, a grab of GrabMinSize).
  if (!current_ || !current_->timeline || !showing_generated_ || clock_.num_frames() < 2) return;
  const timeline::TimelineSample& s = current_->timeline->samples[static_cast<std::size_t>(selected_)];
  const float grab = ImGui::GetStyle().GrabMinSize, pad = 2.0f;
  const float left = x0 + pad + grab * 0.5f, usable = (x1 - x0) - 2.0f * pad - grab;
  ImDrawList* draw = ImGui::GetWindowDrawList();
  for (std::size_t j = 1; j < s.segments.size(); ++j) {
    const float x = left + usable * static_cast<float>(s.segments[j].start_frame) / static_cast<float>(clock_.num_frames() - 1);
    draw->AddLine(ImVec2(x, y0), ImVec2(x, y1), kSegmentColour, 2.0f);
  }
}

void Viewer::scene_panel() {
  ImGui::SetNextWindowPos(ImVec2(kPanelMargin, kPanelMargin), ImGuiCond_FirstUseEver);
  // Open, the panel would hide part of the first sample: it starts folded unless the window is wide.
  ImGui::SetNextWindowCollapsed(last_window_.x < kSmallWindowWidth, ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowBgAlpha(0.85f);
  ImGui::Begin("View", nullptr, ImGuiWindowFlags_AlwaysAutoResize);
  ImGui::TextUnformatted("Camera");
  if (ImGui::Button("Front")) camera_.set_preset(render::ViewPreset::Front);
  ImGui::SameLine();
  if (ImGui::Button("Side")) camera_.set_preset(render::ViewPreset::Side);
  ImGui::SameLine();
  if (ImGui::Button("Top")) camera_.set_preset(render::ViewPreset::Top);
  ImGui::SameLine();
  if (ImGui::Button("3/4")) camera_.set_preset(render::ViewPreset::ThreeQuarter);
  ImGui::Checkbox("Follow the root", &follow_);
  if (tracks_.size() > 1) ImGui::Checkbox("Overlay (else side by side)", &overlay_);
  ImGui::Separator();
  ImGui::Checkbox("Trajectory", &scene_.trajectory);
  ImGui::Checkbox("Foot contacts", &scene_.contacts);
  ImGui::Checkbox("Shadows", &scene_.shadow);
  ImGui::Checkbox("Smooth edges: automatic", &msaa_auto_);
  if (!msaa_auto_) {
    ImGui::SameLine();
    ImGui::Checkbox("on", &msaa_on_);
  }
  ImGui::SliderInt("Onion skin", &scene_.onion_count, 0, 5);
  if (!file_motions_.empty() && current_) {
    if (showing_generated_ ? ImGui::Button("Show the loaded files") : ImGui::Button("Show the generated samples")) {
      showing_generated_ = !showing_generated_;
      if (showing_generated_) {
        set_motions(generated_motions(), last_window_);
      } else {
        set_motions(file_motions_, last_window_);
      }
    }
  }
  ImGui::TextDisabled("drag: orbit, right-drag: pan, wheel: zoom");
  ImGui::TextDisabled("space: play/pause, left/right: step");
  ImGui::End();
}

void Viewer::untrained_widget(const std::vector<bundle::WordCoverage>& words) {
  if (words.empty()) return;
  ImGui::PushStyleColor(ImGuiCol_Text, kUntrainedColour);
  std::string line = "Not in the training captions: ";
  for (std::size_t i = 0; i < words.size(); ++i) line += (i ? ", " : "") + words[i].word;
  ImGui::TextWrapped("%s", line.c_str());
  ImGui::PopStyleColor();
  note_rect("untrained");
  for (const auto& c : words)
    if (!c.nearest.empty()) {
      std::string near;
      for (std::size_t i = 0; i < c.nearest.size(); ++i) near += (i ? ", " : "") + c.nearest[i];
      ImGui::TextDisabled("  %s: try %s", c.word.c_str(), near.c_str());
    }
}

void Viewer::captions_widget() {
  if (captions_.empty()) return;
  const char* preview = caption_ >= 0 ? captions_[static_cast<std::size_t>(caption_)].caption.c_str()
                                      : "(a caption of the loaded motion)";
  ImGui::SetNextItemWidth(-1.0f);
  if (ImGui::BeginCombo("##captions", preview)) {
    for (std::size_t i = 0; i < captions_.size(); ++i) {
      char label[600];
      std::snprintf(label, sizeof label, "%s##c%zu", captions_[i].caption.c_str(), i);
      if (ImGui::Selectable(label, static_cast<int>(i) == caption_)) {
        caption_ = static_cast<int>(i);
        set_text(captions_[i].caption);
      }
    }
    ImGui::EndCombo();
  }
  note_rect("captions");
}

void Viewer::tokens_widget(const sampler::TextInput& text) {
  // Tokens flow like words, wrapping at the panel's edge.
  const float right = ImGui::GetWindowPos().x + ImGui::GetWindowContentRegionMax().x;
  bool first = true;
  auto place = [&](const std::string& s) {
    if (!first) {
      ImGui::SameLine();
      if (ImGui::GetCursorScreenPos().x + ImGui::CalcTextSize(s.c_str()).x > right) ImGui::NewLine();
    }
    first = false;
  };
  for (const auto& t : text.tokens) {
    const std::string word = word_of(t);
    const bool unknown = std::find(text.unknown_words.begin(), text.unknown_words.end(), word) != text.unknown_words.end();
    const bundle::WordCoverage* untrained = nullptr;
    if (estimate_ && estimate_->ok && &estimate_->input == &text) {
      for (const auto& c : estimate_->untrained)
        if (c.word == word) untrained = &c;
    } else if (current_ && &current_->result.text == &text) {
      for (const auto& c : current_->untrained)
        if (c.word == word) untrained = &c;
    }
    place(t);
    if (unknown) {
      ImGui::TextColored(kUnknownColour, "%s?", t.c_str());
      if (ImGui::IsItemHovered()) ImGui::SetTooltip("not in the model's vocabulary: read as 'unk'");
    } else if (untrained) {
      ImGui::TextColored(kUntrainedColour, "%s*", t.c_str());
      if (ImGui::IsItemHovered()) {
        std::string near;
        for (std::size_t i = 0; i < untrained->nearest.size(); ++i) near += (i ? ", " : "") + untrained->nearest[i];
        ImGui::SetTooltip("no training caption has '%s': the model never learned a motion for it%s%s", word.c_str(),
                          near.empty() ? "" : "\nnearest trained words: ", near.c_str());
      }
    } else {
      ImGui::TextUnformatted(t.c_str());
    }
  }
  if (text.dropped_tokens > 0) {
    const std::string cut = "+" + std::to_string(text.dropped_tokens) + " cut";
    place(cut);
    ImGui::TextColored(kCutColour, "%s", cut.c_str());
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip("the model reads at most 20 tokens: the last %d were cut", text.dropped_tokens);
  }
}

void Viewer::length_widget() {
  const sampler::LengthDistribution* d = shown_distribution();
  const double fps = d ? d->fps : 20.0;
  bool automatic = !fixed_length_;
  const bool toggled = ImGui::Checkbox("automatic", &automatic);
  note_rect("automatic");
  if (toggled) {
    if (automatic) {
      fixed_length_.reset();
    } else {
      int frames = 64;
      if (current_ && !current_->result.samples.empty())
        frames = current_->result.samples[static_cast<std::size_t>(selected_)].frames;
      fixed_length_ = std::clamp(frames, sampler::kMinFrames, sampler::kMaxFrames);
    }
  }
  if (fixed_length_) {
    ImGui::SameLine();
    float seconds = static_cast<float>(seconds_of_frames(*fixed_length_, fps));
    ImGui::SetNextItemWidth(-1.0f);
    if (ImGui::SliderFloat("##length", &seconds, static_cast<float>(sampler::kMinFrames / fps),
                           static_cast<float>(sampler::kMaxFrames / fps), "fixed: %.1f s")) {
      const int unit = d ? d->unit_length : 4;
      fixed_length_ = std::clamp(static_cast<int>(std::lround(seconds * fps / unit)) * unit, sampler::kMinFrames,
                                 sampler::kMaxFrames);
    }
    note_rect("fixed_length");
  }
  if (!d) {
    const bool no_estimator = (current_ && !current_->distribution) || (estimate_ && estimate_->ok);
    ImGui::TextDisabled(no_estimator ? "(this bundle has no length estimator)"
                        : estimate_due_ || (estimate_id_ != 0 && !estimate_) ? "(estimating the length...)"
                                                                             : "(type a description: its likely lengths show here)");
    return;
  }
  // The estimator's distribution in seconds; click a bar to fix that length.
  const int bars = static_cast<int>(d->probabilities.size());
  const float width = ImGui::GetContentRegionAvail().x;
  const ImVec2 origin = ImGui::GetCursorScreenPos();
  ImGui::InvisibleButton("##histogram", ImVec2(width, kHistogramHeight));
  note_rect("histogram");
  const bool hovered = ImGui::IsItemHovered();
  const int hover_bar = hovered ? histogram_bar_at(ImGui::GetIO().MousePos.x, origin.x, width, bars) : -1;
  if (hover_bar >= 0 && ImGui::IsItemClicked(ImGuiMouseButton_Left))
    if (std::optional<int> frames = length_of_bar(hover_bar, d->unit_length)) fixed_length_ = frames;
  double top = 0.0;
  for (double p : d->probabilities) top = std::max(top, p);
  ImDrawList* draw = ImGui::GetWindowDrawList();
  draw->AddRectFilled(origin, ImVec2(origin.x + width, origin.y + kHistogramHeight), IM_COL32(255, 255, 255, 160));
  const float bar_w = width / std::max(bars, 1);
  const float plot_h = kHistogramHeight - 4.0f;
  for (int c = 0; c < bars; ++c) {
    const float h = top > 0 ? static_cast<float>(d->probabilities[static_cast<std::size_t>(c)] / top) * plot_h : 0.0f;
    const float x0 = origin.x + c * bar_w;
    const bool fixed_here = fixed_length_ && *fixed_length_ == c * d->unit_length;
    const ImU32 colour = fixed_here ? kFixedColour : (c == hover_bar ? kBarHover : kBarColour);
    draw->AddRectFilled(ImVec2(x0 + 0.5f, origin.y + kHistogramHeight - std::max(h, 1.0f)),
                        ImVec2(x0 + std::max(bar_w - 0.5f, 1.0f), origin.y + kHistogramHeight), colour);
  }
  // The real length of the chosen dataset caption's motion (the paper's Fig. 6): a green bar edge.
  if (caption_ >= 0 && d->unit_length > 0) {
    const int frames = captions_[static_cast<std::size_t>(caption_)].frames;
    const float x = std::min(origin.x + (static_cast<float>(frames) / d->unit_length) * bar_w, origin.x + width - 1.0f);
    draw->AddLine(ImVec2(x, origin.y), ImVec2(x, origin.y + kHistogramHeight), kRealLengthColour, 2.0f);
    draw->AddText(ImVec2(std::min(x + 3.0f, origin.x + width - 60.0f), origin.y + 1.0f), kRealLengthColour, "real");
  }
  // The sampled lengths: a tick per sample over its bar, the selected one in the accent colour; only
  // while the histogram is the generated text's.
  if (current_ && current_->result.text.text == text_) {
    for (const auto& s : current_->result.samples) {
      if (!s.length_sampled) continue;
      const float x = origin.x + (s.codes + 0.5f) * bar_w;
      const ImU32 colour = s.index == selected_ ? kSelectedColour : kSampledColour;
      draw->AddTriangleFilled(ImVec2(x - 4, origin.y), ImVec2(x + 4, origin.y), ImVec2(x, origin.y + 7), colour);
      draw->AddLine(ImVec2(x, origin.y + 7), ImVec2(x, origin.y + kHistogramHeight), colour, 1.0f);
    }
  }
  if (hover_bar >= 0) {
    const double p = d->probabilities[static_cast<std::size_t>(hover_bar)];
    if (length_of_bar(hover_bar, d->unit_length))
      ImGui::SetTooltip("%.1f s (%d frames): p = %.3f\nclick to fix this length", d->seconds_of(hover_bar),
                        hover_bar * d->unit_length, p);
    else
      ImGui::SetTooltip("%.1f s: p = %.3f (too short to generate)", d->seconds_of(hover_bar), p);
  }
  ImGui::TextDisabled("0 s");
  ImGui::SameLine(width - ImGui::CalcTextSize("9.8 s").x);
  ImGui::TextDisabled("%.1f s", d->seconds_of(bars - 1));
  if (caption_ >= 0) {
    const int frames = captions_[static_cast<std::size_t>(caption_)].frames;
    ImGui::PushStyleColor(ImGuiCol_Text, ImGui::ColorConvertU32ToFloat4(kRealLengthColour));
    ImGui::Text("real length of the motion: %.1f s (%d frames)", seconds_of_frames(frames, fps), frames);
    ImGui::PopStyleColor();
  }
}

void Viewer::progress_widget(const GenerationStatus& status) {
  char overlay[96];
  std::snprintf(overlay, sizeof overlay, "%s  %.1f s", phase_name(status.phase), status.elapsed_seconds);
  double f = status.fraction();
  if (f < 0.0) f = std::fmod(status.elapsed_seconds, 1.0);  // no estimate yet: a moving bar says "alive"
  ImGui::ProgressBar(static_cast<float>(f), ImVec2(-1.0f, 0.0f), overlay);
}

void Viewer::samples_widget() {
  if (current_->timeline) {
    const auto& samples = current_->timeline->samples;
    ImGui::TextUnformatted("Selected");
    for (const auto& s : samples) {
      ImGui::SameLine();
      ImGui::RadioButton(std::to_string(s.index + 1).c_str(), &selected_, s.index);
    }
    const timeline::TimelineSample& s = samples[static_cast<std::size_t>(selected_)];
    std::string starts;
    for (const auto& g : s.segments) starts += (starts.empty() ? "" : ", ") + std::to_string(g.start_frame);
    ImGui::TextDisabled("%d frames, %.2f s, %zu segments starting at frames %s; seed %llu, sample seed %llu", s.frames,
                        seconds_of_frames(s.frames, s.features.fps), s.segments.size(), starts.c_str(),
                        static_cast<unsigned long long>(current_->request.seed),
                        static_cast<unsigned long long>(sampler::sample_seed(current_->request.seed, s.index)));
    return;
  }
  const auto& samples = current_->result.samples;
  ImGui::TextUnformatted("Selected");
  for (const auto& s : samples) {
    ImGui::SameLine();
    ImGui::RadioButton(std::to_string(s.index + 1).c_str(), &selected_, s.index);
  }
  const sampler::Sample& s = samples[static_cast<std::size_t>(selected_)];
  ImGui::TextDisabled("%d frames, %.2f s (%s), seed %llu, sample seed %llu", s.frames,
                      seconds_of_frames(s.frames, s.features.fps), s.length_sampled ? "sampled" : "fixed",
                      static_cast<unsigned long long>(current_->request.seed),
                      static_cast<unsigned long long>(sampler::sample_seed(current_->request.seed, s.index)));
}

namespace {

// One bar a word, scaled to the most attended one (highlighted), its weight written on it.
void attention_bars(const std::vector<float>& row, const std::vector<std::string>& labels) {
  float top = 0.0f;
  for (float w : row) top = std::max(top, w);
  const float label_w = ImGui::GetContentRegionAvail().x * 0.38f;
  for (std::size_t i = 0; i < row.size(); ++i) {
    ImGui::TextUnformatted(labels[i].c_str());
    ImGui::SameLine(label_w);
    char value[16];
    std::snprintf(value, sizeof value, "%.2f", row[i]);
    ImGui::PushStyleColor(ImGuiCol_PlotHistogram, row[i] == top ? ImVec4(0.12f, 0.43f, 0.78f, 1.0f)
                                                                : ImVec4(0.47f, 0.55f, 0.67f, 1.0f));
    ImGui::ProgressBar(top > 0.0f ? row[i] / top : 0.0f, ImVec2(-1.0f, ImGui::GetTextLineHeight()), value);
    ImGui::PopStyleColor();
  }
}

}  // namespace

void Viewer::attention_widget() {
  const sampler::Sample& s = current_->result.samples[static_cast<std::size_t>(selected_)];
  const sampler::TextInput& text = current_->result.text;
  const int unit = s.codes > 0 ? s.frames / s.codes : 4;
  const int frame = std::min(clock_.frame(), std::max(s.frames - 1, 0));
  const std::vector<float> row = attention_row(s, text.cap_len, frame, unit);
  const std::vector<std::string> labels = attention_labels(text);
  ImGui::TextDisabled("frame %d, step %d of %d", frame, attention_step(frame, unit, s.codes) + 1, s.codes);
  attention_bars(row, labels);
}

void Viewer::timeline_attention_widget() {
  const timeline::TimelineSample& s = current_->timeline->samples[static_cast<std::size_t>(selected_)];
  const int frame = std::min(clock_.frame(), std::max(s.frames - 1, 0));
  const int j = segment_at(s.segments, frame);
  if (j < 0) return;
  const generation::SegmentResult& g = s.segments[static_cast<std::size_t>(j)];
  const sampler::TextInput& text = current_->timeline->texts.at(static_cast<std::size_t>(g.text));
  const int unit = g.codes > 0 ? g.frames / g.codes : 4;
  ImGui::PushStyleColor(ImGuiCol_Text, ImGui::ColorConvertU32ToFloat4(kSegmentColour));
  ImGui::TextWrapped("segment %d of %zu: %s", j + 1, s.segments.size(), text.text.c_str());
  ImGui::PopStyleColor();
  note_rect("playing_segment");
  const std::vector<float> row = segment_attention_row(g, text.cap_len, frame, unit);
  const std::vector<std::string> labels = attention_labels(text);
  ImGui::TextDisabled("frame %d, its step %d of %d", frame, segment_step(g, frame, unit) + 1, g.codes);
  attention_bars(row, labels);
}

void Viewer::export_widget() {
  ImGui::SetNextItemWidth(-1.0f);
  ImGui::InputText("##folder", export_dir_, sizeof export_dir_);
  note_rect("export_folder");
  ImGui::RadioButton("selected", &export_what_, static_cast<int>(ExportWhat::Selected));
  note_rect("export_selected");
  ImGui::SameLine();
  ImGui::RadioButton("all samples", &export_what_, static_cast<int>(ExportWhat::All));
  note_rect("export_all");
  ImGui::Checkbox("joints", &export_joints_);
  note_rect("export_joints");
  ImGui::SameLine();
  ImGui::Checkbox("features", &export_features_);
  note_rect("export_features");
  ImGui::SameLine();
  ImGui::Checkbox("BVH", &export_bvh_);
  note_rect("export_bvh");
  ImGui::SameLine();
  ImGui::Checkbox("glTF", &export_glb_);
  note_rect("export_gltf");
  ImGui::SameLine();
  ImGui::SetNextItemWidth(ImGui::GetFontSize() * 4.0f);
  ImGui::InputInt("fps", &export_fps_, 0);  // BVH, glTF and joints; resampled from 20
  note_rect("export_fps");
  ImGui::Checkbox("key frames PNG", &export_png_);
  note_rect("export_png");
  ImGui::SameLine();
  ImGui::Checkbox("GIF", &export_gif_);
  note_rect("export_gif");
  // "##write": the header above is also "Export", and one ID for both made the button dead.
  if (current_ && current_->timeline)
    ImGui::TextDisabled("timeline: joints and features .npy, the segments' .json and timeline.txt, at 20 fps");
  if (ImGui::Button("Export##write")) export_requested_ = true;  // runs in draw_scene, where GL may be used
  note_rect("export_button");
  if (!export_message_.empty()) ImGui::TextWrapped("%s", export_message_.c_str());
}

bool Viewer::HistoryEntry::same_as(const HistoryEntry& o) const {
  if (text != o.text || seed != o.seed || num_samples != o.num_samples || length_frames != o.length_frames ||
      transition != o.transition || timeline.size() != o.timeline.size())
    return false;
  for (std::size_t i = 0; i < timeline.size(); ++i) {
    const timeline::SegmentSpec &a = timeline[i], &b = o.timeline[i];
    if (a.text != b.text || a.length.has_value() != b.length.has_value() ||
        (a.length && (a.length->value != b.length->value || a.length->seconds != b.length->seconds)))
      return false;
  }
  return true;
}

bool Viewer::reopen(std::size_t i) {
  if (i >= history_.size()) return false;
  const HistoryEntry e = history_[i];  // generating reorders history_
  set_seed(e.seed);
  num_samples_ = e.num_samples;
  if (!e.timeline.empty()) {
    if (!rows_.assign(e.timeline)) return false;
    follows_.clear();  // the rows' histograms are asked for again
    transition_ = e.transition;
    set_timeline_mode(true);
    return generate_timeline();
  }
  set_timeline_mode(false);
  set_text(e.text);
  fixed_length_ = e.length_frames;
  return generate();
}

void Viewer::history_widget() {
  if (history_.empty()) {
    ImGui::TextDisabled("(nothing generated yet)");
    return;
  }
  for (std::size_t i = 0; i < history_.size(); ++i) {
    const HistoryEntry& h = history_[i];
    char line[640];
    if (!h.timeline.empty())
      std::snprintf(line, sizeof line, "[timeline] %s  [seed %llu, n %d, %s]##h%zu", h.text.c_str(),
                    static_cast<unsigned long long>(h.seed), h.num_samples, h.transition.c_str(), i);
    else if (h.length_frames)
      std::snprintf(line, sizeof line, "%s  [seed %llu, n %d, %d frames]##h%zu", h.text.c_str(),
                    static_cast<unsigned long long>(h.seed), h.num_samples, *h.length_frames, i);
    else
      std::snprintf(line, sizeof line, "%s  [seed %llu, n %d, auto]##h%zu", h.text.c_str(),
                    static_cast<unsigned long long>(h.seed), h.num_samples, i);
    if (ImGui::Selectable(line)) {
      // Reopening regenerates it: the same request gives the same samples.
      reopen(i);
      break;
    }
  }
}

bool Viewer::prompt_widget() {
  ImGui::TextUnformatted("Description");
  captions_widget();
  ImGui::SetNextItemWidth(-1.0f);
  const bool enter = ImGui::InputText("##text", text_, sizeof text_, ImGuiInputTextFlags_EnterReturnsTrue);
  note_rect("text");
  // The tokens of the text as typed (the estimate), else of the last generated text.
  if (estimate_ && estimate_->ok) {
    tokens_widget(estimate_->input);
    note_rect("tokens");
    untrained_widget(estimate_->untrained);
    if (estimate_->text != text_) ImGui::TextDisabled("(reading the new text...)");
  } else if (estimate_ && !estimate_->ok) {
    ImGui::PushStyleColor(ImGuiCol_Text, kProblemColour);
    ImGui::TextWrapped("%s", estimate_->error.c_str());
    ImGui::PopStyleColor();
    note_rect("tokens");
  } else if (current_ && !current_->timeline) {
    tokens_widget(current_->result.text);
    note_rect("tokens");
    untrained_widget(current_->untrained);
    if (current_->result.text.text != text_) ImGui::TextDisabled("(tokens of the last generated text)");
  }
  ImGui::Separator();
  ImGui::TextUnformatted("Length");
  ImGui::SameLine();
  length_widget();
  return enter;
}

void Viewer::row_histogram(TimelineRow& row, const RowFollow& f, std::size_t index) {
  const sampler::LengthDistribution* d = f.estimate && f.estimate->ok && f.estimate->distribution &&
                                                 f.estimate->text == row.text
                                             ? &*f.estimate->distribution
                                             : nullptr;
  const float width = ImGui::GetContentRegionAvail().x;
  const ImVec2 origin = ImGui::GetCursorScreenPos();
  if (!d) {
    // The histogram's place is kept, so the rows below do not jump when it arrives.
    const char* say = row.text.find_first_not_of(" \t") == std::string::npos ? "(type what happens in this segment)"
                      : f.estimate && f.estimate->ok && !f.estimate->distribution
                          ? "(this bundle has no length estimator)"
                          : "(estimating the length...)";
    ImGui::Dummy(ImVec2(width, kRowHistogramHeight));
    ImGui::GetWindowDrawList()->AddText(
        ImVec2(origin.x + 4.0f, origin.y + 0.5f * (kRowHistogramHeight - ImGui::GetTextLineHeight())),
        ImGui::GetColorU32(ImGuiCol_TextDisabled), say);
    return;
  }
  // Like the description's histogram, smaller: click a bar to give the row that length.
  const int bars = static_cast<int>(d->probabilities.size());
  ImGui::InvisibleButton("##rowhist", ImVec2(width, kRowHistogramHeight));
  note_rect(("tl_histogram_" + std::to_string(index)).c_str());
  const bool hovered = ImGui::IsItemHovered();
  const int hover_bar = hovered ? histogram_bar_at(ImGui::GetIO().MousePos.x, origin.x, width, bars) : -1;
  if (hover_bar >= 0 && ImGui::IsItemClicked(ImGuiMouseButton_Left))
    if (std::optional<int> frames = length_of_bar(hover_bar, d->unit_length)) {
      row.length = RowLength::Seconds;
      row.seconds = *frames / d->fps;
    }
  double top = 0.0;
  for (double p : d->probabilities) top = std::max(top, p);
  ImDrawList* draw = ImGui::GetWindowDrawList();
  draw->AddRectFilled(origin, ImVec2(origin.x + width, origin.y + kRowHistogramHeight), IM_COL32(255, 255, 255, 160));
  const float bar_w = width / std::max(bars, 1);
  // The given length's bar, in frames as the pipeline rounds it.
  int given = -1;
  if (row.length != RowLength::Automatic) {
    const timeline::SegmentSpec spec = segment_of(row, index);
    try {
      given = generation::resolve_length_frames(*spec.length, d->fps, d->unit_length) / d->unit_length;
    } catch (const std::exception&) {
      given = -1;  // out of range: the row's problem says so
    }
  }
  for (int c = 0; c < bars; ++c) {
    const float h = top > 0 ? static_cast<float>(d->probabilities[static_cast<std::size_t>(c)] / top) * (kRowHistogramHeight - 2.0f)
                            : 0.0f;
    const float x0 = origin.x + c * bar_w;
    const ImU32 colour = c == given ? kFixedColour : (c == hover_bar ? kBarHover : kBarColour);
    draw->AddRectFilled(ImVec2(x0 + 0.5f, origin.y + kRowHistogramHeight - std::max(h, 1.0f)),
                        ImVec2(x0 + std::max(bar_w - 0.5f, 1.0f), origin.y + kRowHistogramHeight), colour);
  }
  if (hover_bar >= 0)
    ImGui::SetTooltip("%.1f s (%d frames): p = %.3f%s", d->seconds_of(hover_bar), hover_bar * d->unit_length,
                      d->probabilities[static_cast<std::size_t>(hover_bar)],
                      length_of_bar(hover_bar, d->unit_length) ? "\nclick to give this row that length" : "");
}

void Viewer::timeline_widget() {
  const TimelineTiming t = timing();
  const std::vector<std::string> problems = row_problems(rows_, t);
  const int playing = mode_ == Mode::Timeline ? playing_segment(selected_) : -1;
  std::optional<std::size_t> remove, add_after;
  std::optional<std::pair<std::size_t, int>> move;
  const float button = ImGui::GetFrameHeight();
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    TimelineRow& row = rows_.row(i);
    const std::string n = std::to_string(i);
    ImGui::PushID(static_cast<int>(row.id));
    // The segment the selected sample plays now, in the segment colour.
    const bool now = playing == static_cast<int>(i) && current_ && current_->timeline &&
                     current_->request.timeline.size() == rows_.size();
    if (now) ImGui::PushStyleColor(ImGuiCol_Text, ImGui::ColorConvertU32ToFloat4(kSegmentColour));
    ImGui::AlignTextToFramePadding();
    ImGui::Text("%zu%s", i + 1, now ? ">" : " ");
    if (now) ImGui::PopStyleColor();
    ImGui::SameLine();
    char buf[512];
    std::snprintf(buf, sizeof buf, "%s", row.text.c_str());
    ImGui::SetNextItemWidth(-1.0f);
    if (ImGui::InputText("##text", buf, sizeof buf)) row.text = buf;
    note_rect(("tl_text_" + n).c_str());
    int mode = static_cast<int>(row.length);
    ImGui::SetNextItemWidth(ImGui::GetFontSize() * 6.5f);
    if (ImGui::Combo("##mode", &mode, "automatic\0seconds\0frames\0")) {
      const RowLength was = row.length;
      row.length = static_cast<RowLength>(mode);
      // Switching units keeps the length.
      if (was == RowLength::Seconds && row.length == RowLength::Frames)
        row.frames = static_cast<int>(std::lround(row.seconds * t.fps));
      if (was == RowLength::Frames && row.length == RowLength::Seconds) row.seconds = row.frames / t.fps;
    }
    note_rect(("tl_mode_" + n).c_str());
    ImGui::SameLine();
    const float controls = 3.0f * (button + ImGui::GetStyle().ItemSpacing.x);
    ImGui::SetNextItemWidth(std::max(ImGui::GetContentRegionAvail().x - controls, 40.0f));
    if (row.length == RowLength::Seconds) {
      ImGui::InputDouble("##seconds", &row.seconds, 0.2, 1.0, "%.2f s");
      note_rect(("tl_length_" + n).c_str());
    } else if (row.length == RowLength::Frames) {
      ImGui::InputInt("##frames", &row.frames, t.unit_length, 5 * t.unit_length);
      note_rect(("tl_length_" + n).c_str());
    } else {
      ImGui::TextDisabled("drawn per sample");
    }
    ImGui::SameLine(ImGui::GetWindowContentRegionMax().x - controls + ImGui::GetStyle().ItemSpacing.x);
    ImGui::BeginDisabled(i == 0);
    if (ImGui::ArrowButton("##up", ImGuiDir_Up)) move = {i, -1};
    ImGui::EndDisabled();
    note_rect(("tl_up_" + n).c_str());
    ImGui::SameLine();
    ImGui::BeginDisabled(i + 1 == rows_.size());
    if (ImGui::ArrowButton("##down", ImGuiDir_Down)) move = {i, 1};
    ImGui::EndDisabled();
    note_rect(("tl_down_" + n).c_str());
    ImGui::SameLine();
    ImGui::BeginDisabled(!rows_.can_remove());
    if (ImGui::Button("x", ImVec2(button, button))) remove = i;
    ImGui::EndDisabled();
    if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled)) ImGui::SetTooltip("remove this row");
    note_rect(("tl_remove_" + n).c_str());
    row_histogram(row, follows_[row.id], i);
    if (const RowFollow& f = follows_[row.id]; f.estimate && f.estimate->ok && !f.estimate->input.unknown_words.empty()) {
      std::string w;
      for (const auto& u : f.estimate->input.unknown_words) w += (w.empty() ? "" : ", ") + u;
      ImGui::TextColored(kUnknownColour, "not in the vocabulary: %s", w.c_str());
    }
    if (!problems[i].empty()) {
      ImGui::PushStyleColor(ImGuiCol_Text, kProblemColour);
      ImGui::TextWrapped("%s", problems[i].c_str());
      ImGui::PopStyleColor();
      note_rect(("tl_problem_" + n).c_str());
    }
    ImGui::PopID();
    ImGui::Separator();
  }
  ImGui::BeginDisabled(!rows_.can_add());
  if (ImGui::Button("+ add a row")) add_after = rows_.size();
  ImGui::EndDisabled();
  note_rect("tl_add");
  // Applied after the loop, so no row is drawn half-moved.
  if (add_after) rows_.insert(*add_after);
  if (remove) rows_.remove(*remove);
  if (move) rows_.move(move->first, move->second);
  if (add_after || remove || move) settle_frames_ = kSettleFrames;
}

void Viewer::generate_panel(glm::ivec2 window) {
  const float w = side_width(window);
  ImGui::SetNextWindowPos(ImVec2(window.x - w - kPanelMargin, kPanelMargin), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(w, window.y - kPlaybackHeight - 3.0f * kPanelMargin), ImGuiCond_Always);
  ImGui::Begin("Generate", nullptr, ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoCollapse);
  rects_["generate_panel"] = UiRect{ImGui::GetWindowPos().x, ImGui::GetWindowPos().y, ImGui::GetWindowSize().x,
                                    ImGui::GetWindowSize().y};
  const GenerationStatus status = worker_ ? worker_->status() : GenerationStatus{GenerationPhase::Unavailable,
                                                                                  "no model bundle was given"};
  const bool available = status.phase != GenerationPhase::Unavailable;
  if (!available) {
    if (!problem_reported_) {
      std::fprintf(stderr, "viewer: generating is off: %s\n", status.message.c_str());
      problem_reported_ = true;
    }
    ImGui::PushStyleColor(ImGuiCol_Text, kProblemColour);
    ImGui::TextWrapped("Generating is off: %s", status.message.c_str());
    ImGui::PopStyleColor();
    ImGui::TextDisabled("Loaded motions still play.");
    ImGui::Separator();
  }
  bool enter = false;
  if (ImGui::BeginTabBar("##mode")) {
    const bool select = select_tab_;
    select_tab_ = false;
    const bool prompt_open = ImGui::BeginTabItem(
        "Prompt", nullptr, select && mode_ == Mode::Prompt ? ImGuiTabItemFlags_SetSelected : ImGuiTabItemFlags_None);
    note_rect("tab_prompt");
    if (prompt_open) {
      if (!select) mode_ = Mode::Prompt;
      enter = prompt_widget();
      ImGui::EndTabItem();
    }
    const bool timeline_open = ImGui::BeginTabItem(
        "Timeline", nullptr, select && mode_ == Mode::Timeline ? ImGuiTabItemFlags_SetSelected : ImGuiTabItemFlags_None);
    note_rect("tab_timeline");
    if (timeline_open) {
      if (!select) mode_ = Mode::Timeline;
      timeline_widget();
      ImGui::EndTabItem();
    }
    ImGui::EndTabBar();
  }
  const bool timeline = mode_ == Mode::Timeline;
  const bool rows_ok = !timeline || timeline_ok(rows_, timing());
  if (timeline) {
    // How the segments meet, as `t2m sample --timeline --transition NAME` (docs/timeline.md).
    ImGui::SetNextItemWidth(-1.0f);
    if (ImGui::BeginCombo("##transition", ("transition: " + transition_).c_str())) {
      for (const timeline::Transition& t : timeline::transitions()) {
        if (ImGui::Selectable(t.name, transition_ == t.name)) transition_ = t.name;
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", t.what);
      }
      ImGui::EndCombo();
    }
    note_rect("transition");
  }
  ImGui::SetNextItemWidth(-1.0f);
  ImGui::SliderInt("##samples", &num_samples_, 1, kViewerMaxSamples, timeline ? "%d samples of the timeline" : "%d samples");
  note_rect("samples");
  ImGui::Checkbox("random seed", &random_seed_);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(-1.0f);
  if (ImGui::InputScalar("##seed", ImGuiDataType_U64, &seed_)) random_seed_ = false;  // typed: fixed
  ImGui::BeginDisabled(!available || status.phase == GenerationPhase::Loading || !rows_ok);
  const bool clicked = ImGui::Button(timeline ? "Generate the timeline" : "Generate",
                                     ImVec2(status.busy() ? w * 0.6f : -1.0f, 0.0f));
  note_rect("generate");
  ImGui::EndDisabled();
  if (timeline && !rows_ok) ImGui::TextDisabled("(fix the rows marked in red to generate)");
  if (clicked && available && timeline) generate_timeline();
  if ((clicked || enter) && available && !timeline) generate();
  if (status.busy()) {
    ImGui::SameLine();
    if (ImGui::Button("Cancel", ImVec2(-1.0f, 0.0f))) {
      worker_->cancel();
      pending_id_ = 0;
    }
    note_rect("cancel");
    progress_widget(status);
  } else if (status.phase == GenerationPhase::Loading) {
    progress_widget(status);
  }
  if (!message_.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, kProblemColour);
    ImGui::TextWrapped("%s", message_.c_str());
    ImGui::PopStyleColor();
  }
  if (result_count() > 0) {
    ImGui::Separator();
    samples_widget();
    if (ImGui::CollapsingHeader("Words attended now", ImGuiTreeNodeFlags_DefaultOpen)) {
      if (current_->timeline)
        timeline_attention_widget();
      else
        attention_widget();
    }
    const bool export_open = ImGui::CollapsingHeader("Export");
    note_rect("export_header");
    // Opened at the foot of a full panel, its controls would be below the fold: bring them up.
    if (export_open && ImGui::IsItemToggledOpen()) ImGui::SetScrollHereY(0.0f);
    if (export_open) export_widget();
  }
  if (!timeline && ImGui::CollapsingHeader("History")) history_widget();
  ImGui::End();
}

void Viewer::handle_input() {
  const ImGuiIO& io = ImGui::GetIO();
  if (!io.WantCaptureKeyboard) {
    if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Space), false)) clock_.toggle();
    if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_LeftArrow))) clock_.step(-1);
    if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_RightArrow))) clock_.step(1);
  }
  if (io.WantCaptureMouse) return;
  if (ImGui::IsMouseDragging(ImGuiMouseButton_Left))
    camera_.orbit(-io.MouseDelta.x * kOrbitPerPixel, io.MouseDelta.y * kOrbitPerPixel);
  if (ImGui::IsMouseDragging(ImGuiMouseButton_Right)) {
    follow_ = false;  // panning away from a followed root would snap back
    camera_.pan(-io.MouseDelta.x * kPanPerPixel, io.MouseDelta.y * kPanPerPixel);
  }
  if (io.MouseWheel != 0.0f) camera_.zoom(std::pow(kZoomPerWheel, io.MouseWheel));
}

void Viewer::build_ui(glm::ivec2 window) {
  last_window_ = window;
  generation_started_ = false;
  if (settle_frames_ > 0) --settle_frames_;
  rects_.clear();
  take_results(window);
  if (pending_id_ != 0) ++frames_while_generating_;
  const auto now = SteadyClock::now();
  ++fps_frames_;
  if (fps_since_ == SteadyClock::time_point{}) {
    fps_since_ = now;
    fps_frames_ = 0;
  } else if (const double span = std::chrono::duration<double>(now - fps_since_).count(); span >= 1.0) {
    fps_ = std::round(10.0 * fps_frames_ / span) / 10.0;
    fps_since_ = now;
    fps_frames_ = 0;
  }
  handle_input();
  scene_panel();
  generate_panel(window);
  follow_text();
  follow_rows();
  playback_panel(window);
  // Each cell's label (top-right: the View panel is top-left) and the separators, in window units.
  const auto c = cells(window, 1.0f);
  ImDrawList* draw = ImGui::GetBackgroundDrawList();
  for (std::size_t i = 0; i < c.size() && !tracks_.empty(); ++i) {
    std::string label;
    if (overlay_) {
      for (const auto& t : tracks_) label += (label.empty() ? "" : " + ") + t.label;
    } else {
      label = tracks_[i].label;
    }
    const bool selected = showing_generated_ && !overlay_ && static_cast<int>(i) == selected_ && tracks_.size() > 1;
    const float w = ImGui::CalcTextSize(label.c_str()).x;
    draw->AddText(ImVec2(c[i].x + c[i].w - w - 12.0f, c[i].y + 10.0f),
                  selected ? kSelectedColour : IM_COL32(43, 47, 54, 255), label.c_str());
    // A timeline sample: the segment it plays now, under its label.
    const int k = overlay_ ? selected_ : static_cast<int>(i);
    if (showing_generated_ && current_ && current_->timeline && k < result_count()) {
      const int j = playing_segment(k);
      const timeline::TimelineSample& smp = current_->timeline->samples[static_cast<std::size_t>(k)];
      const std::string seg = "segment " + std::to_string(j + 1) + "/" + std::to_string(smp.segments.size()) + ": " +
                              current_->timeline->texts[static_cast<std::size_t>(smp.segments[static_cast<std::size_t>(j)].text)].text;
      const float sw = ImGui::CalcTextSize(seg.c_str()).x;
      draw->AddText(ImVec2(std::max(c[i].x + 6.0f, c[i].x + c[i].w - sw - 12.0f), c[i].y + 10.0f + ImGui::GetTextLineHeightWithSpacing()),
                    kSegmentColour, seg.c_str());
    }
    if (c[i].x > 0)
      draw->AddLine(ImVec2(c[i].x, c[i].y), ImVec2(c[i].x, c[i].y + c[i].h), IM_COL32(210, 210, 206, 255));
    if (c[i].y > 0)
      draw->AddLine(ImVec2(c[i].x, c[i].y), ImVec2(c[i].x + c[i].w, c[i].y), IM_COL32(210, 210, 206, 255));
  }
}

// ---- export and drawing ---------------------------------------------------------------------------

void Viewer::run_export() {
  export_requested_ = false;
  if (result_count() == 0) return;
  try {
    const fs::path dir = export_dir_;
    if (dir.empty()) fail("export", "folder", "give a folder to export into");
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (!fs::is_directory(dir)) fail(dir.string(), "", "cannot create the export folder");
    std::vector<int> which;
    if (export_what_ == static_cast<int>(ExportWhat::All)) {
      for (int k = 0; k < result_count(); ++k) which.push_back(k);
    } else {
      which.push_back(selected_);
    }
    const std::string skeleton = worker_->skeleton();
    int files = 0;
    std::vector<render::LoadedMotion> motions;
    std::vector<std::vector<render::FrameMark>> marks;  // per motion: its segment starts (timelines)
    std::string title = current_->result.text.text;
    if (current_->timeline) {
      // As `t2m sample --timeline` writes them (app/timeline_export.h), with the timeline file beside
      // them, so `t2m sample --timeline DIR/timeline.txt --seed S` regenerates the same motions.
      timeline::TimelineRequest req;
      req.segments = current_->request.timeline;
      req.num_samples = current_->request.num_samples;
      req.seed = current_->request.seed;
      req.transition = current_->request.transition;
      const fs::path source = dir / "timeline.txt";
      write_file_atomic(source, timeline_file_text(req.segments));
      ++files;
      title.clear();
      for (const auto& seg : req.segments) title += (title.empty() ? "" : ", then ") + seg.text;
      for (int k : which) {
        const timeline::TimelineSample& s = current_->timeline->samples[static_cast<std::size_t>(k)];
        char stem[32];
        std::snprintf(stem, sizeof stem, "timeline_%02d", k);
        TimelineExport where;
        where.dir = dir;
        where.stem = stem;
        where.source = source;
        where.seed = req.seed;
        where.bundle = worker_->bundle_dir();
        where.bvh = export_bvh_ && skeleton == "t2m";
        where.glb = export_glb_ && skeleton == "t2m";
        files += static_cast<int>(write_timeline_files(where, req, *current_->timeline, static_cast<std::size_t>(k)).size());
        char label[64];
        std::snprintf(label, sizeof label, "timeline %d (%.1f s)", k + 1, seconds_of_frames(s.frames, s.features.fps));
        motions.push_back(loaded_from_generated(s.features, s.joints, skeleton, label));
        std::vector<render::FrameMark> m;
        for (std::size_t j = 0; j < s.segments.size(); ++j)
          m.push_back({s.segments[j].start_frame, std::to_string(j + 1) + " " + req.segments[j].text});
        marks.push_back(std::move(m));
      }
    }
    for (int k : current_->timeline ? std::vector<int>{} : which) {
      const auto& samples = current_->result.samples;
      const sampler::Sample& s = samples[static_cast<std::size_t>(k)];
      char stem[32];
      std::snprintf(stem, sizeof stem, "sample_%02d", k);
      SampleExport where;
      where.dir = dir;
      where.stem = stem;
      where.seed = current_->request.seed;
      where.bundle = worker_->bundle_dir();
      where.threads = current_->result.threads;
      where.precision = sampler::precision_name(current_->result.precision);
      where.features = export_features_;
      where.joints = export_joints_;
      where.bvh = export_bvh_ && skeleton == "t2m";
      where.glb = export_glb_ && skeleton == "t2m";
      where.fps = export_fps_;
      files += static_cast<int>(write_sample_files(where, current_->result.text, s).size());
      char label[64];
      std::snprintf(label, sizeof label, "sample %d (%.1f s)", k + 1, seconds_of_frames(s.frames, s.features.fps));
      motions.push_back(loaded_from_sample(s, skeleton, label));
    }
    const std::string kind = current_->timeline ? "timeline" : "sample";
    const std::string base = which.size() == 1 ? kind + "_" + std::string(which[0] < 10 ? "0" : "") +
                                                     std::to_string(which[0])
                                               : kind + "s";
    std::vector<render::MotionTrack> tracks;
    for (const auto& m : motions) {
      tracks.push_back(render::track_of(m));
    }
    if ((export_png_ || export_gif_) && !font_) font_ = std::make_unique<render::Font>(render::Font::load_default());
    if (export_png_) {
      render::FigureOptions fig;
      fig.title = title;
      fig.scene = scene_;
      fig.scene.onion_count = 0;  // ghosts would clutter key frames
      std::vector<render::FigureRow> rows;
      for (std::size_t i = 0; i < tracks.size(); ++i)
        rows.push_back({tracks[i], tracks[i].label, i < marks.size() ? marks[i] : std::vector<render::FrameMark>{}});
      render::write_png(dir / (base + "_keyframes.png"), render::render_figure(renderer_, rows, fig, *font_));
      ++files;
    }
    if (export_gif_) {
      render::AnimationOptions anim;
      anim.size = kGifSize;
      anim.scene = scene_;
      render::Animator animator(renderer_, tracks, anim, font_.get());
      render::write_gif(dir / (base + ".gif"), render::render_all_frames(animator), animator.fps());
      ++files;
    }
    export_message_ = std::to_string(files) + " files written to " + fs::absolute(dir).string();
  } catch (const std::exception& e) {
    export_message_ = std::string("export failed: ") + e.what();
    std::fprintf(stderr, "viewer: %s\n", export_message_.c_str());
  }
}

void Viewer::draw_scene(glm::ivec2 framebuffer, glm::ivec2 window) {
  if (export_requested_) run_export();  // GL work of its own before the frame's drawing
  if (framebuffer.x <= 0 || framebuffer.y <= 0) return;  // minimised
  // Automatic: 4x MSAA on a GPU, where it is nearly free; none on a software rasteriser (llvmpipe),
  // where it halves the frame rate whatever the number of skeletons (at 1280x720 on 2 cores, 8
  // skeletons: 63 fps without, 33 with; 1 skeleton: 77 and 36; bench/render_bench.cpp).
  const int samples = msaa_auto_ ? (software_gl_ ? 0 : 4) : (msaa_on_ ? 4 : 0);
  if (!target_ || samples != target_samples_) {
    render::RenderTargetOptions ro;
    ro.samples = samples;
    ro.supersample = 1;  // without MSAA, no supersampling either (it costs more than MSAA)
    target_ = std::make_unique<render::RenderTarget>(framebuffer, ro);
    target_samples_ = samples;
    scene_drawn_at_ = {};  // a new target holds no scene
  }
  const bool same_target = target_->size() == framebuffer;
  const auto now = SteadyClock::now();
  if (!scene_due(same_target && scene_drawn_at_ != SteadyClock::time_point{}, worker_ && worker_->status().busy(),
                 std::chrono::duration<double>(now - scene_drawn_at_).count(), fps_while_generating_)) {
    target_->blit_to_default();  // the last scene, kept in the target
    glViewport(0, 0, framebuffer.x, framebuffer.y);
    return;
  }
  scene_drawn_at_ = now;
  target_->resize(framebuffer);
  target_->bind();
  const glm::vec4 bg = render::SceneDraw{}.background;
  glClearColor(bg.r, bg.g, bg.b, bg.a);
  glClear(GL_COLOR_BUFFER_BIT);
  const auto c = cells(framebuffer, static_cast<float>(framebuffer.y) / std::max(window.y, 1));
  for (std::size_t i = 0; i < c.size(); ++i) {
    render::Camera cam = camera_;
    render::SceneDraw scene;
    glm::vec3 centre(0.0f);
    int members = 0;
    for (std::size_t k = 0; k < tracks_.size(); ++k) {
      if (!overlay_ && k != i) continue;
      // One clock in seconds; each motion at its own rate, holding its last pose when shorter.
      const float f = std::min(clock_.position() * tracks_[k].motion->fps / clock_.fps(),
                               static_cast<float>(tracks_[k].motion->num_frames - 1));
      render::add_track_frame(scene, tracks_[k], f, scene_);
      centre += render::pose_at(*tracks_[k].motion, f)[0];
      ++members;
    }
    if (follow_ && members > 0) cam.follow(centre / static_cast<float>(members));
    scene.floor.center = {cam.target.x, 0.0f, cam.target.z};
    scene.floor.extent = std::max(6.0f, cam.distance * 1.5f);
    target_->bind_region(c[i].x, c[i].y, c[i].w, c[i].h);
    renderer_.draw(scene, cam, {c[i].w, c[i].h});
  }
  target_->blit_to_default();
  glViewport(0, 0, framebuffer.x, framebuffer.y);
}

}  // namespace t2m::app
