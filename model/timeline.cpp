#include "model/timeline.h"

#include <utility>

#include "model/text/prompt_file.h"
#include "skeleton/error.h"

namespace t2m::timeline {

std::vector<SegmentSpec> read_timeline(const std::filesystem::path& path) {
  std::vector<SegmentSpec> out;
  for (text::Prompt& p : text::read_timeline_file(path)) {
    SegmentSpec s{std::move(p.text), std::nullopt, std::move(p.where)};
    if (p.length) s.length = generation::LengthSpec{p.length->value, p.length->seconds};
    out.push_back(std::move(s));
  }
  return out;
}

const std::vector<Transition>& transitions() {
  using generation::Boundary;
  using generation::Fade;
  static const std::vector<Transition> all = {
      {"inertialize-smooth",
       "each segment smoothed in time on its own (a Gaussian of 0.6 frames: the generator's own jitter, twice a real "
       "motion's jerk, down to about a real one's), then inertialized as inertialize",
       Boundary::kRestart, 0, Fade::kLinear, 0, 8, 0, 0, kSegmentSmoothSigma},
      {"inertialize-smooth-start",
       "as inertialize, and the new segment's first 32 frames smoothed in time (a Gaussian of 1.5 frames)",
       Boundary::kRestart, 0, Fade::kLinear, 0, 8, 0, 32},
      {"inertialize", "each segment generated alone; the next one's first 8 frames carry a decaying least-jerk offset "
                      "from the previous end (earlier frames never change)",
       Boundary::kRestart, 0, Fade::kLinear, 0, 8, 0},
      {"inertialize-lead", "as inertialize, the next segment generated 8 frames longer and its first 8 dropped (it "
                           "begins past its start from rest)",
       Boundary::kRestart, 0, Fade::kLinear, 8, 8, 0},
      {"crossfade", "each segment generated alone, 8 frames longer; those frames cross-faded linearly over the "
                    "previous segment's last 8",
       Boundary::kRestart, 8, Fade::kLinear, 0, 0, 8},
      {"smooth-crossfade", "as crossfade over 16 frames with smoothstep (quintic) weights",
       Boundary::kRestart, 16, Fade::kSmooth, 0, 0, 16},
      {"naive", "each segment generated alone from rest, the features concatenated (starts where the previous ends "
                "and faces)",
       Boundary::kRestart, 0, Fade::kLinear, 0, 0, 0},
      {"carry-over", "one motion: the GRU states and the last code carry over, the text switches", Boundary::kCarryOver,
       0, Fade::kLinear, 0, 0, 0},
      {"carry-code", "one motion: only the last code carries over, the states start from the new text",
       Boundary::kCarryCode, 0, Fade::kLinear, 0, 0, 0},
  };
  return all;
}

const Transition& transition_by_name(const std::string& name, const std::string& source) {
  std::string names;
  for (const Transition& t : transitions()) {
    if (name == t.name) return t;
    names += std::string(names.empty() ? "" : ", ") + t.name;
  }
  fail(source, "", "\"" + name + "\" is not a transition: give one of " + names);
}

std::string transition_help() {
  std::string h = "how the segments meet (docs/timeline.md):";
  for (const Transition& t : transitions())
    h += std::string("\n  ") + t.name + (std::string(t.name) == kDefaultTransition ? " (default)" : "") + ": " + t.what;
  return h;
}

generation::GenerateOptions transition_options(const Transition& t) {
  generation::GenerateOptions o;
  o.boundary = t.boundary;
  o.crossfade_frames = t.crossfade_frames;
  o.crossfade_shape = t.crossfade_shape;
  o.lead_in_frames = t.lead_in_frames;
  o.inertialize_frames = t.inertialize_frames;
  o.smooth_frames = t.smooth_frames;
  o.smooth_sigma = t.smooth_sigma;
  return o;
}

TimelineResult generate(generation::Pipeline& pipeline, const TimelineRequest& request) {
  if (request.segments.empty()) fail("timeline", "", "the timeline has no segment");
  if (request.segments.size() > static_cast<std::size_t>(generation::kMaxSegments))
    fail("timeline", "", std::to_string(request.segments.size()) + " segments: at most " +
                             std::to_string(generation::kMaxSegments));
  if (request.num_samples < 1 || request.num_samples > kMaxSamples)
    fail("-n", "", std::to_string(request.num_samples) + " samples: ask for 1 to " + std::to_string(kMaxSamples));
  transition_by_name(request.transition);
  const bundle::BundleInfo& info = pipeline.bundle().info;
  TimelineResult r;
  r.threads = pipeline.threads();
  r.precision = pipeline.precision();
  // Every segment checked, in order, before anything is generated.
  for (const SegmentSpec& s : request.segments) {
    r.texts.push_back(pipeline.encode(s.text, s.where));
    if (s.length) generation::resolve_length_frames(*s.length, info.fps, info.unit_length, s.where);
  }
  for (std::size_t j = 0; j < request.segments.size(); ++j)
    r.lengths.push_back(request.segments[j].length ? std::nullopt
                                                   : std::optional(pipeline.length_distribution(r.texts[j])));

  std::vector<generation::Item> items(static_cast<std::size_t>(request.num_samples));
  for (int k = 0; k < request.num_samples; ++k) {
    generation::Item& item = items[static_cast<std::size_t>(k)];
    item.seed = request.seed;
    item.sample = k;
    for (std::size_t j = 0; j < request.segments.size(); ++j)
      item.segments.push_back({static_cast<int>(j), request.segments[j].length, request.segments[j].where});
  }
  generation::GenerateOptions o = transition_options(transition_by_name(request.transition));
  std::vector<generation::ItemResult> made = pipeline.generate(r.texts, items, o);
  for (std::size_t k = 0; k < made.size(); ++k) {
    TimelineSample s;
    s.index = static_cast<int>(k);
    s.frames = made[k].frames;
    s.segments = std::move(made[k].segments);
    s.features = std::move(made[k].features);
    s.joints = std::move(made[k].joints);
    r.samples.push_back(std::move(s));
  }
  return r;
}

}  // namespace t2m::timeline
