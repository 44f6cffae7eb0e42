#include "app/generation_worker.h"

#include <algorithm>
#include <exception>
#include <utility>

#include "model/bundle.h"
#include "model/runtime/thread_pool.h"

namespace t2m::app {
namespace {

constexpr double kEstimateWeight = 0.5;   // weight of the newest request in the running estimate
constexpr double kMaxShownFraction = 0.95;  // a late request never shows a full bar before it ends

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

const char* phase_name(GenerationPhase phase) {
  switch (phase) {
    case GenerationPhase::Loading: return "loading the model";
    case GenerationPhase::Unavailable: return "no model";
    case GenerationPhase::Idle: return "ready";
    case GenerationPhase::Encoding: return "reading the text";
    case GenerationPhase::Sampling: return "sampling";
  }
  return "?";
}

double GenerationStatus::fraction() const {
  if (expected_seconds <= 0.0) return -1.0;
  return std::min(elapsed_seconds / expected_seconds, kMaxShownFraction);
}

GenerationWorker::GenerationWorker(GenerationWorkerOptions options) : options_(std::move(options)) {
  load_released_ = !options_.load_on_request;
  thread_ = std::thread([this] { run(); });
}

void GenerationWorker::start_loading() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (load_released_) return;
    load_released_ = true;
  }
  wake_.notify_all();
}

void GenerationWorker::coverage(const sampler::TextInput& text, std::vector<bundle::WordCoverage>& untrained,
                                bool& known) const {
  const bundle::Bundle& b = sampler_->bundle();
  known = b.caption_words.has_value();
  if (!known) return;
  untrained = bundle::untrained_words(text.tokens, *b.caption_words, b.vocabulary);
  // Words outside the vocabulary are shown as unknown already (they are read as 'unk').
  untrained.erase(std::remove_if(untrained.begin(), untrained.end(),
                                 [&](const bundle::WordCoverage& c) {
                                   return std::find(text.unknown_words.begin(), text.unknown_words.end(), c.word) !=
                                          text.unknown_words.end();
                                 }),
                  untrained.end());
}

void GenerationWorker::notify() const {
  if (options_.on_change) options_.on_change();
}

std::uint64_t GenerationWorker::estimate(const std::string& text, std::uint64_t key) {
  std::uint64_t id = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    id = next_id_++;
    estimate_wanted_[key] = {id, text};
  }
  wake_.notify_one();
  return id;
}

std::optional<TextEstimate> GenerationWorker::poll_estimate(std::uint64_t key) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = estimate_done_.find(key);
  if (it == estimate_done_.end()) return std::nullopt;
  std::optional<TextEstimate> out = std::move(it->second);
  estimate_done_.erase(it);
  return out;
}

std::unique_ptr<GenerationWorker> GenerationWorker::unavailable(const std::string& problem) {
  std::unique_ptr<GenerationWorker> w(new GenerationWorker());
  w->phase_ = GenerationPhase::Unavailable;
  w->message_ = problem;
  w->thread_ = std::thread([p = w.get()] { p->run(); });
  return w;
}

GenerationWorker::~GenerationWorker() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    jobs_.clear();
    discard_running_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

std::uint64_t GenerationWorker::submit(GenerationRequest request) {
  std::uint64_t id = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    id = next_id_++;
    jobs_.push_back({id, std::move(request)});
  }
  wake_.notify_one();
  return id;
}

int GenerationWorker::cancel() {
  std::lock_guard<std::mutex> lock(mutex_);
  int dropped = static_cast<int>(jobs_.size());
  jobs_.clear();
  if (running_id_ != 0 && !discard_running_) {
    discard_running_ = true;
    ++dropped;
  }
  idle_.notify_all();
  return dropped;
}

std::optional<GenerationOutcome> GenerationWorker::poll() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (done_.empty()) return std::nullopt;
  GenerationOutcome out = std::move(done_.front());
  done_.pop_front();
  return out;
}

GenerationStatus GenerationWorker::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  GenerationStatus s;
  s.phase = phase_;
  s.message = message_;
  s.running_id = running_id_;
  s.queued = static_cast<int>(jobs_.size());
  if (running_id_ != 0) {
    s.elapsed_seconds = seconds_since(started_);
    s.expected_seconds = seconds_per_sample_ * running_samples_;
  }
  return s;
}

std::filesystem::path GenerationWorker::bundle_dir() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return loaded_dir_;
}

std::string GenerationWorker::skeleton() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return skeleton_;
}

bool GenerationWorker::wait_idle(double timeout_seconds) {
  std::unique_lock<std::mutex> lock(mutex_);
  return idle_.wait_for(lock, std::chrono::duration<double>(timeout_seconds), [this] {
    return jobs_.empty() && running_id_ == 0 && estimate_wanted_.empty() && !estimating_ &&
           phase_ != GenerationPhase::Loading;
  });
}

void GenerationWorker::run() {
  bool load = false;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    wake_.wait(lock, [this] { return load_released_ || stop_ || phase_ != GenerationPhase::Loading; });
    if (stop_) return;
    load = phase_ == GenerationPhase::Loading;
  }
  if (load) {
    // Loading (mapping the weights, building the networks) takes a moment: here, not in the window.
    std::unique_ptr<sampler::Sampler> s;
    std::string problem;
    try {
      s = std::make_unique<sampler::Sampler>(bundle::load_bundle(options_.bundle_dir), options_.sampler);
    } catch (const std::exception& e) {
      problem = e.what();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (s) {
      sampler_ = std::move(s);
      loaded_dir_ = sampler_->bundle().dir;
      skeleton_ = sampler_->bundle().info.skeleton;
      phase_ = GenerationPhase::Idle;
    } else {
      phase_ = GenerationPhase::Unavailable;
      message_ = problem;
    }
    idle_.notify_all();
  }
  notify();
  for (;;) {
    Job job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [this] { return stop_ || !jobs_.empty() || !estimate_wanted_.empty(); });
      if (stop_) return;
      if (!estimate_wanted_.empty()) {
        // Estimates first: they take milliseconds, and the histograms should follow the typing.
        const auto first = estimate_wanted_.begin();
        const std::uint64_t key = first->first;
        const auto [id, text] = std::move(first->second);
        estimate_wanted_.erase(first);
        estimating_ = true;
        lock.unlock();
        TextEstimate e = run_estimate(id, key, text);
        lock.lock();
        estimate_done_[key] = std::move(e);
        estimating_ = false;
        idle_.notify_all();
        lock.unlock();
        notify();
        continue;
      }
      job = std::move(jobs_.front());
      jobs_.pop_front();
      running_id_ = job.id;
      running_samples_ = job.request.num_samples;
      discard_running_ = false;
      started_ = Clock::now();
      if (phase_ != GenerationPhase::Unavailable) phase_ = GenerationPhase::Encoding;
    }
    GenerationOutcome out = generate(job);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      running_id_ = 0;
      if (phase_ != GenerationPhase::Unavailable) phase_ = GenerationPhase::Idle;
      if (out.ok) {
        const double per_sample = out.seconds / std::max(out.request.num_samples, 1);
        seconds_per_sample_ = seconds_per_sample_ <= 0.0
                                  ? per_sample
                                  : kEstimateWeight * per_sample + (1.0 - kEstimateWeight) * seconds_per_sample_;
      }
      if (!discard_running_) done_.push_back(std::move(out));
      idle_.notify_all();
    }
    notify();
  }
}

TextEstimate GenerationWorker::run_estimate(std::uint64_t id, std::uint64_t key, const std::string& text) {
  TextEstimate e;
  e.id = id;
  e.key = key;
  e.text = text;
  if (!sampler_) {
    std::lock_guard<std::mutex> lock(mutex_);
    e.error = message_;
    return e;
  }
  try {
    // A timeline row's message is shown on its row, which names it: no "--text" in front.
    e.input = key == 0 ? sampler_->encode(text) : sampler_->pipeline().encode(text, "");
    coverage(e.input, e.untrained, e.coverage_known);
    if (sampler_->bundle().info.has(bundle::Component::LengthEstimator))
      e.distribution = sampler_->length_distribution(e.input);
    e.ok = true;
  } catch (const std::exception& ex) {
    e.error = ex.what();
  }
  return e;
}

GenerationOutcome GenerationWorker::generate(const Job& job) {
  const auto t0 = Clock::now();
  const runtime::ThreadPool::Stats pool0 = runtime::pool().stats();
  GenerationOutcome out;
  out.id = job.id;
  out.request = job.request;
  if (!sampler_) {
    std::lock_guard<std::mutex> lock(mutex_);
    out.error = "cannot generate: " + message_;
    return out;
  }
  try {
    const GenerationRequest& rq = job.request;
    if (!rq.timeline.empty()) {
      // What `t2m sample --timeline` runs (app/cmd_sample.cpp run_timeline): the same request, the
      // same function, on the same pipeline, so a seed gives the same motions.
      timeline::TimelineRequest tr;
      tr.segments = rq.timeline;
      tr.num_samples = rq.num_samples;
      tr.seed = rq.seed;
      tr.transition = rq.transition;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        phase_ = GenerationPhase::Sampling;
      }
      out.timeline = timeline::generate(sampler_->pipeline(), tr);
      out.ok = true;
      out.seconds = seconds_since(t0);
      return out;
    }
    sampler::TextInput text = sampler_->encode(rq.text);
    coverage(text, out.untrained, out.coverage_known);
    if (sampler_->bundle().info.has(bundle::Component::LengthEstimator))
      out.distribution = sampler_->length_distribution(text);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      phase_ = GenerationPhase::Sampling;
    }
    sampler::SampleRequest sr;
    sr.text = rq.text;
    sr.tokens = text.tokens;  // tokenised once, above
    sr.num_samples = rq.num_samples;
    sr.seed = rq.seed;
    if (rq.length_frames) sr.length = sampler::LengthSpec{static_cast<double>(*rq.length_frames), false};
    out.result = sampler_->sample(sr);
    out.result.text = std::move(text);  // keeps the count of tokens cut beyond 20
    out.ok = true;
  } catch (const std::exception& e) {
    out.error = e.what();
  }
  out.seconds = seconds_since(t0);
  const runtime::ThreadPool::Stats pool1 = runtime::pool().stats();
  out.pool_stages = pool1.stages - pool0.stages;
  out.pool_solo = pool1.solo - pool0.solo;
  return out;
}

}  // namespace t2m::app
