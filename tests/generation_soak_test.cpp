// Issue 14's soak on the fixture bundle (seeded official networks at small sizes, so 1,000
// generations take seconds): app/generation_soak.h drives the viewer's worker as the viewer does,
// with varied texts, sample counts 1..8, drawn, shortest, longest and unrounded lengths, requests
// cancelled inside the networks and superseded by newer ones. The heap in use and resident memory
// after the first 50 generations must grow by less than 5 % to the end (under ASan only the heap:
// its quarantine of freed blocks fills RSS as the run goes), and no thread or open file may be
// left behind once the worker is destroyed. bench/worker_soak runs the same on the bundled model.
#include "app/generation_soak.h"

#include <fcntl.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <thread>
#include <vector>

#include "bundle_fixture.h"

namespace t2m {
namespace {

namespace fs = std::filesystem;

// ---- invalid input ----------------------------------------------------------------------------------

TEST(GenerationSoak, MissingBundleIsAProblemNotACrash) {
  test::TempDir tmp;
  app::SoakOptions o;
  o.bundle_dir = tmp.path / "no_such_bundle";
  o.generations = 10;
  const app::SoakReport r = app::run_soak(o);
  ASSERT_EQ(r.problems.size(), 1u);
  EXPECT_NE(r.problems[0].find("no_such_bundle"), std::string::npos) << r.problems[0];
  EXPECT_EQ(r.generations, 0);
  EXPECT_FALSE(r.within_limits());
}

// ---- the probes see what they must bound ---------------------------------------------------------------

TEST(ProcessUsage, CountsThreadsFilesAndMemory) {
  const app::ProcessUsage a = app::process_usage();
  EXPECT_GT(a.rss_kb, 0);
#if defined(__GLIBC__)
  EXPECT_GT(a.heap_bytes, 0);
#endif
  EXPECT_GE(a.threads, 1);
  EXPECT_GE(a.fds, 3);  // stdin, stdout, stderr
  const int fd = ::open("/proc/self/status", O_RDONLY);
  ASSERT_GE(fd, 0);
  std::atomic<bool> go{false};
  std::thread t([&] {
    while (!go) std::this_thread::yield();
  });
  const app::ProcessUsage b = app::process_usage();
  EXPECT_EQ(b.fds, a.fds + 1);
  EXPECT_EQ(b.threads, a.threads + 1);
  go = true;
  t.join();
  ::close(fd);
  const app::ProcessUsage c = app::process_usage();
  EXPECT_EQ(c.fds, a.fds);
  EXPECT_EQ(c.threads, a.threads);
}

TEST(ProcessUsage, HeapCountsWhatIsAllocatedAndFreed) {
#if !defined(__GLIBC__)
  GTEST_SKIP() << "the heap count needs glibc's mallinfo2 or ASan";
#endif
  const long long a = app::process_usage().heap_bytes;
  constexpr std::size_t kBytes = 64u << 20;  // above malloc's mmap threshold and far above noise
  static std::vector<char> held;  // static: the allocation escapes, so it cannot be elided
  held.assign(kBytes, 1);
  const long long b = app::process_usage().heap_bytes;
  EXPECT_GE(b - a, static_cast<long long>(kBytes)) << a << " -> " << b;
  std::vector<char>().swap(held);
  const long long c = app::process_usage().heap_bytes;
  EXPECT_LT(c - a, static_cast<long long>(kBytes / 16)) << a << " -> " << c;
}

TEST(SoakReport, LimitsAreTheIssues) {
  app::SoakReport r;
  r.before = {100000, 1000, 4, 10};
  r.after_warmup = {200000, 2000, 6, 12};
  r.end = {209000, 2090, 6, 12};  // +4.5 % each
  r.after = {208000, 1500, 4, 10};
  EXPECT_TRUE(r.within_limits());
  EXPECT_NEAR(r.rss_growth(), 0.045, 1e-9);
  EXPECT_NEAR(r.heap_growth(), 0.045, 1e-9);
  r.end.rss_kb = 210000;  // +5 %: over
  EXPECT_FALSE(r.within_limits());
  r.rss_bounded = false;  // ASan: RSS is reported, not bounded
  EXPECT_TRUE(r.within_limits());
  r.end.heap_bytes = 2100;  // but the heap is, always
  EXPECT_FALSE(r.within_limits());
  r.rss_bounded = true;
  r.end.heap_bytes = 2090;
  r.end.rss_kb = 209000;
  r.after.threads = 5;  // a thread left behind
  EXPECT_FALSE(r.within_limits());
  r.after.threads = 4;
  r.after.fds = 11;  // a descriptor left open
  EXPECT_FALSE(r.within_limits());
  r.after.fds = 10;
  r.problems.push_back("a cancelled result arrived");
  EXPECT_FALSE(r.within_limits());
}

// ---- the soak ---------------------------------------------------------------------------------------

TEST(GenerationSoak, ThousandGenerationsLeakNothing) {
  T2M_REQUIRE_FIXTURE_BUNDLE();
  if (!fs::exists("/usr/share/wordnet")) GTEST_SKIP() << "WordNet (wordnet-base) is not installed";
  test::TempDir tmp;
  {
    auto fb = test::make_fixture_contents();
    bundle::write_bundle(tmp.path / "b", fb->contents);
  }  // the fixture's weights file closed again
  app::SoakOptions o;
  o.bundle_dir = tmp.path / "b";
  o.generations = 1000;
  o.threads = 2;  // the viewer's default on the project's 2 cores: the pool's worker takes part
  const app::SoakReport r = app::run_soak(o);
  std::printf("[ measured ] %s\n", r.summary().c_str());
  EXPECT_TRUE(r.problems.empty()) << r.summary();
  EXPECT_EQ(r.generations, 1000);
  // The plan reached every path: results, cancels inside the networks, supersedes, bad requests.
  EXPECT_GT(r.completed, 800);
  EXPECT_GT(r.cancelled, 5);
  EXPECT_GT(r.superseded, 5);
  EXPECT_GT(r.rejected, 5);
  EXPECT_LT(r.heap_growth(), 0.05) << r.summary();
  EXPECT_EQ(r.rss_bounded, !app::rss_includes_sanitizer_quarantine());
  if (r.rss_bounded) {
    EXPECT_LT(r.rss_growth(), 0.05) << r.summary();
  }
  EXPECT_LE(r.after.threads, r.before.threads) << r.summary();
  EXPECT_LE(r.after.fds, r.before.fds) << r.summary();
  RecordProperty("rss_growth_pct", std::to_string(100.0 * r.rss_growth()));
  RecordProperty("heap_growth_pct", std::to_string(100.0 * r.heap_growth()));
  RecordProperty("seconds", std::to_string(r.seconds));
}

}  // namespace
}  // namespace t2m
