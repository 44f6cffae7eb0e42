// Issue 14's soak on a real bundle (the test, tests/generation_soak_test, runs it on the small
// fixture): generations in one process through the viewer's worker, varied texts, 1..8 samples,
// drawn, shortest, longest and other lengths, some cancelled inside the networks or superseded
// (app/generation_soak.h). Prints the resident memory after the warm-up and at the end, the
// threads and open files before the worker and after it, and exits 1 when a limit is broken
// (heap or RSS growth >= 5 %, a thread or a file left behind, a broken promise).
//
//   worker_soak [--bundle DIR (assets/default)] [--generations 1000] [--warmup 50] [--threads 0]
//               [--seed 1] [--every 50]
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "app/generation_soak.h"

int main(int argc, char** argv) {
  t2m::app::SoakOptions o;
  o.bundle_dir = std::string(T2M_SOURCE_DIR) + "/assets/default";
  int every = 50;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--bundle" && has_value) o.bundle_dir = argv[++i];
    else if (a == "--generations" && has_value) o.generations = std::atoi(argv[++i]);
    else if (a == "--warmup" && has_value) o.warmup = std::atoi(argv[++i]);
    else if (a == "--threads" && has_value) o.threads = std::atoi(argv[++i]);
    else if (a == "--seed" && has_value) o.seed = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--every" && has_value) every = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr, "worker_soak: error: %s: unknown option or missing value\n", a.c_str());
      return 2;
    }
  }
  if (o.generations <= o.warmup) {
    std::fprintf(stderr, "worker_soak: error: --generations: must exceed --warmup (%d)\n", o.warmup);
    return 2;
  }
  o.progress = [every](int done, const t2m::app::ProcessUsage& u) {
    if (every > 0 && done % every == 0)
      std::printf("%5d generations: heap %.1f MB, RSS %.1f MB, %d threads, %d open files\n", done,
                  u.heap_bytes / 1048576.0, u.rss_kb / 1024.0, u.threads, u.fds);
    std::fflush(stdout);
  };
  const t2m::app::SoakReport r = t2m::app::run_soak(o);
  std::printf("%s\n", r.summary().c_str());
  const bool ok = r.within_limits();
  std::printf("%s\n", ok ? "within the limits" : "LIMIT BROKEN");
  return ok ? 0 : 1;
}
