#include "model/runtime/thread_pool.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#if defined(__linux__)
#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

#include "skeleton/error.h"

namespace t2m::runtime {

namespace {

using Clock = std::chrono::steady_clock;

// A stage follows the previous one within microseconds (the caller's cheap per-sample work in
// between): spinning that long saves a futex wake per stage. Longer waits sleep.
constexpr auto kWorkerSpin = std::chrono::microseconds(50);
// The caller's wait for chunks other workers hold: a chunk takes 10 to 100 us; past this the
// caller sleeps, so a descheduled worker can have its core.
constexpr auto kCallerSpin = std::chrono::microseconds(50);
// A wait this long for claimed chunks (ten times a chunk or more) means a worker was descheduled
// mid-chunk. Two such stalls within kStallPair stages mean the machine is overloaded (one alone is
// a hiccup of the host: an idle VM here showed several a second, and acting on each, or using a
// 500 us threshold, ran 2 threads solo most of the time with the machine idle).
constexpr auto kStall = std::chrono::microseconds(1000);
constexpr std::uint64_t kStallPair = 64;
// Stages run solo after a stall before the workers are tried again: 64 (about 9 generator steps),
// doubled at each stall within the first kProbeStages after a solo spell (the load is still there),
// up to kMaxSoloStages (a few seconds of generation), back to 64 after a probe without a stall.
// Short first: a stall is often one passing burst, such as the viewer's frame in which Generate is
// clicked (llvmpipe takes both cores), and a 512-stage spell ran the whole 20 ms request solo
// (viewer / `t2m sample`, 8 samples: 1.72 cold, 1.48 warm with 512; 1.49, 1.23 with 64; under a
// lasting load the doubling soon makes the spells long, and busy / idle one thread was no worse).
constexpr int kSoloStages = 64;
constexpr int kMaxSoloStages = 8192;
constexpr int kProbeStages = 512;
// The other sign of overload: over a window of shared stages, sharing took longer than the caller
// alone would have (its own time per chunk times the stage's chunks): a worker sharing the
// caller's core, woken into it. (A fixed share of waiting was tried first: on an idle machine the
// workers' wake-up alone passed a fifth of the short stages' time and sent 2 threads solo.)
constexpr int kWindowStages = 64;
// A stage of at most this many chunks is claimed from both ends (the caller from the front, the
// workers from the back: see `claim`); a larger one from the front by every thread.
constexpr std::int64_t kTwoEndedChunks = 0xffff;

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#else
  std::this_thread::yield();
#endif
}

void futex_wait(std::atomic<std::uint32_t>& word, std::uint32_t expected) {
#if defined(__linux__)
  static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t), "futex on a plain 32-bit word");
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAIT_PRIVATE, expected, nullptr, nullptr, 0);
#else
  while (word.load() == expected) std::this_thread::yield();
#endif
}

void futex_wake(std::atomic<std::uint32_t>& word, int count) {
#if defined(__linux__)
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAKE_PRIVATE, count, nullptr, nullptr, 0);
#else
  (void)word;
  (void)count;
#endif
}

// Spins with pauses until done() or `limit` has passed; returns done().
template <typename Done>
bool spin_until(Done done, Clock::duration limit) {
  const auto start = Clock::now();
  for (;;) {
    for (int i = 0; i < 32; ++i) {
      if (done()) return true;
      cpu_relax();
    }
    if (Clock::now() - start > limit) return done();
  }
}

thread_local bool t_in_chunk = false;  // nested runs go inline

}  // namespace

struct ThreadPool::State {
  int threads = 1;
  std::vector<std::thread> workers;
  std::mutex run_mutex;  // one run at a time; others (and nested ones) go inline

  // The stage: `claim` = epoch << 32 | back << 16 | front, the chunks claimed from each end (a stage
  // of more than kTwoEndedChunks: epoch << 32 | next chunk, from the front only). The caller takes
  // chunks from the front, the workers from the back, so each thread keeps to its end of every
  // stage: where consecutive stages cut the same rows alike (the step loop's GRU gates and the
  // states they update), the rows a thread writes in one stage are mostly those it reads in the
  // next, from its own cache rather than the other core's (a line another core wrote takes ~190 ns
  // to come over on the project's Zen 5 VM; 4 motions 8-10 % faster in every precision). A chunk
  // is claimed by a compare-exchange on the whole word, so a worker that read the stage late can
  // never claim a chunk of a newer one. The stage's function and size sit in one of two slots
  // (epoch & 1): slot e & 1 is rewritten only for epoch e + 2, after every chunk of e + 1 is done.
  std::atomic<std::uint64_t> claim{0};
  struct Slot {
    std::atomic<const ChunkFn*> fn{nullptr};
    std::atomic<std::int64_t> chunks{0};
  } slots[2];
  std::atomic<std::uint32_t> done{0};   // chunks finished in the current stage (the caller's futex)
  std::atomic<std::uint32_t> caller_sleeping{0};
  std::atomic<std::uint32_t> wake{0};   // bumped at each stage and at stop (the workers' futex)
  std::atomic<int> sleepers{0};
  std::atomic<bool> stop{false};
  std::uint32_t epoch = 0;  // the caller's (under run_mutex)

  std::mutex error_mutex;
  std::exception_ptr error;

  bool adaptive = true;
  bool parked = false;  // workers stopped by park(); the next shared stage starts them again
  int solo_left = 0;
  int solo_length = kSoloStages;  // the next solo spell
  int since_solo = kProbeStages;  // shared stages since the last solo spell
  int window = 0;                 // shared stages in the current window
  std::uint64_t last_stall = 0;   // the stage number of the last stall not yet acted on (0: none)
  Clock::duration window_total{}, window_alone{};  // shared stages' time, and the caller's estimate alone

  void go_solo() {
    stalls.fetch_add(1, std::memory_order_relaxed);
    if (!adaptive) return;
    if (since_solo < kProbeStages) solo_length = std::min(2 * solo_length, kMaxSoloStages);
    solo_left = solo_length;
    window = 0;
    window_total = window_alone = Clock::duration{};
  }
  std::atomic<std::uint64_t> stages{0}, solo{0}, stalls{0};

  // Claims and runs chunks of stage `e` until none is left (or the stage is gone).
  // Runs chunks of stage e until none is left; returns how many this thread ran.
  std::int64_t work(std::uint32_t e, int worker) {
    const Slot& slot = slots[e & 1];
    const ChunkFn* fn = slot.fn.load();
    const std::int64_t chunks = slot.chunks.load();
    std::int64_t ran = 0;
    std::uint64_t s = claim.load();
    const bool two_ended = chunks <= kTwoEndedChunks;
    const bool from_back = two_ended && worker > 0;
    for (;;) {
      if (static_cast<std::uint32_t>(s >> 32) != e) return ran;
      std::int64_t next;
      std::uint64_t claimed;
      if (two_ended) {
        const auto front = static_cast<std::int64_t>(s & 0xffffu), back = static_cast<std::int64_t>((s >> 16) & 0xffffu);
        if (front + back >= chunks) return ran;
        next = from_back ? chunks - 1 - back : front;
        claimed = s + (from_back ? std::uint64_t{1} << 16 : 1);
      } else {
        next = static_cast<std::int64_t>(s & 0xffffffffu);
        if (next >= chunks) return ran;
        claimed = s + 1;
      }
      if (!claim.compare_exchange_weak(s, claimed)) continue;  // s reloaded
      t_in_chunk = true;
      try {
        (*fn)(next, worker);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
      }
      t_in_chunk = false;
      ++ran;
      if (done.fetch_add(1) + 1 == static_cast<std::uint32_t>(chunks) && caller_sleeping.load())
        futex_wake(done, 1);
      s = claim.load();
    }
  }

  // `seen` and `last` are the wake count and the stage as start() found them: a worker whose thread
  // begins after the stage that started it was published still takes part in that stage.
  void worker_loop(int worker, std::uint32_t seen, std::uint32_t last) {
    for (;;) {
      // stop is checked too: a worker that starts after halt() bumped `wake` has seen the new value.
      if (!spin_until([&] { return wake.load() != seen || stop.load(); }, kWorkerSpin)) {
        sleepers.fetch_add(1);
        while (wake.load() == seen && !stop.load()) futex_wait(wake, seen);
        sleepers.fetch_sub(1);
      }
      seen = wake.load();
      if (stop.load()) return;
      const auto e = static_cast<std::uint32_t>(claim.load() >> 32);
      if (e != last) {
        work(e, worker);
        last = e;
      }
    }
  }

  void start(int n) {
    threads = n;
    stop.store(false);
    const std::uint32_t seen = wake.load();
    const auto last = static_cast<std::uint32_t>(claim.load() >> 32);
    for (int w = 1; w < n; ++w) workers.emplace_back([this, w, seen, last] { worker_loop(w, seen, last); });
  }

  void halt() {
    stop.store(true);
    wake.fetch_add(1);
    futex_wake(wake, INT_MAX);
    for (std::thread& t : workers) t.join();
    workers.clear();
  }

  // The stage behind run() and run_tasks(); `measured`: it feeds the overload detection.
  void run(std::int64_t chunks, const ChunkFn& fn, bool measured);

  void rethrow_first_error() {
    std::exception_ptr first;
    {
      std::lock_guard<std::mutex> guard(error_mutex);
      std::swap(first, error);
    }
    if (first) std::rethrow_exception(first);
  }

  void inline_run(std::int64_t chunks, const ChunkFn& fn) {
    const bool nested = t_in_chunk;
    t_in_chunk = true;
    std::exception_ptr first;
    for (std::int64_t c = 0; c < chunks; ++c) {
      try {
        fn(c, 0);
      } catch (...) {
        if (!first) first = std::current_exception();
      }
    }
    t_in_chunk = nested;
    if (first) std::rethrow_exception(first);
  }
};

ThreadPool::ThreadPool(int threads) : state_(std::make_unique<State>()) {
  if (threads < 1) fail("", "threads", "a pool needs at least one thread, got " + std::to_string(threads));
  state_->start(threads);
}

ThreadPool::~ThreadPool() { state_->halt(); }

int ThreadPool::threads() const { return state_->threads; }

void ThreadPool::resize(int threads) {
  if (threads < 1) fail("", "threads", "a pool needs at least one thread, got " + std::to_string(threads));
  State& st = *state_;
  std::lock_guard<std::mutex> lock(st.run_mutex);
  if (threads == st.threads) return;
  st.halt();
  st.parked = false;
  st.start(threads);
}

void ThreadPool::park() {
  State& st = *state_;
  std::lock_guard<std::mutex> lock(st.run_mutex);
  if (st.parked || st.workers.empty()) return;
  st.halt();
  st.parked = true;
}

bool ThreadPool::parked() const {
  std::lock_guard<std::mutex> lock(state_->run_mutex);
  return state_->parked;
}

void ThreadPool::set_adaptive(bool adaptive) {
  std::lock_guard<std::mutex> lock(state_->run_mutex);
  state_->adaptive = adaptive;
  state_->solo_left = 0;
  state_->solo_length = kSoloStages;
  state_->since_solo = kProbeStages;
}

ThreadPool::Stats ThreadPool::stats() const {
  return {state_->stages.load(), state_->solo.load(), state_->stalls.load()};
}

void ThreadPool::run(std::int64_t chunks, const ChunkFn& fn) { state_->run(chunks, fn, true); }

void ThreadPool::run_tasks(std::int64_t tasks, const ChunkFn& fn) { state_->run(tasks, fn, false); }

void ThreadPool::State::run(std::int64_t chunks, const ChunkFn& fn, bool measured) {
  if (chunks <= 0) return;
  if (chunks > INT_MAX) fail("", "chunks", "at most 2^31 - 1 chunks a stage");
  State& st = *this;
  if (t_in_chunk) return st.inline_run(chunks, fn);
  std::unique_lock<std::mutex> lock(st.run_mutex, std::try_to_lock);
  if (!lock.owns_lock()) return st.inline_run(chunks, fn);
  st.stages.fetch_add(1, std::memory_order_relaxed);
  if (st.threads == 1 || chunks == 1 || st.solo_left > 0) {
    if (st.solo_left > 0 && --st.solo_left == 0) st.since_solo = 0;
    st.solo.fetch_add(1, std::memory_order_relaxed);
    return st.inline_run(chunks, fn);
  }
  if (measured && st.since_solo < kProbeStages && ++st.since_solo == kProbeStages)
    st.solo_length = kSoloStages;  // a probe without a stall
  if (st.parked) {  // back from park(): the workers again (a thread start each, once)
    st.parked = false;
    st.start(st.threads);
  }

  const auto stage_start = Clock::now();
  const std::uint32_t e = ++st.epoch;
  State::Slot& slot = st.slots[e & 1];
  slot.fn.store(&fn);
  slot.chunks.store(chunks);
  st.done.store(0);
  st.claim.store(static_cast<std::uint64_t>(e) << 32);
  st.wake.fetch_add(1);
  if (st.sleepers.load() > 0) futex_wake(st.wake, INT_MAX);

  const std::int64_t mine = st.work(e, 0);
  const auto caller_done = Clock::now();
  const auto total = static_cast<std::uint32_t>(chunks);
  Clock::duration waited{};
  if (st.done.load() != total) {
    const auto start = Clock::now();
    if (!spin_until([&] { return st.done.load() == total; }, kCallerSpin)) {
      st.caller_sleeping.store(1);
      for (std::uint32_t d = st.done.load(); d != total; d = st.done.load()) futex_wait(st.done, d);
      st.caller_sleeping.store(0);
    }
    waited = Clock::now() - start;
  }
  if (!measured) {
    rethrow_first_error();
    return;
  }
  // One stall alone can be a hiccup of the host (seen on an idle VM: a few a second); a second
  // within kStallPair stages is a worker losing its core to other work.
  const std::uint64_t stage = st.stages.load(std::memory_order_relaxed);
  if (waited > kStall && st.last_stall != 0 && stage - st.last_stall <= kStallPair) {
    st.last_stall = 0;
    st.go_solo();
  } else {
    if (waited > kStall) st.last_stall = stage;
    const auto took = Clock::now() - stage_start;
    st.window_total += took;
    // Alone, the caller would have run every chunk at its own pace; a stage it ran no chunk of
    // (the workers took them all) tells nothing and counts as even.
    st.window_alone += mine > 0 ? (caller_done - stage_start) * chunks / mine : took;
    if (++st.window == kWindowStages) {
      const bool slower = st.window_total > st.window_alone;
      st.window = 0;
      st.window_total = st.window_alone = Clock::duration{};
      if (slower) st.go_solo();
    }
  }
  rethrow_first_error();
}

int hardware_threads() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

namespace {
std::atomic<int> g_threads{0};  // 0: not set (the hardware threads)
}

ThreadPool& pool() {
  // Never destroyed: objects of static storage made before the pool's first use (a benchmark's
  // cached samplers, whose pipelines park it) end after a function-local static would, and would
  // join threads of a destroyed pool at exit. Its workers are joined by park() when the last
  // pipeline ends; any still waiting at exit end with the process.
  static ThreadPool* const p = new ThreadPool(threads());
  return *p;
}


void set_threads(int n) {
  if (n <= 0) n = hardware_threads();
  g_threads.store(n);
  pool().resize(n);
}

int threads() {
  const int n = g_threads.load();
  return n > 0 ? n : hardware_threads();
}

namespace {
std::atomic<int> g_thread_users{0};
std::atomic<void (*)()> g_last_lease_hook{nullptr};
}  // namespace

ThreadsLease::ThreadsLease() { g_thread_users.fetch_add(1); }

ThreadsLease::~ThreadsLease() {
  if (g_thread_users.fetch_sub(1) != 1) return;
  pool().park();
  if (void (*hook)() = g_last_lease_hook.load()) hook();
}

void set_last_lease_hook(void (*hook)()) { g_last_lease_hook.store(hook); }

}  // namespace t2m::runtime
