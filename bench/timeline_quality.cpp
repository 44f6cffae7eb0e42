// How well a timeline's segments meet, and whether each still does what its text says
// (docs/timeline.md). The measuring run of issue 15, on a dataset folder's test split and a bundle:
//
//   timeline_quality --data DATASET [--bundle DIR] [--timelines 100] [--seed 1] [--threads 2]
//                    [--crossfade 8] [--describe-samples 4 (0: none)] [--only PART,PART] [--json FILE]
//
// 1. Real motions of the test split (new_joints/): J_real (mean jerk), the 99th percentile of each
//    joint's frame-to-frame motion and of the pose change in the body frame, and the Peak Jerk / Area
//    Under the Jerk of windows centred on the middle of real clips (the "Real motions" row).
// 2. --timelines timelines of 2 and 3 segments (alternately): each segment a random caption of a
//    random test item with that item's length (so every boundary's 60-frame window fits), one sample
//    each, seed mix(seed, timeline). Generated with the carry-over, the naive concatenation (each
//    segment alone, restarted from c0; the features concatenated, so it starts where the previous
//    one ends and faces), the naive one with a --crossfade of the overlapping frames (linear) or
//    16/24 smoothstep ones, and the inertialization of 4..24 frames with and without a lead-in and
//    smoothing of the start, and each segment smoothed on its own at sigma 0.5..1 (smooth_sigma;
//    the default transition's) with and without inertialization (generation::GenerateOptions;
//    --only keeps the ways whose names contain a part; the parts are split at commas).
//    The floor: the same windows in single-prompt motions with no boundary (see the code), and
//    the floor smoothed alike at each sigma. Real motion's own rate of frame steps over the jump
//    limit, for reading the boundaries' rate against.
// 3. For each way: PJ and AUJ over all boundaries (skeleton/transitions.h), the boundaries with a
//    jump (a joint moving more than its real p99; "inherited" when the previous segment's own last
//    step already did) or a snap towards the rest pose, and the
//    evaluator's R-precision of the segments against their own texts in batches of 32, beside
//    single-prompt generation of the same texts, lengths and seeds.
// 4. Timelines of the sentences the bundled model covers: the label `t2m motion describe` gives
//    each segment (skeleton/motion_descriptors.h), against the single prompt's, for the carry-overs,
//    the naive concatenation and the transitions `t2m sample --transition` offers (those --only kept).
#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "model/bundle.h"
#include "model/evaluation.h"
#include "model/generation.h"
#include "model/metrics.h"
#include "model/train_data.h"
#include "skeleton/atomic_file.h"
#include "skeleton/error.h"
#include "skeleton/features.h"
#include "skeleton/motion_descriptors.h"
#include "skeleton/npy.h"
#include "skeleton/skeleton_def.h"
#include "skeleton/transitions.h"

namespace {

namespace fs = std::filesystem;
using namespace t2m;
using nlohmann::json;

struct Args {
  fs::path data, bundle = fs::path(T2M_SOURCE_DIR) / "assets" / "default", json_out;
  std::string only;
  int timelines = 100, threads = 2, crossfade = 8, describe_samples = 4;
  std::uint64_t seed = 1;
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) fail(k, "", "needs a value");
      return argv[++i];
    };
    if (k == "--data") a.data = value();
    else if (k == "--bundle") a.bundle = value();
    else if (k == "--json") a.json_out = value();
    else if (k == "--only") a.only = value();
    else if (k == "--timelines") a.timelines = std::stoi(value());
    else if (k == "--threads") a.threads = std::stoi(value());
    else if (k == "--crossfade") a.crossfade = std::stoi(value());
    else if (k == "--describe-samples") a.describe_samples = std::stoi(value());
    else if (k == "--seed") a.seed = std::stoull(value());
    else fail(k, "", "unknown option (see the comment at the top of bench/timeline_quality.cpp)");
  }
  if (a.data.empty()) fail("--data", "", "give the dataset folder (t2m dataset build, assets_spec/default_model.md)");
  if (a.timelines < 32) fail("--timelines", "", "at least 32 (R-precision needs a batch of 32 segments)");
  return a;
}

struct Way {
  std::string name;
  generation::GenerateOptions options;
  std::vector<generation::ItemResult> results;
};

struct Summary {
  double pj = 0, auj = 0;
  int boundaries = 0, jumps = 0, snaps = 0;
  int inherited = 0;  // jumps where the previous segment's own last step was already over the limit
  double worst_ratio_median = 0, worst_ratio_max = 0;
  double top3 = 0, top1 = 0, mm_dist = 0;
};

JointMotion slice(const JointMotion& m, int first, int frames) {
  JointMotion out(frames, m.num_joints, m.fps);
  std::copy(m.frame(first), m.frame(first) + static_cast<std::ptrdiff_t>(frames) * m.num_joints, out.positions.begin());
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) try {
  const Args a = parse(argc, argv);
  const bundle::Bundle b = bundle::load_bundle(a.bundle);
  const SkeletonDef& skeleton = skeleton_by_name(b.info.skeleton);
  const int dim = b.info.feature_dim;
  generation::PipelineOptions po;
  po.threads = a.threads;
  generation::Pipeline pipeline(b, po);
  eval::MatchingScorer scorer(b, a.threads);

  // ---- the real motions ----
  train::DataOptions opt;
  opt.dim_pose = dim;
  const train::DataSplit split = train::load_split(a.data, "test", train::Stats{b.mean, b.std}, opt, true);
  std::vector<JointMotion> real;
  for (const train::Clip& c : split.clips) real.push_back(read_joints_npy(a.data / "new_joints" / (c.id + ".npy")));
  std::vector<const JointMotion*> real_ptrs;
  for (const JointMotion& m : real) real_ptrs.push_back(&m);
  MeanJerkJob mean_jerk;
  mean_jerk.motions = real_ptrs;
  const double j_real = mean_jerk.run();
  FrameStepLimitsJob limits_job;
  limits_job.motions = real_ptrs;
  limits_job.skeleton = &skeleton;
  const FrameStepLimits limits = limits_job.run();
  // The rest pose: the mean features (what c0 decodes to: four frames of zeros, normalised).
  FeatureMotion mean_pose(1, dim);
  mean_pose.values = b.mean;
  RecoverFromRicJob rest_job;
  rest_job.features = &mean_pose;
  rest_job.skeleton = &skeleton;
  const JointMotion rest_motion = rest_job.run();
  const std::vector<glm::vec3> rest = pose_in_body_frame(rest_motion, 0, skeleton);
  // How often real motion itself "jumps" by the boundary test: frame steps t-1 -> t, mid-clip, at
  // which some joint moves more than its 99th percentile, so a rate of
  // jumps at the boundaries can be read against it.
  std::size_t real_steps = 0, real_jumps = 0;
  for (const JointMotion& m : real) {
    BoundaryContinuityJob c;
    c.joints = &m;
    c.limits = &limits;
    c.rest_pose = &rest;
    c.skeleton = &skeleton;
    for (int t = 1; t < m.num_frames; ++t) c.boundaries.push_back(t);
    if (c.boundaries.empty()) continue;
    for (const BoundaryCheck& k : c.run()) {
      ++real_steps;
      real_jumps += k.jump;
    }
  }
  std::printf("real motions: %zu of %zu frame steps (%.2f %%) are over the jump limit themselves\n", real_jumps,
              real_steps, 100.0 * static_cast<double>(real_jumps) / static_cast<double>(std::max<std::size_t>(1, real_steps)));
  TransitionJerkJob real_windows;
  real_windows.real_jerk = j_real;
  for (const JointMotion& m : real)
    if (m.num_frames >= 66) real_windows.windows.push_back({&m, m.num_frames / 2});
  const TransitionJerk real_jerk = real_windows.run();
  std::printf("real motions: %zu test clips, J_real %.5f m, p99 frame-to-frame: pelvis %.4f m, max joint %.4f m, "
              "pose %.4f m; PJ %.4f AUJ %.4f over %zu mid-clip windows\n",
              real.size(), j_real, limits.joint[0], *std::max_element(limits.joint.begin(), limits.joint.end()),
              limits.pose, real_jerk.peak_jerk, real_jerk.area_under_jerk, real_windows.windows.size());

  // ---- timelines of test captions ----
  std::mt19937_64 rng(a.seed);
  std::vector<generation::TextInput> texts;
  std::vector<generation::Item> timelines, singles;
  const int unit = b.info.unit_length;
  for (int t = 0; t < a.timelines; ++t) {
    generation::Item item;
    item.seed = train::mix_seed(a.seed, static_cast<std::uint64_t>(t));
    const int segments = 2 + t % 2;
    for (int j = 0; j < segments; ++j) {
      const train::TextItem& it = split.items[std::uniform_int_distribution<std::size_t>(0, split.items.size() - 1)(rng)];
      const train::Caption& c = it.captions[std::uniform_int_distribution<std::size_t>(0, it.captions.size() - 1)(rng)];
      texts.push_back(pipeline.encode_tokens(c.text, c.tokens));
      const int frames = std::clamp(it.length / unit * unit, 40, generation::kMaxFrames);
      generation::Segment s{static_cast<int>(texts.size()) - 1, generation::LengthSpec{static_cast<double>(frames), false},
                            "timeline " + std::to_string(t)};
      item.segments.push_back(s);
      generation::Item single;
      single.seed = train::mix_seed(a.seed, static_cast<std::uint64_t>(t), static_cast<std::uint64_t>(j));
      single.segments.push_back(s);
      singles.push_back(single);
    }
    timelines.push_back(item);
  }
  // The floor: the same windows without a boundary. For each boundary (segment j of length Lj
  // meeting segment j + 1 of length Lj1) a single prompt of segment j's text, min(Lj + Lj1, 196)
  // frames, its window centred at frame min(Lj, frames - 33): the generator's own jerk there.
  std::vector<generation::Item> floor_items;
  std::vector<int> floor_at;
  for (std::size_t t = 0; t < timelines.size(); ++t)
    for (std::size_t j = 0; j + 1 < timelines[t].segments.size(); ++j) {
      const int lj = static_cast<int>(timelines[t].segments[j].length->value);
      const int lj1 = static_cast<int>(timelines[t].segments[j + 1].length->value);
      const int frames = std::min(lj + lj1, generation::kMaxFrames);
      generation::Item f;
      f.seed = train::mix_seed(a.seed, t, 100 + j);
      f.segments.push_back({timelines[t].segments[j].text, generation::LengthSpec{static_cast<double>(frames), false},
                            "floor " + std::to_string(t)});
      floor_items.push_back(f);
      floor_at.push_back(std::min(lj, frames - 33));
    }
  std::vector<Way> ways;
  auto add_way = [&](std::string name, generation::Boundary boundary) -> generation::GenerateOptions& {
    ways.push_back(Way{std::move(name), {}, {}});
    ways.back().options.boundary = boundary;
    return ways.back().options;
  };
  using generation::Boundary;
  add_way("carry-over (states + code)", Boundary::kCarryOver);
  add_way("carry-over, decoded whole", Boundary::kCarryOver).decode_whole = true;
  add_way("code only, decoded whole", Boundary::kCarryCode).decode_whole = true;
  add_way("naive concatenation", Boundary::kRestart);
  add_way("naive + cross-fade " + std::to_string(a.crossfade), Boundary::kRestart).crossfade_frames = a.crossfade;
  for (int f : {16, 24}) {
    generation::GenerateOptions& o = add_way("naive + smoothstep cross-fade " + std::to_string(f), Boundary::kRestart);
    o.crossfade_frames = f;
    o.crossfade_shape = generation::Fade::kSmooth;
  }
  for (int lead : {0, 8, 16})
    for (int f : {8, 16, 24}) {
      if (lead == 16 && f != 16) continue;
      generation::GenerateOptions& o = add_way(
          "inertialize " + std::to_string(f) + (lead ? ", lead-in " + std::to_string(lead) : std::string()), Boundary::kRestart);
      o.inertialize_frames = f;
      o.lead_in_frames = lead;
    }
  {
    generation::GenerateOptions& o = add_way("inertialize 4", Boundary::kRestart);
    o.inertialize_frames = 4;
  }
  for (int lead : {0, 8})
    for (int f : {16, 32}) {  // these smooth the generator's own output after the boundary
      generation::GenerateOptions& o = add_way(
          "inertialize 8" + (lead ? ", lead-in " + std::to_string(lead) : std::string()) + ", smoothing " + std::to_string(f),
          Boundary::kRestart);
      o.inertialize_frames = 8;
      o.lead_in_frames = lead;
      o.smooth_frames = f;
    }
  for (double sigma : {0.5, 0.6, 0.75, 1.0}) {  // each segment smoothed on its own (a Gaussian)
    char tag[32];
    std::snprintf(tag, sizeof tag, "%.2g", sigma);
    add_way(std::string("naive, smoothing all ") + tag, Boundary::kRestart).smooth_sigma = sigma;
    generation::GenerateOptions& o = add_way(std::string("inertialize 8, smoothing all ") + tag, Boundary::kRestart);
    o.inertialize_frames = 8;
    o.smooth_sigma = sigma;
  }
  if (!a.only.empty()) {  // --only: the ways whose names contain one of the comma-separated parts
    std::vector<Way> kept;
    for (Way& w : ways) {
      bool keep = false;
      for (std::size_t from = 0; from <= a.only.size();) {
        const std::size_t to = std::min(a.only.find(',', from), a.only.size());
        keep = keep || (to > from && w.name.find(a.only.substr(from, to - from)) != std::string::npos);
        from = to + 1;
      }
      if (keep) kept.push_back(std::move(w));
    }
    ways = std::move(kept);
  }

  for (Way& w : ways) {
    w.options.normalised = true;
    w.options.attention = false;
    w.results = pipeline.generate(texts, timelines, w.options);
  }
  generation::GenerateOptions single_options;
  single_options.normalised = true;
  single_options.attention = false;
  const std::vector<generation::ItemResult> single = pipeline.generate(texts, singles, single_options);
  const std::vector<generation::ItemResult> floor_made = pipeline.generate(texts, floor_items, single_options);
  TransitionJerkJob floor_job;
  floor_job.real_jerk = j_real;
  std::vector<const JointMotion*> floor_ptrs;
  for (std::size_t i = 0; i < floor_made.size(); ++i) {
    floor_job.windows.push_back({&floor_made[i].joints, floor_at[i]});
    floor_ptrs.push_back(&floor_made[i].joints);
  }
  const TransitionJerk floor_jerk = floor_job.run();
  MeanJerkJob floor_mean;
  floor_mean.motions = floor_ptrs;
  const double j_gen = floor_mean.run();

  auto segment_scores = [&](const std::vector<generation::ItemResult>& results, std::vector<std::vector<float>>& keep) {
    std::vector<const generation::TextInput*> ts;
    keep.clear();
    for (const generation::ItemResult& r : results)
      for (const generation::SegmentResult& s : r.segments) {
        ts.push_back(&texts[static_cast<std::size_t>(s.text)]);
        keep.emplace_back(r.normalised.begin() + static_cast<std::ptrdiff_t>(s.start_frame) * dim,
                          r.normalised.begin() + static_cast<std::ptrdiff_t>(s.start_frame + s.frames) * dim);
      }
    std::vector<const std::vector<float>*> ms;
    for (const auto& m : keep) ms.push_back(&m);
    return scorer.score(ts, ms, 32);
  };
  std::vector<std::vector<float>> keep;
  const metrics::MatchingResult single_match = segment_scores(single, keep);

  json report;
  report["bundle"] = fs::absolute(a.bundle).string();
  report["data"] = fs::absolute(a.data).string();
  report["timelines"] = a.timelines;
  report["seed"] = a.seed;
  report["j_real"] = j_real;
  report["p99_step_m"] = limits.joint;
  report["p99_pose_m"] = limits.pose;
  report["real"] = {{"pj", real_jerk.peak_jerk}, {"auj", real_jerk.area_under_jerk}, {"curve", real_jerk.curve},
                    {"frame_steps", real_steps}, {"frame_steps_over_limit", real_jumps}};
  report["single_prompt"] = {{"top1", single_match.r_precision[0]}, {"top3", single_match.r_precision[2]},
                             {"mm_dist", single_match.matching_score}, {"segments", single_match.samples}};
  std::printf("\n| way | PJ | AUJ | boundaries with a jump | snaps to rest | worst step / p99 (median, max) | "
              "segment top-1 | segment top-3 (of single prompts') | MM-Dist |\n|---|---|---|---|---|---|---|---|---|\n");
  std::printf("| real motions (mid-clip windows) | %.4f | %.4f | – | – | – | – | – | – |\n", real_jerk.peak_jerk,
              real_jerk.area_under_jerk);
  std::printf("| single prompts, no boundary (the floor: same windows, %zu motions; mean jerk %.4f) | %.4f | %.4f | – | – | – | – | – | – |\n",
              floor_made.size(), j_gen, floor_jerk.peak_jerk, floor_jerk.area_under_jerk);
  report["floor"] = {{"pj", floor_jerk.peak_jerk}, {"auj", floor_jerk.area_under_jerk}, {"curve", floor_jerk.curve},
                     {"mean_jerk", j_gen}, {"motions", floor_made.size()}};
  for (double sigma : {0.5, 0.6, 0.75, 1.0}) {  // the floor of the smoothed ways: the same windows, smoothed alike
    generation::GenerateOptions o = single_options;
    o.smooth_sigma = sigma;
    const std::vector<generation::ItemResult> made = pipeline.generate(texts, floor_items, o);
    TransitionJerkJob job;
    job.real_jerk = j_real;
    MeanJerkJob mean;
    for (std::size_t i = 0; i < made.size(); ++i) {
      job.windows.push_back({&made[i].joints, floor_at[i]});
      mean.motions.push_back(&made[i].joints);
    }
    const TransitionJerk tj = job.run();
    const double mj = mean.run();
    std::printf("| the floor smoothed alike (smoothing all %.2g; mean jerk %.4f) | %.4f | %.4f | – | – | – | – | – | – |\n",
                sigma, mj, tj.peak_jerk, tj.area_under_jerk);
    char key[32];
    std::snprintf(key, sizeof key, "floor_smoothed_%.2g", sigma);
    report[key] = {{"pj", tj.peak_jerk}, {"auj", tj.area_under_jerk}, {"mean_jerk", mj}};
  }
  for (Way& w : ways) {
    Summary s;
    TransitionJerkJob jerk;
    jerk.real_jerk = j_real;
    std::vector<double> ratios;
    for (const generation::ItemResult& r : w.results) {
      BoundaryContinuityJob c;
      c.joints = &r.joints;
      c.limits = &limits;
      c.rest_pose = &rest;
      c.skeleton = &skeleton;
      for (std::size_t j = 1; j < r.segments.size(); ++j) {
        c.boundaries.push_back(r.segments[j].start_frame);
        jerk.windows.push_back({&r.joints, r.segments[j].start_frame});
      }
      BoundaryContinuityJob inside = c;  // the previous segment's own last step (b-2 -> b-1)
      for (int& b : inside.boundaries) b -= 1;
      const std::vector<BoundaryCheck> own = inside.run();
      std::size_t at = 0;
      for (const BoundaryCheck& k : c.run()) {
        s.inherited += k.jump && own[at++].worst_ratio > 1.0;
        ++s.boundaries;
        s.jumps += k.jump;
        s.snaps += k.snap;
        ratios.push_back(k.worst_ratio);
      }
    }
    const TransitionJerk tj = jerk.run();
    s.pj = tj.peak_jerk;
    s.auj = tj.area_under_jerk;
    s.worst_ratio_median = median(ratios);
    s.worst_ratio_max = *std::max_element(ratios.begin(), ratios.end());
    const metrics::MatchingResult m = segment_scores(w.results, keep);
    s.top1 = m.r_precision[0];
    s.top3 = m.r_precision[2];
    s.mm_dist = m.matching_score;
    std::printf("| %s | %.4f | %.4f | %d / %d (%d inherited) | %d | %.2f, %.2f | %.3f | %.3f (%.1f %%) | %.3f |\n", w.name.c_str(), s.pj,
                s.auj, s.jumps, s.boundaries, s.inherited, s.snaps, s.worst_ratio_median, s.worst_ratio_max, s.top1, s.top3,
                100.0 * s.top3 / single_match.r_precision[2], s.mm_dist);
    report["ways"][w.name] = {{"pj", s.pj},
                              {"auj", s.auj},
                              {"curve", tj.curve},
                              {"boundaries", s.boundaries},
                              {"jumps", s.jumps},
                              {"jumps_inherited", s.inherited},
                              {"snaps", s.snaps},
                              {"worst_ratio_median", s.worst_ratio_median},
                              {"worst_ratio_max", s.worst_ratio_max},
                              {"top1", s.top1},
                              {"top3", s.top3},
                              {"top3_of_single", s.top3 / single_match.r_precision[2]},
                              {"mm_dist", s.mm_dist}};
  }
  std::printf("| single prompts (same texts, lengths) | – | – | – | – | – | %.3f | %.3f | %.3f |\n",
              single_match.r_precision[0], single_match.r_precision[2], single_match.matching_score);
  std::fflush(stdout);

  if (a.describe_samples < 1) {
    if (!a.json_out.empty()) write_file_atomic(a.json_out, report.dump(1) + "\n");
    return 0;
  }
  // ---- the covered sentences, segment by segment ----
  const std::vector<std::pair<std::string, ActionLabel>> covered = {
      {"a person walks forward", ActionLabel::Walk},
      {"someone runs fast", ActionLabel::Run},
      {"a man walks forward and turns left", ActionLabel::TurnLeft},
      {"a person waves with the right hand", ActionLabel::WaveRight},
      {"a person waves with both hands", ActionLabel::WaveBoth},
      {"a person raises both hands", ActionLabel::RaiseBoth},
      {"a person raises the right hand", ActionLabel::RaiseRight},
  };
  std::vector<generation::TextInput> ctexts;
  for (const auto& [s, l] : covered) ctexts.push_back(pipeline.encode(s));
  // Every ordered pair of different sentences, and as many triples, lengths drawn.
  std::vector<generation::Item> citems, csingle;
  std::mt19937_64 crng(a.seed + 1);
  const int n = static_cast<int>(covered.size());
  std::vector<std::vector<int>> orders;
  for (int x = 0; x < n; ++x)
    for (int y = 0; y < n; ++y)
      if (x != y) orders.push_back({x, y});
  const std::size_t pairs = orders.size();
  for (std::size_t i = 0; i < pairs; ++i) {
    std::vector<int> o(3);
    do {
      for (int& v : o) v = std::uniform_int_distribution<int>(0, n - 1)(crng);
    } while (o[0] == o[1] || o[1] == o[2]);
    orders.push_back(o);
  }
  for (std::size_t t = 0; t < orders.size(); ++t)
    for (int k = 0; k < a.describe_samples; ++k) {
      generation::Item item;
      item.seed = train::mix_seed(a.seed, 1000 + t);
      item.sample = k;
      for (int s : orders[t]) item.segments.push_back({s, std::nullopt, covered[static_cast<std::size_t>(s)].first});
      citems.push_back(item);
    }
  for (int s = 0; s < n; ++s)
    for (int k = 0; k < a.describe_samples * 6; ++k) {
      generation::Item item;
      item.seed = train::mix_seed(a.seed, 2000 + static_cast<std::uint64_t>(s));
      item.sample = k;
      item.segments.push_back({s, std::nullopt, covered[static_cast<std::size_t>(s)].first});
      csingle.push_back(item);
    }
  auto label_of = [](const JointMotion& j) {
    MotionDescriptorsJob d;
    d.joints = &j;
    return classify_action(d.run());
  };
  // The columns: the carry-overs and the naive baseline, and every transition `t2m sample
  // --timeline --transition` offers (the ways --only kept of them).
  const std::vector<std::string> columns = {"carry-over (states + code)", "code only, decoded whole",
                                            "naive concatenation", "naive + cross-fade " + std::to_string(a.crossfade),
                                            "naive + smoothstep cross-fade 16", "inertialize 8",
                                            "inertialize 8, lead-in 8", "inertialize 8, smoothing 32",
                                            "inertialize 8, smoothing all 0.6", "inertialize 8, smoothing all 0.75"};
  std::vector<const Way*> shown;
  for (const std::string& c : columns)
    for (const Way& w : ways)
      if (w.name == c) shown.push_back(&w);
  std::string header = "\n| sentence | expected | single prompt |", rule = "|---|---|---|";
  for (const Way* w : shown) {
    header += " " + w->name + " |";
    rule += "---|";
  }
  std::printf("%s\n%s\n", header.c_str(), rule.c_str());
  // sentence -> (hits, samples) of the single prompt, then of each shown way
  std::map<int, std::vector<std::array<int, 2>>> hits;
  for (int s = 0; s < n; ++s) hits[s].assign(shown.size() + 1, {0, 0});
  for (const generation::ItemResult& r : pipeline.generate(ctexts, csingle, {})) {
    auto& h = hits[r.segments[0].text][0];
    h[0] += label_of(r.joints) == covered[static_cast<std::size_t>(r.segments[0].text)].second;
    ++h[1];
  }
  for (std::size_t w = 0; w < shown.size(); ++w) {
    generation::GenerateOptions o = shown[w]->options;
    o.normalised = false;
    for (const generation::ItemResult& r : pipeline.generate(ctexts, citems, o))
      for (const generation::SegmentResult& seg : r.segments) {
        auto& h = hits[seg.text][w + 1];
        h[0] += label_of(slice(r.joints, seg.start_frame, seg.frames)) == covered[static_cast<std::size_t>(seg.text)].second;
        ++h[1];
      }
  }
  std::vector<std::array<int, 2>> total(shown.size() + 1, {0, 0});
  for (const auto& [s, h] : hits) {
    std::string row = "| " + covered[static_cast<std::size_t>(s)].first + " | " +
                      action_label_name(covered[static_cast<std::size_t>(s)].second) + " |";
    nlohmann::json j = nlohmann::json::object();
    for (std::size_t c = 0; c < h.size(); ++c) {
      row += " " + std::to_string(h[c][0]) + "/" + std::to_string(h[c][1]) + " |";
      total[c][0] += h[c][0];
      total[c][1] += h[c][1];
      j[c == 0 ? std::string("single prompt") : shown[c - 1]->name] = {h[c][0], h[c][1]};
    }
    std::printf("%s\n", row.c_str());
    report["describe"][covered[static_cast<std::size_t>(s)].first] = j;
  }
  std::string all = "| all | |";
  for (const auto& t : total) {
    char cell[64];
    std::snprintf(cell, sizeof cell, " %d/%d (%.1f %%) |", t[0], t[1], 100.0 * t[0] / std::max(1, t[1]));
    all += cell;
  }
  std::printf("%s\n", all.c_str());
  std::fflush(stdout);
  if (!a.json_out.empty()) write_file_atomic(a.json_out, report.dump(1) + "\n");
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "timeline_quality: error: %s\n", e.what());
  return 1;
}
