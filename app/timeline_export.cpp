#include "app/timeline_export.h"

#include <utility>

#include <nlohmann/json.hpp>

#include "skeleton/atomic_file.h"
#include "skeleton/bvh_writer.h"
#include "skeleton/gltf_writer.h"
#include "skeleton/error.h"
#include "skeleton/npy.h"

namespace t2m::app {

namespace fs = std::filesystem;
using nlohmann::json;

std::string timeline_json(const TimelineExport& where, const timeline::TimelineRequest& request,
                          const timeline::TimelineResult& result, std::size_t k) {
  const timeline::TimelineSample& s = result.samples.at(k);
  const double fps = s.features.fps;
  json j;
  j["timeline"] = where.source.empty() ? std::string() : fs::absolute(where.source).string();
  j["sample"] = s.index;
  j["seed"] = where.seed;
  j["sample_seed"] = generation::sample_seed(where.seed, s.index);
  j["fps"] = fps;
  j["frames"] = s.frames;
  j["seconds"] = s.frames / fps;
  const timeline::Transition& tr = timeline::transition_by_name(request.transition);
  j["transition"] = tr.name;
  j["boundary"] = tr.boundary == generation::Boundary::kCarryOver   ? "carry-over"
                  : tr.boundary == generation::Boundary::kCarryCode ? "code carry-over"
                                                                     : "restart";
  // Frames of each segment (but the last) that depend on the segment after it (docs/timeline.md).
  j["tail_frames_depending_on_next"] = tr.tail_frames;
  j["bundle"] = where.bundle.empty() ? std::string() : fs::absolute(where.bundle).string();
  j["threads"] = result.threads;
  j["precision"] = generation::precision_name(result.precision);
  json boundaries = json::array(), segments = json::array();
  for (std::size_t i = 0; i < s.segments.size(); ++i) {
    const generation::SegmentResult& g = s.segments[i];
    const generation::TextInput& t = result.texts.at(static_cast<std::size_t>(g.text));
    if (i > 0) boundaries.push_back(g.start_frame);
    json seg = {{"index", i},
                {"text", t.text},
                {"tokens", t.tokens},
                {"cap_len", t.cap_len},
                {"dropped_tokens", t.dropped_tokens},
                {"unknown_words", t.unknown_words},
                {"start_frame", g.start_frame},
                {"start_seconds", g.start_frame / fps},
                {"frames", g.frames},
                {"seconds", g.frames / fps},
                {"codes", g.codes},
                {"sampled", g.length_sampled},
                {"draws", g.length_draws}};
    const auto& spec = request.segments.at(i);
    if (spec.length)
      seg["given_length"] = {{"value", spec.length->value}, {"unit", spec.length->seconds ? "s" : "frames"}};
    json att = json::array();  // per step of the segment: the weight of each of its cap_len tokens
    for (int step = 0; step < g.codes; ++step) {
      const auto first = g.attention.begin() + static_cast<std::ptrdiff_t>(step) * t.cap_len;
      att.push_back(std::vector<float>(first, first + t.cap_len));
    }
    seg["attention"] = att;
    segments.push_back(seg);
  }
  j["boundaries"] = boundaries;  // first frames of segments 1.. (0-based)
  j["segments"] = segments;
  return j.dump(1) + "\n";
}

std::vector<fs::path> write_timeline_files(const TimelineExport& where, const timeline::TimelineRequest& request,
                                           const timeline::TimelineResult& result, std::size_t k) {
  if (!fs::is_directory(where.dir)) fail(where.dir.string(), "", "the export folder does not exist");
  const timeline::TimelineSample& s = result.samples.at(k);
  for (const generation::SegmentResult& g : s.segments)
    if (g.attention.size() != static_cast<std::size_t>(g.codes) * result.texts.at(static_cast<std::size_t>(g.text)).cap_len)
      fail(where.stem, "attention", "a segment's weights do not match its steps and tokens");
  std::vector<fs::path> written;
  written.push_back(where.dir / (where.stem + "_features.npy"));
  write_features_npy(written.back(), s.features);
  written.push_back(where.dir / (where.stem + "_joints.npy"));
  write_joints_npy(written.back(), s.joints);
  if (where.bvh) {
    written.push_back(where.dir / (where.stem + ".bvh"));
    write_t2m_bvh(written.back(), s.joints);
  }
  for (const auto& [on, ext] : {std::pair<bool, const char*>{where.glb, ".glb"}, {where.gltf, ".gltf"}}) {
    if (!on) continue;
    written.push_back(where.dir / (where.stem + ext));
    write_gltf(written.back(), t2m_rig_animation(s.joints));  // the BVH writer's per-bone solve
  }
  written.push_back(where.dir / (where.stem + ".json"));
  write_file_atomic(written.back(), timeline_json(where, request, result, k));
  return written;
}

}  // namespace t2m::app
