// t2m render: headless key-frame figures, PNG frame sequences and GIFs through OSMesa, of motion
// files (--motion) and/or of motions generated from text (--text, -n, --seed, --length, --bundle) or
// from a timeline of prompts (--timeline FILE: one motion per sample, segment starts marked).
#include <cstdint>
#include <cstdio>
#include <optional>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "app/commands.h"
#include "render/animation.h"
#include "render/figure.h"
#include "render/gif.h"
#include "render/inputs.h"
#include "render/osmesa_context.h"
#include "render/renderer.h"
#include "render/text.h"
#include "skeleton/error.h"
#ifdef T2M_HAVE_BUNDLE
#include "app/bundle_option.h"
#include "app/sample_motion.h"
#include "model/bundle.h"
#include "model/sampler.h"
#include "model/timeline.h"
#endif

namespace t2m::app {
namespace {

struct RenderArgs {
  std::vector<std::string> motions;
  std::vector<std::string> texts;
  std::string timeline;
  std::string transition;  // empty: the default (model/timeline.h)
  int num_samples = 1;
  std::uint64_t seed = 0;
  std::string length, bundle;
  int threads = 0;
  std::vector<std::string> captions;
  std::string out, frames_dir, gif, size, mode = "grid", layout = "grid", view = "three-quarter", title;
  int keyframes = 8;
  int onion = 0;
  bool no_trajectory = false, no_contacts = false, no_shadow = false, fixed_camera = false, no_labels = false;
};

// The samples of every --text, appended to `motions` (a caption each); with a single text and no
// --title, the text becomes the figure's title and the rows say which sample they are.
void generate_motions(const RenderArgs& a, std::vector<render::LoadedMotion>& motions, std::string& title) {
#ifdef T2M_HAVE_BUNDLE
  if (a.num_samples < 1 || a.num_samples > sampler::kMaxSamples)
    fail("", "-n", "ask for 1 to " + std::to_string(sampler::kMaxSamples) + " samples");
  std::optional<sampler::LengthSpec> length;
  if (!a.length.empty()) length = sampler::parse_length(a.length);
  sampler::SamplerOptions so;
  so.threads = a.threads;
  sampler::Sampler s(bundle::load_bundle(resolve_bundle_dir(a.bundle)), so);
  const bool one_text = a.texts.size() == 1 && a.motions.empty();
  if (one_text && title.empty()) title = a.texts[0];
  for (const std::string& text : a.texts) {
    sampler::SampleRequest req;
    req.text = text;
    req.num_samples = a.num_samples;
    req.seed = a.seed;
    req.length = length;
    const sampler::SampleResult r = s.sample(req);
    if (!r.text.unknown_words.empty()) {
      std::string w;
      for (const auto& u : r.text.unknown_words) w += (w.empty() ? "" : ", ") + u;
      std::fprintf(stderr, "note: not in the vocabulary (read as 'unk'): %s\n", w.c_str());
    }
    for (const sampler::Sample& smp : r.samples) {
      char where[64];
      std::snprintf(where, sizeof where, "sample %d, %.1f s", smp.index + 1, smp.frames / static_cast<double>(smp.features.fps));
      const std::string label = one_text ? std::string(where) : text + " (" + where + ")";
      motions.push_back(app::loaded_from_sample(smp, s.bundle().info.skeleton, label));
      std::printf("generated: \"%s\" sample %d: %d frames (seed %llu)\n", text.c_str(), smp.index, smp.frames,
                  static_cast<unsigned long long>(a.seed));
    }
  }
#else
  (void)a;
  (void)motions;
  (void)title;
  fail("", "--text", "this t2m was built without the model layer; render motion files with --motion");
#endif
}

// The samples of --timeline, one row each, with the frames where the segments start marked (and
// shown as key frames); the segments' texts become the title unless --title is given.
void generate_timeline(const RenderArgs& a, std::vector<render::LoadedMotion>& motions,
                       std::vector<std::vector<render::FrameMark>>& marks, std::string& title) {
#ifdef T2M_HAVE_BUNDLE
  if (!a.length.empty()) fail("--length", "", "give lengths in the timeline file (text#3.2s) with --timeline");
  timeline::TimelineRequest req;
  if (!a.transition.empty()) req.transition = a.transition;
  req.segments = timeline::read_timeline(a.timeline);
  req.num_samples = a.num_samples;
  req.seed = a.seed;
  sampler::SamplerOptions so;
  so.threads = a.threads;
  sampler::Sampler s(bundle::load_bundle(resolve_bundle_dir(a.bundle)), so);
  const timeline::TimelineResult r = timeline::generate(s.pipeline(), req);
  if (title.empty())
    for (const auto& seg : req.segments) title += (title.empty() ? "" : ", then ") + seg.text;
  for (const timeline::TimelineSample& smp : r.samples) {
    sampler::Sample as_sample;
    as_sample.features = smp.features;
    as_sample.joints = smp.joints;
    char where[64];
    std::snprintf(where, sizeof where, "sample %d, %.1f s", smp.index + 1, smp.frames / static_cast<double>(smp.features.fps));
    motions.push_back(app::loaded_from_sample(as_sample, s.bundle().info.skeleton, where));
    std::vector<render::FrameMark> m;
    for (std::size_t j = 0; j < smp.segments.size(); ++j)
      m.push_back({smp.segments[j].start_frame, std::to_string(j + 1) + " " + req.segments[j].text});
    marks.push_back(std::move(m));
    std::string starts;
    for (const generation::SegmentResult& g : smp.segments) starts += (starts.empty() ? "" : ", ") + std::to_string(g.start_frame);
    std::printf("generated: timeline sample %d: %d frames, segments start at frames %s (seed %llu)\n", smp.index,
                smp.frames, starts.c_str(), static_cast<unsigned long long>(a.seed));
  }
#else
  (void)a;
  (void)motions;
  (void)marks;
  (void)title;
  fail("", "--timeline", "this t2m was built without the model layer");
#endif
}

void run_render(const RenderArgs& a) {
  if (a.out.empty() && a.frames_dir.empty() && a.gif.empty())
    fail("", "--out", "nothing to write: give --out FIG.png, --frames DIR and/or --gif FILE");
  if (!a.transition.empty()) {
    if (a.timeline.empty()) fail("--transition", "", "only with --timeline (how its segments meet)");
#ifdef T2M_HAVE_BUNDLE
    timeline::transition_by_name(a.transition);  // before the model loads
#endif
  }
  if (a.motions.empty() && a.texts.empty() && a.timeline.empty())
    fail("", "--motion", "give at least one motion file, --text or --timeline");
  if (a.captions.size() > a.motions.size())
    fail("", "--caption", std::to_string(a.captions.size()) + " captions for " + std::to_string(a.motions.size()) +
                              " motions");
  if (a.keyframes < 1 || a.keyframes > 64) fail("", "--keyframes", "must be between 1 and 64");
  if (a.onion < 0 || a.onion > 10) fail("", "--onion", "must be between 0 and 10");
  const render::FigureMode mode = render::figure_mode_from_name(a.mode, "--mode");
  const render::Arrangement arrangement = render::arrangement_from_name(a.layout, "--layout");
  const render::ViewPreset view = render::view_preset_from_name(a.view, "--view");
  // Output folders are checked before the rendering, not after it.
  for (const std::string* out : {&a.out, &a.gif}) {
    if (out->empty()) continue;
    const std::filesystem::path parent = std::filesystem::path(*out).parent_path();
    if (!parent.empty() && !std::filesystem::is_directory(parent))
      fail(*out, "", "output folder does not exist: " + parent.string());
  }
  const bool has_size = !a.size.empty();
  const glm::ivec2 size = has_size ? render::parse_size(a.size) : glm::ivec2(0);

  // Sources: the files, then the samples of each text.
  std::vector<render::LoadedMotion> motions;
  for (std::size_t i = 0; i < a.motions.size(); ++i) {
    motions.push_back(render::load_motion_file(a.motions[i]));
    if (i < a.captions.size()) motions.back().label = a.captions[i];
  }
  std::string title = a.title;
  if (!a.texts.empty()) generate_motions(a, motions, title);
  std::vector<std::vector<render::FrameMark>> marks(motions.size());  // per motion: its segment starts
  if (!a.timeline.empty()) generate_timeline(a, motions, marks, title);

  const render::Font font = render::Font::load_default();
  render::OsmesaContext context;
  render::SceneRenderer renderer;

  render::SceneOptions scene;
  scene.trajectory = !a.no_trajectory;
  scene.contacts = !a.no_contacts;
  scene.shadow = !a.no_shadow;
  scene.onion_count = a.onion;
  std::vector<render::MotionTrack> tracks;
  for (const auto& m : motions) {
    tracks.push_back(render::track_of(m));
  }

  if (!a.out.empty()) {
    render::FigureOptions fig;
    fig.mode = mode;
    fig.keyframes = a.keyframes;
    fig.view = view;
    fig.title = title;
    fig.scene = scene;
    fig.scene.onion_count = 0;  // ghosts would clutter key frames
    fig.frame_labels = !a.no_labels;
    if (mode == render::FigureMode::Strip) fig.panel = {220, 300};
    if (has_size) {
      if (mode == render::FigureMode::Grid) {
        fig.panel = size;
      } else {
        fig.panel = {220, size.y};
        fig.width = size.x;
      }
    }
    std::vector<render::FigureRow> rows;
    for (std::size_t i = 0; i < tracks.size(); ++i) rows.push_back({tracks[i], tracks[i].label, marks[i]});
    const render::Image image = render::render_figure(renderer, rows, fig, font);
    render::write_png(a.out, image);
    std::printf("figure: %s (%dx%d, %zu motion%s x %d key frames, %s)\n", a.out.c_str(), image.width, image.height,
                rows.size(), rows.size() == 1 ? "" : "s", a.keyframes, a.mode.c_str());
  }

  if (!a.frames_dir.empty() || !a.gif.empty()) {
    render::AnimationOptions anim;
    anim.size = has_size ? size : glm::ivec2(640, 480);
    anim.arrangement = arrangement;
    anim.view = view;
    anim.follow = !a.fixed_camera;
    anim.labels = !a.no_labels;
    anim.scene = scene;
    render::Animator animator(renderer, tracks, anim, &font);
    if (!a.frames_dir.empty()) {
      const int n = render::write_frame_sequence(a.frames_dir, animator);
      std::printf("frames: %s/frame_0000.png ... (%d frames at %.4g fps)\n", a.frames_dir.c_str(), n, animator.fps());
    }
    if (!a.gif.empty()) {
      const auto frames = render::render_all_frames(animator);
      render::write_gif(a.gif, frames, animator.fps());
      std::printf("gif: %s (%zu frames, %dx%d)\n", a.gif.c_str(), frames.size(), anim.size.x, anim.size.y);
    }
  }
}

}  // namespace

void add_render_command(CLI::App& root) {
  auto args = std::make_shared<RenderArgs>();
  auto* cmd = root.add_subcommand("render", "Render motions headless (OSMesa): key-frame figures, frame sequences, GIFs");
  cmd->add_option("--motion", args->motions,
                  "motion file: joints .npy (F,22,3), features .npy (F,263)/(F,251) or .bvh/.bvh.gz; repeatable");
  cmd->add_option("--text", args->texts, "generate motions for this description (repeatable; needs a bundle)");
  cmd->add_option("--timeline", args->timeline,
                  "generate one motion of several prompts in a row: a file of 'text#3.2s' / 'text#64' / 'text#NA' "
                  "lines; the figure marks where each segment starts");
#ifdef T2M_HAVE_BUNDLE
  cmd->add_option("--transition", args->transition, "with --timeline: " + timeline::transition_help());
#endif
  cmd->add_option("-n,--num-samples", args->num_samples, "with --text: samples per text; with --timeline: samples of the timeline")->capture_default_str();
  cmd->add_option("--seed", args->seed, "with --text: random seed (sample k of a seed is the same for any -n)")
      ->capture_default_str();
  cmd->add_option("--length", args->length, "with --text: length in frames (64) or seconds (3.2s); default: sampled");
  cmd->add_option("--bundle", args->bundle, "with --text: model bundle folder (default: the bundled model)");
  cmd->add_option("--threads", args->threads, "with --text: threads for the networks (default: all cores)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--out", args->out, "key-frame figure PNG");
  cmd->add_option("--keyframes", args->keyframes, "key frames per motion")->capture_default_str();
  cmd->add_option("--mode", args->mode, "figure mode: grid (a panel per key frame) or strip (one floor)")
      ->capture_default_str();
  cmd->add_option("--size", args->size,
                  "WxH: frame/GIF size (default 640x480); for the figure the panel size (grid, default 220x280) "
                  "or the row size (strip)");
  cmd->add_option("--frames", args->frames_dir, "write a PNG frame sequence into this folder");
  cmd->add_option("--gif", args->gif, "write an animated GIF");
  cmd->add_option("--caption", args->captions, "caption of each motion, in order (default: the file name)");
  cmd->add_option("--title", args->title, "a title line above the figure");
  cmd->add_option("--layout", args->layout, "several motions in frames/GIF: grid (side by side) or overlay")
      ->capture_default_str();
  cmd->add_option("--view", args->view, "camera: three-quarter, front, side or top")->capture_default_str();
  cmd->add_option("--onion", args->onion, "onion skin in frames/GIF: ghosts on each side (0: off)")
      ->capture_default_str();
  cmd->add_flag("--fixed-camera", args->fixed_camera, "frames/GIF: frame the whole motion instead of following");
  cmd->add_flag("--no-trajectory", args->no_trajectory, "hide the root trajectory on the floor");
  cmd->add_flag("--no-contacts", args->no_contacts, "hide the foot-contact markers");
  cmd->add_flag("--no-shadow", args->no_shadow, "hide the shadows");
  cmd->add_flag("--no-labels", args->no_labels, "no time labels, grid labels or clock");
  cmd->callback([args] { run_render(*args); });
}

}  // namespace t2m::app
