// Sampling off the UI thread: a GenerationWorker loads a model bundle and runs generation requests
// on its own thread, one after another; the UI thread submits requests, reads the status (phase,
// elapsed and expected seconds) and takes finished results or error messages from a
// mutex-protected queue without ever waiting on the networks.
//
// A request is the text, the number of samples, the seed and optionally a fixed length. The worker
// also computes the length distribution when the length is fixed (the sampler only does so when it
// draws the length), so the UI always has a histogram to click.
//
// Estimates: estimate(text) asks for the tokens and the length distribution of a text as it is typed
// (cheap: the tokenizer and the small estimator network). Only the newest one is kept and it runs
// before any queued generation, so the histogram follows the typing without waiting on a sampling.
//
// on_change (optional) is called on the worker thread whenever there is something new to show (the
// bundle loaded, an outcome or estimate ready): the window uses it to wake from its wait for events.
//
// Shutdown: the destructor drops pending requests and joins the thread; a request already inside
// the networks cannot be interrupted, so its result is computed and discarded (cancel() does the
// same without stopping the worker).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "model/sampler.h"

namespace t2m::app {

struct GenerationRequest {
  std::string text;
  int num_samples = 1;
  std::uint64_t seed = 0;
  std::optional<int> length_frames;  // unset: each sample draws its length from the estimator
};

enum class GenerationPhase {
  Loading,      // reading the bundle and building the networks
  Unavailable,  // the bundle could not be loaded (status().message says why); requests fail at once
  Idle,         // ready, nothing to do
  Encoding,     // tokenising the text and running the length estimator
  Sampling,     // the generator and the decoder
};
const char* phase_name(GenerationPhase phase);

struct GenerationStatus {
  GenerationPhase phase = GenerationPhase::Loading;
  std::string message;              // the load error when Unavailable
  std::uint64_t running_id = 0;     // the request being worked on (0: none)
  int queued = 0;                   // requests waiting behind it
  double elapsed_seconds = 0.0;     // since the running request started
  double expected_seconds = 0.0;    // estimate from earlier requests (0: no estimate yet)
  bool busy() const { return running_id != 0 || queued > 0; }
  // Fraction for a progress bar: elapsed / expected, held below 1 until the result arrives;
  // negative when there is no estimate yet.
  double fraction() const;
};

struct GenerationOutcome {
  std::uint64_t id = 0;
  GenerationRequest request;
  bool ok = false;
  std::string error;                                         // when !ok
  sampler::SampleResult result;                              // when ok
  std::optional<sampler::LengthDistribution> distribution;   // when the bundle has a length estimator
  // The text's words no training caption used (the bundle's caption_words.json), with the nearest
  // covered words; coverage_known is false for a bundle without that file.
  std::vector<bundle::WordCoverage> untrained;
  bool coverage_known = false;
  double seconds = 0.0;                                      // wall time of the request
  // The runtime pool's stages during the request, and how many ran on this thread alone
  // (model/runtime/thread_pool.h: a single chunk, or overload sent it solo).
  std::uint64_t pool_stages = 0, pool_solo = 0;
};

// The tokens and length distribution of a text, before any generation.
struct TextEstimate {
  std::uint64_t id = 0;
  std::string text;
  bool ok = false;
  std::string error;                                        // when !ok (e.g. no word the model knows)
  sampler::TextInput input;                                 // when ok
  std::optional<sampler::LengthDistribution> distribution;  // when ok and the bundle has an estimator
  std::vector<bundle::WordCoverage> untrained;               // as in GenerationOutcome
  bool coverage_known = false;
};

struct GenerationWorkerOptions {
  std::filesystem::path bundle_dir;  // the bundle to load (on the worker thread)
  sampler::SamplerOptions sampler;
  std::function<void()> on_change;   // called on the worker thread; must not block
};

class GenerationWorker {
 public:
  // Starts the thread, which loads the bundle first; the constructor itself returns at once.
  explicit GenerationWorker(GenerationWorkerOptions options);
  // A worker that cannot generate (e.g. no bundle installed): every request fails with `problem`.
  static std::unique_ptr<GenerationWorker> unavailable(const std::string& problem);
  ~GenerationWorker();
  GenerationWorker(const GenerationWorker&) = delete;
  GenerationWorker& operator=(const GenerationWorker&) = delete;

  // Queues a request; returns its id (1, 2, ...). Never blocks on the networks.
  std::uint64_t submit(GenerationRequest request);
  // Asks for the tokens and length distribution of `text`, replacing any estimate not yet started;
  // returns its id. The result is taken with poll_estimate().
  std::uint64_t estimate(const std::string& text);
  // The newest finished estimate not yet taken (older ones are dropped).
  std::optional<TextEstimate> poll_estimate();
  // Drops the queued requests and discards the result of the running one; returns how many
  // requests will now never deliver a result (0: nothing was queued or running).
  int cancel();
  // The oldest finished outcome not yet taken, if any.
  std::optional<GenerationOutcome> poll();
  GenerationStatus status() const;
  // The loaded bundle's folder and skeleton name ("" until loaded).
  std::filesystem::path bundle_dir() const;
  std::string skeleton() const;

  // Blocks until the queue is empty and nothing runs, or `timeout_seconds` pass; true when idle.
  // For tests and batch use; the UI polls instead.
  bool wait_idle(double timeout_seconds);

 private:
  struct Job {
    std::uint64_t id;
    GenerationRequest request;
  };
  GenerationWorker() = default;
  void run();
  GenerationOutcome generate(const Job& job);
  TextEstimate run_estimate(std::uint64_t id, const std::string& text);
  void notify() const;
  void coverage(const sampler::TextInput& text, std::vector<bundle::WordCoverage>& untrained, bool& known) const;

  GenerationWorkerOptions options_;
  std::unique_ptr<sampler::Sampler> sampler_;  // touched by the worker thread only

  mutable std::mutex mutex_;
  std::condition_variable wake_;  // new job or stop, for the worker
  std::condition_variable idle_;  // a job finished, for wait_idle
  bool stop_ = false;
  bool discard_running_ = false;
  std::deque<Job> jobs_;
  std::deque<GenerationOutcome> done_;
  std::optional<std::pair<std::uint64_t, std::string>> estimate_wanted_;
  std::optional<TextEstimate> estimate_done_;
  bool estimating_ = false;
  std::uint64_t next_id_ = 1;
  GenerationPhase phase_ = GenerationPhase::Loading;
  std::string message_;
  std::uint64_t running_id_ = 0;
  int running_samples_ = 0;
  std::chrono::steady_clock::time_point started_;
  double seconds_per_sample_ = 0.0;  // running estimate for the progress bar
  std::filesystem::path loaded_dir_;
  std::string skeleton_;
  std::thread thread_;  // last: started after everything above exists
};

}  // namespace t2m::app
