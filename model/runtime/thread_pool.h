// The inference runtime's thread pool (torch-free): the generator's step loop, the attention and
// the per-sample decoding share their work through it.
//
// Why not OpenMP's static split and barriers: on a 2-core machine with one other busy process, a
// worker that the kernel deschedules holds every barrier of every step, and sampling took 2 to 3
// times as long as on one thread. Here:
//   - the calling thread takes part (worker 0) and a stage's work is cut into small chunks taken
//     one at a time from an atomic counter, so the caller never waits for a chunk nobody claimed:
//     a worker that is asleep or descheduled simply gets none. The caller claims from the front,
//     the workers from the back, so a thread keeps to the same end of every stage and finds in
//     its own cache what it wrote where the stage before cut the rows alike;
//   - waiting workers spin briefly (a stage follows the previous one within microseconds), then
//     sleep on a futex, so they do not take a core another thread needs; a caller that has to wait
//     for a chunk a worker holds sleeps as well, freeing its core for that worker;
//   - overload is detected where it costs: two stages close together whose claimed chunks kept the
//     caller waiting far longer than a chunk takes (a worker was descheduled), or 64 stages that
//     took longer than the caller alone would have (a worker sharing its core), puts the pool into solo
//     mode for the next stages (the caller runs them alone, workers sleep); it tries the workers
//     again later (after 512 stages, doubled while the overload persists, up to 8192).
// What a chunk computes must not depend on which thread runs it or on the thread count (the
// callers' promise: sample k does not depend on N or threads); `worker` is for per-thread scratch.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>

namespace t2m::runtime {

class ThreadPool {
 public:
  // Chunk `chunk` of a stage, run on worker `worker` (0 = the calling thread, < threads()).
  using ChunkFn = std::function<void(std::int64_t chunk, int worker)>;

  // threads >= 1 (threads - 1 workers are started); fewer: t2m::Error.
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const;
  // Stops the workers and starts threads - 1 new ones; waits for a run in progress to end.
  void resize(int threads);

  // Runs fn(c, worker) for every c in [0, chunks) and returns when all are done; the first
  // exception a chunk throws is rethrown here (the other chunks still run). A call from inside a
  // chunk, or while another thread's call is running, runs all its chunks on its calling thread.
  void run(std::int64_t chunks, const ChunkFn& fn);
  // As run(), for a few independent tasks of unequal length (loading: a bundle's hash beside its
  // checks, one network's build beside another's): the caller waiting for the longer one says
  // nothing of overload, so the stage is left out of its detection (counted in stats().stages).
  void run_tasks(std::int64_t tasks, const ChunkFn& fn);

  // Counters since construction, for benchmarks and tests: stages run, stages run solo (overload or
  // a single chunk), stalls acted on (the caller waited long for claimed chunks twice in a short time).
  struct Stats {
    std::uint64_t stages = 0, solo = 0, stalls = 0;
  };
  Stats stats() const;

  // Stops the workers (joined, so no thread of the pool is left) until the next stage that can
  // share its chunks, which starts them again; threads() is unchanged. Waits for a run in progress.
  void park();
  bool parked() const;

  // Overload detection on or off (on by default; tests switch it off to make the workers take part).
  void set_adaptive(bool adaptive);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// The process's pool, sized by set_threads (default: the hardware threads). Resizing waits for a
// run in progress to end.
ThreadPool& pool();
// The runtime's thread count (>= 1; 0 or less: the hardware threads). See model/t2m_nets.h's
// nets::set_num_threads for the one setter of every thread count (runtime, libtorch, OpenBLAS).
void set_threads(int threads);
int threads();
int hardware_threads();

// Held by whatever keeps the pool busy from call to call (a generation pipeline, a benchmark): when
// the last lease ends the pool's workers are let go (park) and the hook set last runs (libtorch's
// own pool, when the process links it: model/t2m_nets.cpp), so an idle process keeps no thread.
class ThreadsLease {
 public:
  ThreadsLease();
  ~ThreadsLease();
  ThreadsLease(const ThreadsLease&) = delete;
  ThreadsLease& operator=(const ThreadsLease&) = delete;
};
void set_last_lease_hook(void (*hook)());

}  // namespace t2m::runtime
