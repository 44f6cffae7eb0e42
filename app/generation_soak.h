// The soak run of issue 14: many generations in one process through the viewer's worker
// (app/generation_worker.h), driven as the viewer drives it (submit, poll each "frame", hold the
// current result, cancel and supersede), with varied texts (unknown words, a text too long for 20
// tokens, one without any known word), sample counts (1..8) and lengths (drawn, the minimum, the
// maximum, others, some not a multiple of the unit; the largest request, the probe, opens the run,
// and every `warmup`-th generation is the probe too, so the memory is read holding the same result).
// It measures what the issue bounds:
//   - the heap in use (bytes allocated and not freed: glibc's mallinfo2, or ASan's own count in a
//     sanitizer build) after the first `warmup` generations and after the last, and resident memory
//     (VmRSS of /proc/self/status: the median of 5 probe readings from the warm-up's last on, and of
//     the last 5): each must grow by less than 5 % between them. Under ASan, RSS
//     holds the quarantine of freed blocks (up to 256 MB, filling as the run goes) and the shadow,
//     so there only the heap is bounded (LeakSanitizer checks the rest at exit);
//   - threads (/proc/self/task) and open file descriptors (/proc/self/fd) before the worker starts
//     and after it is destroyed: none may be left behind.
// tests/generation_soak_test runs it on the small fixture bundle (1,000 generations in seconds);
// bench/worker_soak on a real bundle (assets/default). Both assert the limits.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace t2m::app {

// What the process holds now (Linux /proc/self; zeros elsewhere).
struct ProcessUsage {
  long rss_kb = 0;   // VmRSS
  long long heap_bytes = 0;  // allocated and not yet freed (0 where the allocator cannot say)
  int threads = 0;   // entries of /proc/self/task
  int fds = 0;       // entries of /proc/self/fd (the directory's own descriptor not counted)
};
ProcessUsage process_usage();

// True in an AddressSanitizer build, where RSS is no measure of leaks (see above).
bool rss_includes_sanitizer_quarantine();

struct SoakOptions {
  std::filesystem::path bundle_dir;
  int generations = 1000;  // requests submitted, cancelled ones included
  int warmup = 50;         // the memory baseline is taken after this many
  int threads = 0;         // the worker's sampler threads (0: all cores, as the viewer)
  // About one request in this many is cancelled while inside the networks: half through the Cancel
  // button's path (GenerationWorker::cancel), half superseded as the viewer's Generate does while
  // one runs (cancel, then submit the new one at once).
  int cancel_every = 10;
  int bad_every = 40;  // about one request in this many has no word the model knows (an error outcome)
  std::uint64_t seed = 1;
  std::vector<std::string> texts;  // empty: soak_texts()
  double request_timeout_seconds = 600.0;
  // Called after each generation (1-based count) with the usage then; for progress output.
  std::function<void(int done, const ProcessUsage& usage)> progress;
};

// The varied descriptions: known words, unknown words, more than 20 tokens, odd punctuation and case.
std::vector<std::string> soak_texts();

struct SoakReport {
  ProcessUsage before;        // before the worker is constructed
  ProcessUsage after_warmup;  // after generation `warmup` (rss_kb: the early probes' median)
  ProcessUsage end;           // after the last generation, the worker still alive (rss_kb: the last probes')
  ProcessUsage after;         // after the worker is destroyed
  long peak_rss_kb = 0;       // highest VmRSS seen after a generation
  int generations = 0;        // submitted
  int completed = 0;          // results taken
  int cancelled = 0;          // cancelled inside the networks
  int superseded = 0;         // cancelled by a newer request
  int rejected = 0;           // bad requests that came back as messages, as they should
  long samples = 0;           // motions received
  double seconds = 0.0;       // wall time of the generations
  // Anything that broke a promise: a result of a cancelled request, a wrong sample count or length,
  // a good request failing, a bad one succeeding, a timeout. Empty when all went as promised.
  std::vector<std::string> problems;

  bool rss_bounded = true;    // false under ASan (rss_includes_sanitizer_quarantine)

  // (end - after_warmup) / after_warmup, in RSS and in heap bytes.
  double rss_growth() const;
  double heap_growth() const;
  // The limits: growth < 5 % (heap, and RSS where it is bounded), no thread and no
  // descriptor more after than before, no problem.
  bool within_limits(double max_growth = 0.05) const;
  std::string summary() const;  // one paragraph, for logs and benchmarks
};

SoakReport run_soak(const SoakOptions& options);

}  // namespace t2m::app
