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

TimelineResult generate(generation::Pipeline& pipeline, const TimelineRequest& request) {
  if (request.segments.empty()) fail("timeline", "", "the timeline has no segment");
  if (request.segments.size() > static_cast<std::size_t>(generation::kMaxSegments))
    fail("timeline", "", std::to_string(request.segments.size()) + " segments: at most " +
                             std::to_string(generation::kMaxSegments));
  if (request.num_samples < 1 || request.num_samples > kMaxSamples)
    fail("-n", "", std::to_string(request.num_samples) + " samples: ask for 1 to " + std::to_string(kMaxSamples));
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
  generation::GenerateOptions o;
  o.boundary = request.boundary;
  o.crossfade_frames = request.crossfade_frames;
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
