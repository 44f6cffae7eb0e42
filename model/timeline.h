// A timeline of prompts (docs/timeline.md): segments in a row, each a text and a length (given in
// frames or seconds, or drawn from that text's length distribution), generated as one motion through
// the one generation pipeline (model/generation.h). How segments meet is a named transition
// (transitions(), `--transition NAME`): by default (the measured winner) each segment is generated
// from its own start, the features concatenated (the next starts where the previous ends and
// faces), each segment smoothed in time on its own and the new segment's first 8 frames offset to
// continue the previous end (inertialization). Sample k of a seed: segment j depends on segments 0..j only,
// bit for bit, for every transition but the cross-fades (whose blended last frames change when a
// segment is appended: Transition::tail_frames).
//
// Timeline files (`t2m sample|render --timeline FILE`): one segment a line, `text#3.2s`,
// `text#64` or `text#NA`, the prompt-file grammar (model/text/prompt_file.h).
// Torch-free header.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "model/generation.h"

namespace t2m::timeline {

inline constexpr int kMaxSamples = 64;

struct SegmentSpec {
  std::string text;
  std::optional<generation::LengthSpec> length;  // unset: drawn
  std::string where;  // "FILE: line N" (or a label), for messages about this segment
};

// The segments of a timeline file; t2m::Error naming the file and the line for anything it cannot use.
std::vector<SegmentSpec> read_timeline(const std::filesystem::path& path);

// How segments meet: a named transition (`t2m sample|render --timeline FILE --transition NAME`,
// docs/timeline.md has what each measures).
struct Transition {
  const char* name;
  const char* what;  // one line for --help and errors
  generation::Boundary boundary;
  int crossfade_frames = 0;
  generation::Fade crossfade_shape = generation::Fade::kLinear;
  int lead_in_frames = 0;
  int inertialize_frames = 0;
  // The promise about the segments after: a segment's frames up to its last `tail_frames` are the
  // same whatever segments follow it (every seed draw always is); 0: the whole segment.
  int tail_frames = 0;
  int smooth_frames = 0;  // a smoothing of the new segment's first frames (generation::GenerateOptions)
  double smooth_sigma = 0.0;  // a smoothing of every frame, none past its segment's end (GenerateOptions)
};

const std::vector<Transition>& transitions();  // the default first
inline constexpr const char* kDefaultTransition = "inertialize-smooth";
// The default's smoothing (frames): the sigma whose smoothed single prompts jerk about as much as
// real motions (bench/timeline_quality, docs/timeline.md).
inline constexpr double kSegmentSmoothSigma = 0.6;
// The named transition; t2m::Error naming `source` and listing the names otherwise.
const Transition& transition_by_name(const std::string& name, const std::string& source = "--transition");
generation::GenerateOptions transition_options(const Transition& t);
// "how the segments meet: NAME (what), ...", for --help.
std::string transition_help();

struct TimelineRequest {
  std::vector<SegmentSpec> segments;
  int num_samples = 1;
  std::uint64_t seed = 0;
  std::string transition = kDefaultTransition;  // a name of transitions()
};

struct TimelineSample {
  int index = 0;  // k
  int frames = 0;
  std::vector<generation::SegmentResult> segments;  // start frame, length, attention of each
  FeatureMotion features;
  JointMotion joints;
};

struct TimelineResult {
  std::vector<generation::TextInput> texts;  // per segment
  // Per segment: its text's length distribution when its length is drawn.
  std::vector<std::optional<generation::LengthDistribution>> lengths;
  std::vector<TimelineSample> samples;
  int threads = 0;
  generation::Precision precision = generation::Precision::kFp32;
};

// Throws t2m::Error naming the segment's `where` for an empty text, a text without known words, a
// length outside 4..196 frames; and for no segment or a sample count outside 1..64.
TimelineResult generate(generation::Pipeline& pipeline, const TimelineRequest& request);

}  // namespace t2m::timeline
