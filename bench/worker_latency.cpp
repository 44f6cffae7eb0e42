// Issue 14: the viewer's worker against `t2m sample` on the same request, in one process, both
// loaded and warm. Alternates, for --runs rounds: (a) Sampler::sample alone, as the timed section of
// `t2m sample` (the text tokenised once before); (b) the parts the worker adds before it
// (encode, untrained-word coverage, the length histogram), each timed; (c) a whole round trip
// through GenerationWorker (submit, then poll every 2 ms as the window does each frame) with the
// worker's own seconds. Prints medians and the ratio (c)/(a).
//
//   worker_latency [--bundle DIR (assets/default)] [--runs 9] [--samples 8] [--threads 2]
//                  [--text "..."] [--seed 7] [--length FRAMES (default: drawn)] [--gap-ms 0]
// --gap-ms: idle time before each round trip, as between a user's clicks.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "app/generation_worker.h"
#include "model/bundle.h"

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  std::string bundle_dir = std::string(T2M_SOURCE_DIR) + "/assets/default";
  std::string text = "a person walks forward and waves the right hand";
  int runs = 9, samples = 8, threads = 2, length = 0, gap_ms = 0;
  std::uint64_t seed = 7;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool v = i + 1 < argc;
    if (a == "--bundle" && v) bundle_dir = argv[++i];
    else if (a == "--runs" && v) runs = std::atoi(argv[++i]);
    else if (a == "--samples" && v) samples = std::atoi(argv[++i]);
    else if (a == "--threads" && v) threads = std::atoi(argv[++i]);
    else if (a == "--text" && v) text = argv[++i];
    else if (a == "--seed" && v) seed = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--length" && v) length = std::atoi(argv[++i]);
    else if (a == "--gap-ms" && v) gap_ms = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr, "worker_latency: error: %s: unknown option or missing value\n", a.c_str());
      return 2;
    }
  }
  if (runs < 1 || samples < 1 || samples > 64) {
    std::fprintf(stderr, "worker_latency: error: --runs must be >= 1 and --samples 1..64\n");
    return 2;
  }
  try {
    t2m::sampler::SamplerOptions so;
    so.threads = threads;
    t2m::sampler::Sampler direct(t2m::bundle::load_bundle(bundle_dir), so);
    t2m::app::GenerationWorkerOptions wo;
    wo.bundle_dir = bundle_dir;
    wo.sampler = so;
    t2m::app::GenerationWorker worker(wo);
    if (!worker.wait_idle(600) || worker.status().phase != t2m::app::GenerationPhase::Idle) {
      std::fprintf(stderr, "worker_latency: error: %s: %s\n", bundle_dir.c_str(), worker.status().message.c_str());
      return 1;
    }
    t2m::sampler::SampleRequest sr;
    sr.text = text;
    sr.num_samples = samples;
    sr.seed = seed;
    if (length > 0) sr.length = t2m::sampler::LengthSpec{static_cast<double>(length), false};
    t2m::app::GenerationRequest gr;
    gr.text = text;
    gr.num_samples = samples;
    gr.seed = seed;
    if (length > 0) gr.length_frames = length;
    direct.encode(text);  // the tokenizer loaded, as `t2m sample` does before its timer
    std::vector<double> a, enc, hist, c, cw;
    for (int r = 0; r <= runs; ++r) {  // round 0 warms both and is not counted
      if (gap_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(gap_ms));
      auto t = Clock::now();
      (void)direct.sample(sr);
      const double ta = since(t);
      t = Clock::now();
      const t2m::sampler::TextInput in = direct.encode(text);
      const double te = since(t);
      t = Clock::now();
      (void)direct.length_distribution(in);
      const double th = since(t);
      if (gap_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(gap_ms));
      t = Clock::now();
      const std::uint64_t id = worker.submit(gr);
      std::optional<t2m::app::GenerationOutcome> o;
      while (!(o = worker.poll())) std::this_thread::sleep_for(std::chrono::milliseconds(2));
      const double tc = since(t);
      if (o->id != id || !o->ok) {
        std::fprintf(stderr, "worker_latency: error: the worker's request failed: %s\n", o->error.c_str());
        return 1;
      }
      if (r == 0) continue;
      a.push_back(ta), enc.push_back(te), hist.push_back(th), c.push_back(tc), cw.push_back(o->seconds);
    }
    std::printf("%d samples, %s, %d threads, %d rounds (medians):\n", samples,
                length > 0 ? (std::to_string(length) + " frames").c_str() : "lengths drawn", threads, runs);
    std::printf("  Sampler::sample (t2m sample's timed section) %8.1f ms\n", 1e3 * median(a));
    std::printf("  encode                                      %8.1f ms\n", 1e3 * median(enc));
    std::printf("  length histogram                            %8.1f ms\n", 1e3 * median(hist));
    std::printf("  worker round trip                           %8.1f ms  (%.2fx)\n", 1e3 * median(c),
                median(c) / std::max(median(a), 1e-9));
    std::printf("  worker's own seconds                        %8.1f ms\n", 1e3 * median(cw));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "worker_latency: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
