// model/runtime/thread_pool.h: invalid sizes first, then every chunk run exactly once on a worker in
// range, whatever the thread count and the chunk count; the caller at the front of a stage, the
// workers at the back; exceptions come back to the caller; nested and concurrent runs go inline;
// workers take part; resizing. This test links the runtime alone:
// it is also the proof that model/runtime builds and links without libtorch.
#include "model/runtime/thread_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <stdexcept>
#include <thread>
#include <vector>

#include "expect_error.h"
#include "model/runtime/system_info.h"

namespace {

using t2m::runtime::ThreadPool;

TEST(ThreadPool, RefusesFewerThanOneThread) {
  t2m::test::expect_error_with([] { ThreadPool p(0); }, {"threads", "at least one"});
  t2m::test::expect_error_with([] { ThreadPool p(-3); }, {"threads"});
  ThreadPool p(2);
  t2m::test::expect_error_with([&] { p.resize(0); }, {"threads"});
  EXPECT_EQ(p.threads(), 2);
}

TEST(ThreadPool, RunsEveryChunkOnceOnAWorkerInRange) {
  for (int threads : {1, 2, 3, 5})
    for (std::int64_t chunks : {0, 1, 2, 3, 7, 64, 1000}) {
      ThreadPool p(threads);
      p.set_adaptive(false);
      for (int repeat = 0; repeat < 20; ++repeat) {
        std::vector<std::atomic<int>> count(static_cast<std::size_t>(chunks));
        std::atomic<bool> bad_worker{false};
        p.run(chunks, [&](std::int64_t c, int worker) {
          if (worker < 0 || worker >= threads) bad_worker = true;
          count[static_cast<std::size_t>(c)].fetch_add(1);
        });
        for (std::int64_t c = 0; c < chunks; ++c)
          ASSERT_EQ(count[static_cast<std::size_t>(c)].load(), 1) << threads << " threads, chunk " << c << "/" << chunks;
        EXPECT_FALSE(bad_worker);
      }
    }
}

// Chunks long enough that a worker wakes and takes some: the caller is not alone.
TEST(ThreadPool, WorkersTakePart) {
  ThreadPool p(2);
  p.set_adaptive(false);
  std::atomic<int> on_worker{0};
  for (int repeat = 0; repeat < 20 && on_worker == 0; ++repeat)
    p.run(16, [&](std::int64_t, int worker) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      if (worker == 1) ++on_worker;
    });
  EXPECT_GT(on_worker.load(), 0);
  EXPECT_GT(p.stats().stages, 0u);
}

// The caller claims from the front and the workers from the back, so each keeps to its end of
// every stage: the caller's chunks are a prefix, the workers' the rest, in any stage.
TEST(ThreadPool, TheCallerTakesTheFrontAndTheWorkersTheBack) {
  for (int threads : {2, 3}) {
    ThreadPool p(threads);
    p.set_adaptive(false);
    bool shared = false;
    for (int repeat = 0; repeat < 20; ++repeat) {
      constexpr std::int64_t kChunks = 24;
      std::vector<int> by(kChunks, -1);
      p.run(kChunks, [&](std::int64_t c, int worker) {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
        by[static_cast<std::size_t>(c)] = worker;
      });
      std::int64_t front = 0;
      while (front < kChunks && by[static_cast<std::size_t>(front)] == 0) ++front;
      for (std::int64_t c = front; c < kChunks; ++c)
        ASSERT_GT(by[static_cast<std::size_t>(c)], 0) << threads << " threads: chunk " << c << " after the caller's "
                                                     << front << " first";
      shared = shared || front < kChunks;
    }
    EXPECT_TRUE(shared) << "no worker took a chunk in 20 stages";
  }
}

// Past 65,535 chunks a stage is claimed from the front only: still every chunk once.
TEST(ThreadPool, AStageOfMoreChunksThanBothEndsCountRunsEachOnce) {
  ThreadPool p(2);
  p.set_adaptive(false);
  for (std::int64_t chunks : {65535, 65536, 70001}) {
    std::vector<std::atomic<int>> count(static_cast<std::size_t>(chunks));
    p.run(chunks, [&](std::int64_t c, int) { count[static_cast<std::size_t>(c)].fetch_add(1); });
    for (std::int64_t c = 0; c < chunks; ++c)
      ASSERT_EQ(count[static_cast<std::size_t>(c)].load(), 1) << "chunk " << c << "/" << chunks;
  }
}

TEST(ThreadPool, TheFirstExceptionReachesTheCallerAndTheOtherChunksStillRun) {
  for (int threads : {1, 2}) {
    ThreadPool p(threads);
    std::atomic<int> ran{0};
    EXPECT_THROW(p.run(50,
                       [&](std::int64_t c, int) {
                         ++ran;
                         if (c == 7) throw std::runtime_error("chunk 7");
                       }),
                 std::runtime_error);
    EXPECT_EQ(ran.load(), 50);
    // The pool is usable afterwards, and the error does not come back.
    std::atomic<int> again{0};
    p.run(10, [&](std::int64_t, int) { ++again; });
    EXPECT_EQ(again.load(), 10);
  }
}

TEST(ThreadPool, NestedRunsGoInlineOnTheThreadThatAsks) {
  ThreadPool p(2);
  p.set_adaptive(false);
  std::vector<std::atomic<int>> count(64);
  p.run(8, [&](std::int64_t outer, int worker) {
    std::thread::id self = std::this_thread::get_id();
    p.run(8, [&](std::int64_t inner, int inner_worker) {
      EXPECT_EQ(std::this_thread::get_id(), self);
      EXPECT_EQ(inner_worker, 0);
      count[static_cast<std::size_t>(outer * 8 + inner)].fetch_add(1);
    });
    (void)worker;
  });
  for (auto& c : count) EXPECT_EQ(c.load(), 1);
}

TEST(ThreadPool, ConcurrentCallersEachGetAllTheirChunks) {
  ThreadPool p(2);
  p.set_adaptive(false);
  std::atomic<long> total{0};
  std::vector<std::thread> callers;
  for (int t = 0; t < 3; ++t)
    callers.emplace_back([&] {
      for (int r = 0; r < 200; ++r) p.run(13, [&](std::int64_t c, int) { total += c + 1; });
    });
  for (auto& t : callers) t.join();
  EXPECT_EQ(total.load(), 3L * 200 * (13 * 14 / 2));
}

TEST(ThreadPool, ResizeKeepsWorking) {
  ThreadPool p(1);
  for (int threads : {3, 1, 2, 2}) {
    p.resize(threads);
    EXPECT_EQ(p.threads(), threads);
    std::atomic<int> n{0};
    p.run(100, [&](std::int64_t, int worker) {
      EXPECT_LT(worker, threads);
      ++n;
    });
    EXPECT_EQ(n.load(), 100);
  }
}

int process_threads() {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator("/proc/self/task")) n += e.is_directory() ? 1 : 0;
  return n;
}

// park() joins the workers (no thread of the pool is left); the next shared stage starts them again
// and they take part as before.
TEST(ThreadPool, ParkedPoolHoldsNoThreadAndWakesAtTheNextStage) {
  if (!std::filesystem::exists("/proc/self/task")) GTEST_SKIP() << "no /proc/self/task";
  // A thread started and joined first: ThreadSanitizer starts its own background thread with the
  // process's first one, which the count would otherwise take for a worker.
  std::thread([] {}).join();
  const int base = process_threads();
  ThreadPool p(3);
  p.set_adaptive(false);
  EXPECT_EQ(process_threads(), base + 2);
  p.park();
  EXPECT_TRUE(p.parked());
  EXPECT_EQ(p.threads(), 3);  // the size is kept
  EXPECT_EQ(process_threads(), base);
  p.park();  // twice: nothing more to stop
  p.run(1, [](std::int64_t, int) {});  // a single chunk runs on the caller: still parked
  EXPECT_TRUE(p.parked());
  std::atomic<int> on_worker{0}, n{0};
  for (int repeat = 0; repeat < 20 && on_worker == 0; ++repeat)
    p.run(16, [&](std::int64_t, int worker) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      on_worker += worker != 0;
      ++n;
    });
  EXPECT_FALSE(p.parked());
  EXPECT_GT(on_worker.load(), 0);
  EXPECT_EQ(n.load() % 16, 0);
  EXPECT_EQ(process_threads(), base + 2);
  p.park();
  p.resize(2);  // a resize starts the new size's workers at once
  EXPECT_FALSE(p.parked());
  EXPECT_EQ(process_threads(), base + 1);
}

// The stage that starts the workers (the first after construction, a park or a resize) is shared
// as well: a worker whose thread begins after the stage was published still takes part. (It did
// not: the first stage of a parked pool ran on the caller alone, 2 chunks of 20 ms in 40 ms.)
TEST(ThreadPool, TheStageThatStartsTheWorkersIsShared) {
  auto first_stage_shared = [](ThreadPool& p) {
    // Chunk 0 (the caller's) waits, up to 10 s, until chunk 1 has begun on a worker.
    std::atomic<int> second_worker{-1};
    p.run(2, [&](std::int64_t c, int worker) {
      if (c == 1) {
        second_worker = worker;
        return;
      }
      const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      while (second_worker.load() < 0 && std::chrono::steady_clock::now() < until)
        std::this_thread::sleep_for(std::chrono::microseconds(100));
    });
    return second_worker.load() > 0;
  };
  ThreadPool p(2);
  p.set_adaptive(false);
  EXPECT_TRUE(first_stage_shared(p)) << "after construction";
  p.park();
  EXPECT_TRUE(first_stage_shared(p)) << "after park()";
  p.resize(3);
  EXPECT_TRUE(first_stage_shared(p)) << "after resize()";
}

// A stage whose claimed chunk keeps the caller waiting long (here: a chunk that sleeps 5 ms on the
// worker) counts as a stall and puts the pool into solo mode: the next stages run on the caller.
TEST(ThreadPool, AStallSendsTheNextStagesSolo) {
  ThreadPool p(2);
  bool stalled = false;
  for (int repeat = 0; repeat < 50 && !stalled; ++repeat) {
    std::atomic<bool> worker_in{false};
    p.run(2, [&](std::int64_t, int worker) {
      if (worker == 1) {
        worker_in = true;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      } else {  // the caller's chunk waits (up to 100 ms) for the worker to claim the other
        const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(100);
        while (!worker_in && std::chrono::steady_clock::now() < until) std::this_thread::yield();
      }
    });
    stalled = p.stats().stalls > 0;
  }
  ASSERT_TRUE(stalled) << "the worker never took a chunk";
  const auto before = p.stats();
  std::atomic<int> on_worker{0};
  for (int r = 0; r < 10; ++r)
    p.run(8, [&](std::int64_t, int worker) { on_worker += worker != 0; });
  EXPECT_EQ(on_worker.load(), 0);
  EXPECT_EQ(p.stats().solo - before.solo, 10u);
}

// run_tasks: the same wait, stage after stage, is not overload: no stall, and the stages after it
// are still shared. (Loading's two tasks of unequal length had sent the next 512 stages of the
// generation solo.)
TEST(ThreadPool, TasksOfUnequalLengthAreNotOverload) {
  ThreadPool p(2);
  int on_worker_tasks = 0;
  for (int repeat = 0; repeat < 10; ++repeat) {
    std::atomic<bool> worker_in{false};
    std::atomic<int> worker_ran{0};
    p.run_tasks(2, [&](std::int64_t, int worker) {
      if (worker == 1) {
        worker_in = true;
        ++worker_ran;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      } else {
        const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(100);
        while (!worker_in && std::chrono::steady_clock::now() < until) std::this_thread::yield();
      }
    });
    on_worker_tasks += worker_ran.load();
  }
  ASSERT_GT(on_worker_tasks, 1) << "the worker never took a task";
  EXPECT_EQ(p.stats().stalls, 0u);
  const auto before = p.stats();
  std::atomic<int> on_worker{0};
  for (int r = 0; r < 20 && on_worker == 0; ++r)
    p.run(16, [&](std::int64_t, int worker) {
      std::this_thread::sleep_for(std::chrono::microseconds(300));
      on_worker += worker != 0;
    });
  EXPECT_GT(on_worker.load(), 0);
  EXPECT_EQ(p.stats().solo, before.solo);
}

TEST(RuntimeThreads, TheProcessPoolFollowsSetThreads) {
  t2m::runtime::set_threads(1);
  EXPECT_EQ(t2m::runtime::threads(), 1);
  EXPECT_EQ(t2m::runtime::pool().threads(), 1);
  t2m::runtime::set_threads(0);
  EXPECT_EQ(t2m::runtime::threads(), t2m::runtime::hardware_threads());
  EXPECT_EQ(t2m::runtime::pool().threads(), t2m::runtime::hardware_threads());
}

// Without libtorch in the process there is no OpenBLAS to find: empty answers, no crash.
TEST(SystemInfo, AnswersWithoutTheLibraries) {
  EXPECT_FALSE(t2m::runtime::cpu_model().empty());
  EXPECT_EQ(t2m::runtime::blas_config(), "");
  EXPECT_EQ(t2m::runtime::blas_threads(), 0);
  t2m::runtime::set_blas_threads(2);  // nothing to set
#if defined(__x86_64__)
  const auto features = t2m::runtime::cpu_features();
  EXPECT_FALSE(features.empty());  // every x86-64 CPU this builds for has SSE4.2 at least
#endif
}

}  // namespace
