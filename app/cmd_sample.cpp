// t2m length: the length distribution of a text (a histogram in seconds, or --json).
// t2m sample: N motions for a text (or for every line of --prompts FILE), written as features .npy,
// joints .npy (HumanML3D new_joints layout), BVH (t2m skeleton) and a .json with text, tokens,
// length, seed, bundle and the attention weights of every step; or N samples of a timeline of
// prompts (--timeline FILE, model/timeline.h), one motion each with a .json of its segments.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/bundle_option.h"
#include "app/commands.h"
#include "app/sample_export.h"
#include "app/timeline_export.h"
#include "model/bundle.h"
#include "model/runtime/thread_pool.h"
#include "model/sampler.h"
#include "model/text/prompt_file.h"
#include "model/timeline.h"
#include "skeleton/error.h"
#include "skeleton/resample.h"

namespace t2m::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kBarWidth = 40;

struct CommonOptions {
  std::string text;
  std::string bundle;
  int threads = 0;
  std::string precision = "auto";
};

std::unique_ptr<sampler::Sampler> make_sampler(const CommonOptions& o) {
  const fs::path dir = resolve_bundle_dir(o.bundle);
  sampler::SamplerOptions so;
  so.threads = o.threads;
  so.precision = sampler::parse_precision(o.precision, "--precision");
  return std::make_unique<sampler::Sampler>(bundle::load_bundle(dir), so);
}

// The words no training caption of the bundle used, with the nearest covered ones (empty for a
// bundle without caption_words.json).
std::vector<bundle::WordCoverage> untrained_of(const sampler::Sampler& s, const sampler::TextInput& in) {
  const bundle::Bundle& b = s.bundle();
  if (!b.caption_words) return {};
  std::vector<bundle::WordCoverage> out = bundle::untrained_words(in.tokens, *b.caption_words, b.vocabulary);
  out.erase(std::remove_if(out.begin(), out.end(),
                           [&](const bundle::WordCoverage& c) {
                             return std::find(in.unknown_words.begin(), in.unknown_words.end(), c.word) !=
                                    in.unknown_words.end();
                           }),
            out.end());
  return out;
}

void report_untrained(const std::vector<bundle::WordCoverage>& untrained) {
  if (untrained.empty()) return;
  std::fprintf(stderr, "note: the model was not trained on: %s\n", bundle::describe_untrained(untrained).c_str());
}

json untrained_json(const std::vector<bundle::WordCoverage>& untrained) {
  json a = json::array();
  for (const auto& c : untrained) a.push_back({{"word", c.word}, {"nearest", c.nearest}});
  return a;
}

void report_text(const sampler::TextInput& in) {
  std::string toks;
  for (const auto& t : in.tokens) toks += (toks.empty() ? "" : " ") + t;
  std::fprintf(stderr, "tokens: %s\n", toks.c_str());
  if (in.dropped_tokens > 0)
    std::fprintf(stderr, "note: the text has more than 20 tokens; the last %d were cut\n", in.dropped_tokens);
  if (!in.unknown_words.empty()) {
    std::string w;
    for (const auto& u : in.unknown_words) w += (w.empty() ? "" : ", ") + u;
    std::fprintf(stderr, "note: not in the vocabulary (read as 'unk'): %s\n", w.c_str());
  }
}

json text_json(const sampler::TextInput& in) {
  return {{"text", in.text}, {"tokens", in.tokens}, {"dropped_tokens", in.dropped_tokens},
          {"cap_len", in.cap_len}, {"unknown_words", in.unknown_words}};
}

void run_length(const CommonOptions& o, bool as_json) {
  auto s = make_sampler(o);
  const sampler::TextInput in = s->encode(o.text);
  const sampler::LengthDistribution d = s->length_distribution(in);
  const std::vector<bundle::WordCoverage> untrained = untrained_of(*s, in);
  const int best = d.most_likely_class();
  double expected = 0.0;
  for (std::size_t c = 0; c < d.probabilities.size(); ++c) expected += d.probabilities[c] * d.seconds_of(static_cast<int>(c));
  if (as_json) {
    json j = text_json(in);
    j["unit_length"] = d.unit_length;
    j["fps"] = d.fps;
    j["probabilities"] = d.probabilities;
    j["most_likely"] = {{"class", best}, {"frames", best * d.unit_length}, {"seconds", d.seconds_of(best)}};
    j["expected_seconds"] = expected;
    if (s->bundle().caption_words) j["untrained_words"] = untrained_json(untrained);
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  report_text(in);
  report_untrained(untrained);
  double top = 0.0;
  for (double p : d.probabilities) top = std::max(top, p);
  std::printf("%8s %7s %7s\n", "seconds", "frames", "p");
  for (std::size_t c = 0; c < d.probabilities.size(); ++c) {
    const double p = d.probabilities[c];
    const int bar = top > 0 ? static_cast<int>(p / top * kBarWidth + 0.5) : 0;
    std::printf("%8.2f %7d %7.4f %s%s\n", d.seconds_of(static_cast<int>(c)), static_cast<int>(c) * d.unit_length, p,
                std::string(static_cast<std::size_t>(bar), '#').c_str(), static_cast<int>(c) == best ? "  <- most likely" : "");
  }
  std::printf("most likely: %.2f s (%d frames, p = %.3f); expected %.2f s\n", d.seconds_of(best),
              best * d.unit_length, d.probabilities[best], expected);
}

struct Prompt {
  std::string text;
  std::optional<sampler::LengthSpec> length;
  std::string where;  // "FILE: line N" or "--text"
};

// The prompt file through the torch-free reader the fuzzer and prompt_file_test exercise.
std::vector<Prompt> read_prompts(const fs::path& path) {
  std::vector<Prompt> out;
  for (text::Prompt& p : text::read_prompt_file(path)) {
    Prompt q{std::move(p.text), std::nullopt, std::move(p.where)};
    if (p.length) q.length = sampler::LengthSpec{p.length->value, p.length->seconds};
    out.push_back(std::move(q));
  }
  return out;
}

void progress(int done, int total) {
  const int width = 30;
  const int filled = total ? done * width / total : width;
  std::fprintf(stderr, "\r[%s%s] %d/%d", std::string(static_cast<std::size_t>(filled), '#').c_str(),
               std::string(static_cast<std::size_t>(width - filled), '.').c_str(), done, total);
  if (done == total) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

// t2m sample --timeline: N samples of the whole timeline, a set of files each.
// `files`: the --format switches; BVH and glTF need the t2m rig (features and joints are always written).
void run_timeline(const CommonOptions& o, const fs::path& file, int n, std::uint64_t seed, const fs::path& out_dir,
                  const app::SampleExport& files, const std::string& transition) {
  timeline::TimelineRequest req;
  req.transition = transition;
  req.segments = timeline::read_timeline(file);
  req.num_samples = n;
  req.seed = seed;
  auto s = make_sampler(o);
  const bool t2m_rig = s->bundle().info.skeleton == "t2m";
  const timeline::TimelineResult r = timeline::generate(s->pipeline(), req);
  for (std::size_t j = 0; j < r.texts.size(); ++j)
    if (!r.texts[j].unknown_words.empty()) {
      std::string w;
      for (const auto& u : r.texts[j].unknown_words) w += (w.empty() ? "" : ", ") + u;
      std::fprintf(stderr, "note: %s: not in the vocabulary (read as 'unk'): %s\n", req.segments[j].where.c_str(), w.c_str());
    }
  for (std::size_t k = 0; k < r.samples.size(); ++k) {
    const timeline::TimelineSample& smp = r.samples[k];
    char stem[64];
    std::snprintf(stem, sizeof stem, "timeline_%02d", smp.index);
    app::TimelineExport where;
    where.dir = out_dir;
    where.stem = stem;
    where.source = file;
    where.seed = seed;
    where.bundle = s->bundle().dir;
    where.bvh = files.bvh && t2m_rig;
    where.glb = files.glb && t2m_rig;
    where.gltf = files.gltf && t2m_rig;
    app::write_timeline_files(where, req, r, k);
    std::string starts;
    for (const generation::SegmentResult& g : smp.segments)
      starts += (starts.empty() ? "" : ", ") + std::to_string(g.start_frame);
    std::printf("%s: %d frames (%.2f s), segments start at frames %s\n", (out_dir / stem).string().c_str(), smp.frames,
                smp.frames / static_cast<double>(smp.features.fps), starts.c_str());
  }
}

}  // namespace

void add_sample_commands(CLI::App& root) {
  {
    auto* cmd = root.add_subcommand("length", "Show the length distribution the model predicts for a text");
    auto o = std::make_shared<CommonOptions>();
    auto as_json = std::make_shared<bool>(false);
    cmd->add_option("--text", o->text, "The description")->required();
    add_bundle_option(cmd, o->bundle);
    cmd->add_option("--threads", o->threads, "Threads for the networks (default: all cores)")->check(CLI::NonNegativeNumber);
    cmd->add_flag("--json", *as_json, "Print JSON instead of a table");
    cmd->callback([o, as_json] { run_length(*o, *as_json); });
  }
  {
    auto* cmd = root.add_subcommand("sample", "Generate motions for a text (or for every line of a prompt file)");
    auto o = std::make_shared<CommonOptions>();
    auto n = std::make_shared<int>(1);
    auto seed = std::make_shared<std::uint64_t>(0);
    auto out = std::make_shared<std::string>();
    auto length = std::make_shared<std::string>();
    auto prompts = std::make_shared<std::string>();
    auto formats = std::make_shared<std::string>("npy,bvh");
    auto fps = std::make_shared<double>(0.0);
    auto timeline_file = std::make_shared<std::string>();
    auto transition = std::make_shared<std::string>(timeline::kDefaultTransition);
    auto* text_opt = cmd->add_option("--text", o->text, "The description");
    auto* prompts_opt = cmd->add_option("--prompts", *prompts, "File with one 'text#frames' or 'text#NA' per line");
    auto* timeline_opt = cmd->add_option(
        "--timeline", *timeline_file,
        "File of segments in a row, one 'text#3.2s', 'text#64' (frames) or 'text#NA' a line: one motion of them all");
    text_opt->excludes(prompts_opt);
    timeline_opt->excludes(text_opt)->excludes(prompts_opt);
    auto* transition_opt = cmd->add_option("--transition", *transition, timeline::transition_help())->capture_default_str();
    cmd->add_option("-n,--num-samples", *n, "Samples per text (1-64)")->check(CLI::Range(1, sampler::kMaxSamples));
    cmd->add_option("--seed", *seed, "Random seed (sample k of a seed is the same for any -n)");
    cmd->add_option("--out", *out, "Output folder (created if missing)")->required();
    cmd->add_option("--length", *length, "Length in frames (64) or seconds (3.2s), 4-196 frames; default: sampled");
    cmd->add_option("--format", *formats,
                    "Motion files per sample, a list of features, joints, npy (both), bvh, glb, gltf (glTF 2.0:\n"
                    "SMPL skin, animation, capsule body; bvh and glTF for the t2m skeleton); the .json is always written")
        ->capture_default_str();
    auto* fps_opt = cmd->add_option("--fps", *fps,
                                    "Frame rate of the joints, BVH and glTF files, 0 < fps <= 240 (resampled from 20: slerp of\n"
                                    "the rotations, lerp of the root, duration kept); default: 20");
    add_bundle_option(cmd, o->bundle);
    cmd->add_option("--threads", o->threads, "Threads for the networks (default: all cores)")->check(CLI::NonNegativeNumber);
    cmd->add_option("--precision", o->precision,
                    "Generator weights: auto (fp16 when that is exact, as for float16 bundles; else fp32), fp32, fp16 (half weights, fp32 sums: half the memory traffic), int8 (int8 weights times int16-rounded inputs, integer sums: a quarter of the traffic), bf16 (fast only with bf16 instructions); README")
        ->capture_default_str();
    cmd->callback([=] {
      app::SampleExport files;  // the switches of --format, checked before the model loads
      app::parse_export_formats(*formats, files);
      if (fps_opt->count() > 0) check_export_fps(*fps, "", "--fps");
      if (transition_opt->count() > 0 && timeline_file->empty())
        fail("--transition", "", "only with --timeline (how its segments meet)");
      if (!timeline_file->empty()) {
        timeline::transition_by_name(*transition);  // before the model loads
        if (!length->empty()) fail("--length", "", "give lengths in the timeline file (text#3.2s) with --timeline");
        if (fps_opt->count() > 0) fail("--fps", "", "timelines are written at the model's 20 fps (resample with t2m motion convert --fps)");
        const fs::path out_dir = *out;
        std::error_code ec;
        fs::create_directories(out_dir, ec);
        if (!fs::is_directory(out_dir)) fail(out_dir.string(), "", "cannot create the output folder");
        return run_timeline(*o, *timeline_file, *n, *seed, out_dir, files, *transition);
      }
      std::vector<Prompt> list;
      if (!prompts->empty()) {
        if (!length->empty()) fail("--length", "", "give lengths in the prompt file (text#frames) with --prompts");
        list = read_prompts(*prompts);
      } else {
        if (o->text.empty()) fail("--text", "", "give --text or --prompts");
        Prompt p{o->text, std::nullopt, "--text"};
        if (!length->empty()) p.length = sampler::parse_length(*length);
        list.push_back(p);
      }
      const fs::path out_dir = *out;
      std::error_code ec;
      fs::create_directories(out_dir, ec);
      if (!fs::is_directory(out_dir)) fail(out_dir.string(), "", "cannot create the output folder");
      auto s = make_sampler(*o);
      const bool t2m_rig = s->bundle().info.skeleton == "t2m";
      if (!t2m_rig && (files.bvh || files.glb || files.gltf))
        std::fprintf(stderr, "note: no BVH or glTF for the %s skeleton (the SMPL rig is t2m only)\n",
                     s->bundle().info.skeleton.c_str());
      if (!t2m_rig && fps_opt->count() > 0) fail("--fps", "", "resampling needs the t2m skeleton's rig");
      const bool many = list.size() > 1;
      for (std::size_t i = 0; i < list.size(); ++i) {
        sampler::SampleRequest req;
        req.text = list[i].text;
        req.num_samples = *n;
        req.seed = *seed;
        req.length = list[i].length;
        sampler::SampleResult r;
        if (!many) s->encode(req.text);  // loads the tokenizer (WordNet) once, outside the time below
        const auto started = std::chrono::steady_clock::now();
        const runtime::ThreadPool::Stats pool0 = runtime::pool().stats();
        try {
          r = s->sample(req);
        } catch (const Error& e) {
          if (!many) throw;
          throw Error(list[i].where + ": " + e.what());
        }
        if (!many) {
          // The generation alone (the model and the tokenizer loaded, as in the viewer's worker):
          // what the viewer's Generate is compared with (bench/viewer_generate_while_playing.sh).
          const runtime::ThreadPool::Stats pool1 = runtime::pool().stats();
          const double solo = pool1.stages > pool0.stages ? static_cast<double>(pool1.solo - pool0.solo) /
                                                                static_cast<double>(pool1.stages - pool0.stages)
                                                          : 0.0;
          std::fprintf(stderr, "sampled %d motion%s in %.3f s (%d threads, %s; %.0f %% of the pool's stages solo)\n", *n,
                       *n == 1 ? "" : "s",
                       std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(), r.threads,
                       sampler::precision_name(r.precision), 100.0 * solo);
          report_text(r.text);
          report_untrained(untrained_of(*s, r.text));
        } else if (const auto u = untrained_of(*s, r.text); !u.empty()) {
          std::fprintf(stderr, "%s: note: the model was not trained on: %s\n", list[i].where.c_str(),
                       bundle::describe_untrained(u).c_str());
        }
        for (const sampler::Sample& smp : r.samples) {
          char stem[64];
          if (many)
            std::snprintf(stem, sizeof stem, "prompt_%03zu_sample_%02d", i, smp.index);
          else
            std::snprintf(stem, sizeof stem, "sample_%02d", smp.index);
          app::SampleExport where = files;
          where.dir = out_dir;
          where.stem = stem;
          where.seed = *seed;
          where.bundle = s->bundle().dir;
          where.threads = r.threads;
          where.precision = sampler::precision_name(r.precision);
          where.bvh = files.bvh && t2m_rig;
          where.glb = files.glb && t2m_rig;
          where.gltf = files.gltf && t2m_rig;
          where.fps = fps_opt->count() > 0 ? *fps : 0.0;
          app::write_sample_files(where, r.text, smp);
          if (!many)
            std::printf("%s: %d frames (%.2f s%s)\n", (out_dir / stem).string().c_str(), smp.frames,
                        smp.frames / static_cast<double>(smp.features.fps), smp.length_sampled ? ", sampled" : "");
        }
        if (many) progress(static_cast<int>(i + 1), static_cast<int>(list.size()));
      }
    });
  }
}

}  // namespace t2m::app
