#include "app/generation_soak.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#if defined(__linux__)
#include <dirent.h>
#endif
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#if defined(__SANITIZE_ADDRESS__)
#define T2M_SOAK_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define T2M_SOAK_ASAN 1
#endif
#endif
#if defined(T2M_SOAK_ASAN)
// Declared here: GCC ships no sanitizer/allocator_interface.h, the runtime exports it all the same.
extern "C" std::size_t __sanitizer_get_current_allocated_bytes();
#endif

#include "app/generation_worker.h"

namespace t2m::app {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Entries of a /proc directory, without "." and ".." and without the descriptor reading it.
int count_entries(const char* dir) {
#if defined(__linux__)
  DIR* d = ::opendir(dir);
  if (!d) return 0;
  const std::string own = std::to_string(::dirfd(d));
  int n = 0;
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (name == "." || name == "..") continue;
    if (std::string(dir) == "/proc/self/fd" && name == own) continue;
    ++n;
  }
  ::closedir(d);
  return n;
#else
  (void)dir;
  return 0;
#endif
}

// The UI polls once a frame; a short sleep keeps the driver from taking a core the worker needs.
constexpr auto kPollInterval = std::chrono::milliseconds(2);
constexpr int kUnit = 4;  // frames per snippet code (the t2m bundles)
constexpr int kMaxSamples = 8;  // a request's samples: 1 .. 8
constexpr int kProbesFirst = 3;  // the run opens with this many probes (run_soak)
constexpr int kProbesRead = 5;   // RSS: the median of this many probe readings, early and late

const char* kNoKnownWord = "qwxz vbnmk ptkfh";

}  // namespace

ProcessUsage process_usage() {
  ProcessUsage u;
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmRSS:", 0) == 0) u.rss_kb = std::atol(line.c_str() + 6);
  u.threads = count_entries("/proc/self/task");
  u.fds = count_entries("/proc/self/fd");
#if defined(T2M_SOAK_ASAN)
  u.heap_bytes = static_cast<long long>(__sanitizer_get_current_allocated_bytes());
#elif defined(__GLIBC__) && (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 33))
  // Every arena: in-use chunks plus the blocks malloc mapped on its own (large tensors).
  const struct mallinfo2 mi = ::mallinfo2();
  u.heap_bytes = static_cast<long long>(mi.uordblks + mi.hblkhd);
#endif
  return u;
}

bool rss_includes_sanitizer_quarantine() {
#if defined(T2M_SOAK_ASAN)
  return true;
#else
  return false;
#endif
}

std::vector<std::string> soak_texts() {
  return {
      "a person walks forward and turns left",
      "a man kicks with his left leg",
      "a person jumps up and down",
      "the man runs forward then sits down",
      "a person waves the right hand slowly",
      "a man throws a ball with his right arm",
      "a person stands up and walks in a circle",
      "someone turns around and walks back",
      // Words outside the vocabulary (read as 'unk'), and words no caption used.
      "a person moonwalks backwards gracefully",
      "the zorblax flibbers his left leg twice",
      "a man pirouettes on the spot while juggling",
      // More than 20 tokens: the rest is cut.
      "a person walks forward then turns left then walks back then sits down then stands up then "
      "waves the right hand then kicks with the left leg and jumps",
      // Case, punctuation, a dash, digits.
      "A PERSON WALKS, FORWARD!!! then turns around.",
      "a man walks forward \xe2\x80\x94 then stops 3 times",
  };
}

double SoakReport::rss_growth() const {
  if (after_warmup.rss_kb <= 0) return 0.0;
  return static_cast<double>(end.rss_kb - after_warmup.rss_kb) / static_cast<double>(after_warmup.rss_kb);
}

double SoakReport::heap_growth() const {
  if (after_warmup.heap_bytes <= 0) return 0.0;
  return static_cast<double>(end.heap_bytes - after_warmup.heap_bytes) / static_cast<double>(after_warmup.heap_bytes);
}

bool SoakReport::within_limits(double max_growth) const {
  return problems.empty() && heap_growth() < max_growth && (!rss_bounded || rss_growth() < max_growth) &&
         after.threads <= before.threads && after.fds <= before.fds;
}

std::string SoakReport::summary() const {
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "%d generations in %.1f s (%d results, %ld motions; %d cancelled inside the networks, %d superseded, "
                "%d bad requests rejected); heap in use %.1f MB after the warm-up, %.1f MB at the end (%+.2f %%); "
                "RSS %.1f MB after the warm-up, %.1f MB at the end (%+.2f %%%s), peak %.1f MB; "
                "threads %d before the worker, %d after it; open files %d before, %d after; %zu problems",
                generations, seconds, completed, samples, cancelled, superseded, rejected,
                after_warmup.heap_bytes / 1048576.0, end.heap_bytes / 1048576.0, 100.0 * heap_growth(),
                after_warmup.rss_kb / 1024.0, end.rss_kb / 1024.0, 100.0 * rss_growth(),
                rss_bounded ? "" : ", not bounded: ASan's quarantine", peak_rss_kb / 1024.0, before.threads,
                after.threads, before.fds, after.fds, problems.size());
  std::string s = buf;
  for (std::size_t i = 0; i < problems.size() && i < 5; ++i) s += "\n  " + problems[i];
  return s;
}

SoakReport run_soak(const SoakOptions& options) {
  SoakReport rep;
  rep.rss_bounded = !rss_includes_sanitizer_quarantine();
  const std::vector<std::string> texts = options.texts.empty() ? soak_texts() : options.texts;
  std::mt19937_64 rng(options.seed);
  auto one_in = [&](int n) { return n > 0 && std::uniform_int_distribution<int>(0, n - 1)(rng) == 0; };
  auto uniform = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };

  rep.before = process_usage();
  {
    GenerationWorkerOptions wo;
    wo.bundle_dir = options.bundle_dir;
    wo.sampler.threads = options.threads;
    GenerationWorker worker(wo);
    if (!worker.wait_idle(options.request_timeout_seconds) || worker.status().phase != GenerationPhase::Idle) {
      rep.problems.push_back("the bundle did not load: " + worker.status().message);
      rep.end = rep.after_warmup = process_usage();
      return rep;
    }
    std::set<std::uint64_t> never;  // cancelled: their results must not arrive
    std::optional<GenerationOutcome> current;  // what the viewer shows
    const auto t0 = Clock::now();

    auto problem = [&](const std::string& p) { rep.problems.push_back(p); };
    auto check = [&](const GenerationOutcome& o, bool bad) {
      if (never.count(o.id)) {
        problem("request " + std::to_string(o.id) + ": its result arrived after it was cancelled");
        return;
      }
      if (bad) {
        if (o.ok) problem("request " + std::to_string(o.id) + " (no known word) succeeded");
        else ++rep.rejected;
        return;
      }
      if (!o.ok) {
        problem("request " + std::to_string(o.id) + " ('" + o.request.text + "') failed: " + o.error);
        return;
      }
      ++rep.completed;
      rep.samples += static_cast<long>(o.result.samples.size());
      if (static_cast<int>(o.result.samples.size()) != o.request.num_samples)
        problem("request " + std::to_string(o.id) + ": " + std::to_string(o.result.samples.size()) + " samples, not " +
                std::to_string(o.request.num_samples));
      for (const auto& s : o.result.samples) {
        const bool length_ok =
            o.request.length_frames
                ? (s.frames % kUnit == 0 && std::abs(s.frames - *o.request.length_frames) <= kUnit / 2 && !s.length_sampled)
                : (s.length_sampled && s.frames >= kUnit && s.frames <= 196);
        if (!length_ok || s.joints.num_frames != s.frames) {
          problem("request " + std::to_string(o.id) + ": sample " + std::to_string(s.index) + " has " +
                  std::to_string(s.frames) + " frames");
          break;
        }
      }
      current = o;  // the viewer keeps the newest result on screen
    };
    // Takes outcomes (as the UI does each frame) until `id`'s arrives or it is known never to.
    auto wait_for = [&](std::uint64_t id, bool bad) {
      const auto start = Clock::now();
      for (;;) {
        worker.poll_estimate();  // the histogram of the typed text
        while (std::optional<GenerationOutcome> o = worker.poll()) {
          const bool mine = o->id == id;
          check(*o, mine && bad);
          if (mine) return;
        }
        if (never.count(id)) return;
        if (seconds_since(start) > options.request_timeout_seconds) {
          problem("request " + std::to_string(id) + ": no result within " +
                  std::to_string(options.request_timeout_seconds) + " s");
          return;
        }
        std::this_thread::sleep_for(kPollInterval);
      }
    };
    // Waits until `id` is inside the networks (or done); false when it finished first.
    auto wait_running = [&](std::uint64_t id) {
      const auto start = Clock::now();
      while (seconds_since(start) < options.request_timeout_seconds) {
        const GenerationStatus s = worker.status();
        if (s.running_id == id) return true;
        if (s.running_id > id || (s.running_id == 0 && s.queued == 0)) return false;
        std::this_thread::yield();
      }
      return false;
    };
    // The probe: the most any request asks for (8 samples of 196 frames of the longest text), one
    // seed. The run opens with it, so that every buffer the threads keep from call to call is at
    // its high-water mark before the baseline, and every warmup-th generation is it, so that the
    // memory is read holding the same result each time. RSS is the median of kProbesRead probe
    // readings from the warm-up's last on and of the last kProbesRead: on the fixture one reading
    // after a random request moved by 5-10 % of the process's 28 MB, and one after the probe still
    // by up to 2.7 MB, with the heap in use unchanged (freed pages resident or not).
    const std::string& longest = *std::max_element(
        texts.begin(), texts.end(), [](const std::string& a, const std::string& b) { return a.size() < b.size(); });
    const int every = std::max(options.warmup, 1);
    auto is_probe = [&](int i) { return i < kProbesFirst || (i + 1) % every == 0 || i + 1 == options.generations; };
    std::vector<long> probe_rss;  // after each probe from the warm-up's last on
    auto probe = [&]() {
      GenerationRequest r;
      r.text = longest;
      r.num_samples = kMaxSamples;
      r.seed = options.seed;
      r.length_frames = 196;
      return r;
    };
    auto make_request = [&](bool bad) {
      GenerationRequest r;
      r.text = bad ? kNoKnownWord : texts[static_cast<std::size_t>(uniform(0, static_cast<int>(texts.size()) - 1))];
      r.num_samples = uniform(1, kMaxSamples);
      r.seed = rng() >> 1;
      const int pick = uniform(0, 8);
      if (pick <= 2) {
        r.length_frames.reset();  // drawn from the estimator
      } else if (pick == 3) {
        r.length_frames = 4;  // the shortest: one code
      } else if (pick == 4) {
        r.length_frames = 196;  // the longest
      } else {
        r.length_frames = uniform(4, 196);  // often not a multiple of 4: rounded
      }
      return r;
    };

    for (int i = 0; i < options.generations; ++i) {
      const bool bad = one_in(options.bad_every) && !is_probe(i);
      const GenerationRequest r = is_probe(i) ? probe() : make_request(bad);
      if (one_in(2)) worker.estimate(r.text);  // typed before Generate
      const std::uint64_t id = worker.submit(r);
      const int kind = bad || is_probe(i) ? 0 : uniform(0, 2 * std::max(options.cancel_every, 1) - 1);
      if (kind == 1 || kind == 2) {
        // Inside the networks: the Cancel button (1), or Generate again (2: the viewer cancels, and
        // the next iteration submits at once). cancel() says whether the result was still to come.
        if (wait_running(id)) {
          if (kind == 1 && uniform(0, 1)) std::this_thread::sleep_for(std::chrono::microseconds(uniform(0, 2000)));
          if (worker.cancel() > 0) {
            never.insert(id);
            ++(kind == 1 ? rep.cancelled : rep.superseded);
          }
        }
      }
      if (!never.count(id)) wait_for(id, bad);
      ++rep.generations;
      const ProcessUsage u = process_usage();
      rep.peak_rss_kb = std::max(rep.peak_rss_kb, u.rss_kb);
      if (rep.generations == options.warmup) rep.after_warmup = u;
      if (rep.generations >= options.warmup && is_probe(i)) probe_rss.push_back(u.rss_kb);
      if (options.progress) options.progress(rep.generations, u);
      if (rep.problems.size() > 20) break;  // something is badly wrong; report what there is
    }
    if (!worker.wait_idle(options.request_timeout_seconds)) problem("the worker did not become idle at the end");
    while (std::optional<GenerationOutcome> o = worker.poll()) check(*o, false);
    rep.seconds = seconds_since(t0);
    rep.end = process_usage();  // holding the last probe's result, as the baseline holds the warm-up's
    current.reset();
    if (probe_rss.size() >= 2 * static_cast<std::size_t>(kProbesRead)) {
      auto median = [](std::vector<long> v) {
        std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
        return v[v.size() / 2];
      };
      rep.after_warmup.rss_kb = median({probe_rss.begin(), probe_rss.begin() + kProbesRead});
      rep.end.rss_kb = median({probe_rss.end() - kProbesRead, probe_rss.end()});
    }
    if (rep.after_warmup.rss_kb == 0 && rep.after_warmup.heap_bytes == 0) rep.after_warmup = rep.end;
  }
  rep.after = process_usage();
  return rep;
}

}  // namespace t2m::app
