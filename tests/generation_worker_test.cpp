// app/generation_worker.h on the fixture bundle (seeded official networks at small sizes): bad
// states and bad requests come back as messages, a request's result arrives off the calling thread,
// several requests in a row arrive in order and reproduce by seed, cancel drops them, and
// destroying the worker while it loads or samples is safe; a timeline from the viewer's rows is
// `t2m sample --timeline`'s motion for the same segments and seed, bit for bit. Also run under ThreadSanitizer
// (T2M_TSAN=ON build, see the report of the viewer work / scripts/test_sanitize.sh).
#include "app/generation_worker.h"

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <thread>

#include "app/timeline_export.h"
#include "app/timeline_panel.h"
#include "bundle_fixture.h"
#include "skeleton/atomic_file.h"
#include "skeleton/error.h"

namespace t2m {
namespace {

namespace fs = std::filesystem;
using app::GenerationOutcome;
using app::GenerationPhase;
using app::GenerationRequest;
using app::GenerationWorker;

constexpr double kTimeout = 300.0;  // seconds; generous: the machine is shared with training
const char* kText = "a person walks forward and turns left";

// Polls like the UI does (never blocking on the worker) until `n` outcomes arrived.
std::vector<GenerationOutcome> take(GenerationWorker& w, std::size_t n) {
  std::vector<GenerationOutcome> out;
  const auto t0 = std::chrono::steady_clock::now();
  while (out.size() < n && std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(kTimeout)) {
    if (auto o = w.poll()) {
      out.push_back(std::move(*o));
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  return out;
}

GenerationRequest request(int n, std::uint64_t seed, std::optional<int> frames = std::nullopt,
                          const std::string& text = kText) {
  GenerationRequest r;
  r.text = text;
  r.num_samples = n;
  r.seed = seed;
  r.length_frames = frames;
  return r;
}

bool wordnet() { return fs::exists("/usr/share/wordnet"); }

class GenerationWorkerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    T2M_REQUIRE_FIXTURE_BUNDLE();
    if (!wordnet()) GTEST_SKIP() << "WordNet (wordnet-base) is not installed";
    auto fb = test::make_fixture_contents();
    dir_ = tmp_.path / "b";
    bundle::write_bundle(dir_, fb->contents);
  }
  std::unique_ptr<GenerationWorker> worker() const {
    app::GenerationWorkerOptions o;
    o.bundle_dir = dir_;
    o.sampler.threads = 2;  // the viewer's: the worker's thread and the runtime pool's (the same motions as 1)
    return std::make_unique<GenerationWorker>(o);
  }
  test::TempDir tmp_;
  fs::path dir_;
};

// ---- bad states and bad requests -------------------------------------------------------------------

TEST(GenerationWorkerStates, MissingBundleIsReportedAndRequestsFail) {
  test::TempDir tmp;
  app::GenerationWorkerOptions o;
  o.bundle_dir = tmp.path / "no_such_bundle";
  GenerationWorker w(o);
  ASSERT_TRUE(w.wait_idle(kTimeout));
  const auto s = w.status();
  EXPECT_EQ(s.phase, GenerationPhase::Unavailable);
  EXPECT_NE(s.message.find("no_such_bundle"), std::string::npos) << s.message;
  EXPECT_EQ(w.skeleton(), "");
  const std::uint64_t id = w.submit(request(1, 1));
  const auto out = take(w, 1);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].id, id);
  EXPECT_FALSE(out[0].ok);
  EXPECT_NE(out[0].error.find("no_such_bundle"), std::string::npos) << out[0].error;
}

TEST(GenerationWorkerStates, BrokenBundleIsReported) {
  test::TempDir tmp;
  const fs::path dir = tmp.path / "broken";
  fs::create_directories(dir);
  write_file_atomic(dir / "bundle.json", "{ not json");
  app::GenerationWorkerOptions o;
  o.bundle_dir = dir;
  GenerationWorker w(o);
  ASSERT_TRUE(w.wait_idle(kTimeout));
  EXPECT_EQ(w.status().phase, GenerationPhase::Unavailable);
  EXPECT_NE(w.status().message.find("bundle.json"), std::string::npos) << w.status().message;
}

TEST(GenerationWorkerStates, UnavailableWorkerFailsEveryRequestWithItsReason) {
  auto w = GenerationWorker::unavailable("no bundled model is installed yet");
  EXPECT_EQ(w->status().phase, GenerationPhase::Unavailable);
  w->submit(request(1, 1));
  w->submit(request(2, 2));
  const auto out = take(*w, 2);
  ASSERT_EQ(out.size(), 2u);
  for (const auto& o : out) {
    EXPECT_FALSE(o.ok);
    EXPECT_NE(o.error.find("no bundled model"), std::string::npos) << o.error;
  }
}

TEST_F(GenerationWorkerTest, BadRequestsComeBackAsMessages) {
  auto w = worker();
  const std::vector<GenerationRequest> bad = {
      request(1, 1, std::nullopt, ""),           // empty text
      request(1, 1, std::nullopt, "   \t "),     // blank text
      request(1, 1, std::nullopt, "zxqv wqpt"),  // no word in the vocabulary
      request(0, 1),                             // no samples
      request(sampler::kMaxSamples + 1, 1),      // too many
      request(1, 1, 2),                          // shorter than one code
      request(1, 1, 300),                        // longer than 196 frames
  };
  for (const auto& r : bad) w->submit(r);
  const auto out = take(*w, bad.size());
  ASSERT_EQ(out.size(), bad.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    EXPECT_FALSE(out[i].ok) << i;
    EXPECT_FALSE(out[i].error.empty()) << i;
    EXPECT_EQ(out[i].request.text, bad[i].text);
  }
  EXPECT_NE(out[0].error.find("empty"), std::string::npos) << out[0].error;
  EXPECT_NE(out[5].error.find("4..196"), std::string::npos) << out[5].error;
  // The worker is still fine afterwards.
  w->submit(request(1, 3));
  const auto good = take(*w, 1);
  ASSERT_EQ(good.size(), 1u);
  EXPECT_TRUE(good[0].ok) << good[0].error;
}

// ---- results -----------------------------------------------------------------------------------------

TEST_F(GenerationWorkerTest, RequestResultArrives) {
  auto w = worker();
  ASSERT_TRUE(w->wait_idle(kTimeout));
  EXPECT_EQ(w->status().phase, GenerationPhase::Idle);
  EXPECT_EQ(w->skeleton(), "t2m");
  EXPECT_EQ(fs::canonical(w->bundle_dir()), fs::canonical(dir_));
  EXPECT_FALSE(w->poll());  // nothing before a request
  const std::uint64_t id = w->submit(request(2, 7));
  EXPECT_EQ(id, 1u);
  const auto out = take(*w, 1);
  ASSERT_EQ(out.size(), 1u);
  const GenerationOutcome& o = out[0];
  ASSERT_TRUE(o.ok) << o.error;
  EXPECT_EQ(o.id, id);
  EXPECT_GT(o.seconds, 0.0);
  const auto& text = o.result.text;
  EXPECT_EQ(text.text, kText);
  EXPECT_EQ(text.tokens.front(), "a/DET");
  EXPECT_EQ(text.cap_len, static_cast<int>(text.tokens.size()) + 2);
  ASSERT_TRUE(o.distribution);
  EXPECT_EQ(o.distribution->probabilities.size(), 50u);
  double sum = 0.0;
  for (double p : o.distribution->probabilities) sum += p;
  EXPECT_NEAR(sum, 1.0, 1e-6);
  ASSERT_EQ(o.result.samples.size(), 2u);
  for (const auto& s : o.result.samples) {
    EXPECT_TRUE(s.length_sampled);
    EXPECT_EQ(s.frames, s.codes * 4);
    EXPECT_EQ(s.joints.num_frames, s.frames);
    EXPECT_EQ(s.joints.num_joints, 22);
    EXPECT_EQ(s.attention.size(), static_cast<std::size_t>(s.codes * text.cap_len));
  }
  EXPECT_FALSE(w->poll());  // taken once
  EXPECT_FALSE(w->status().busy());
  EXPECT_GT(w->status().fraction(), -2.0);  // defined when idle
}

TEST_F(GenerationWorkerTest, FixedLengthStillHasTheHistogram) {
  auto w = worker();
  w->submit(request(3, 11, 40));
  const auto out = take(*w, 1);
  ASSERT_EQ(out.size(), 1u);
  ASSERT_TRUE(out[0].ok) << out[0].error;
  ASSERT_TRUE(out[0].distribution);
  EXPECT_FALSE(out[0].result.length);  // the sampler only reports it when it draws lengths
  for (const auto& s : out[0].result.samples) {
    EXPECT_FALSE(s.length_sampled);
    EXPECT_EQ(s.frames, 40);
  }
}

TEST_F(GenerationWorkerTest, SeveralRequestsInARowArriveInOrderAndReproduce) {
  auto w = worker();
  std::vector<std::uint64_t> ids;
  for (std::uint64_t seed : {5u, 6u, 5u}) ids.push_back(w->submit(request(2, seed, 24)));
  EXPECT_TRUE(w->status().busy());
  const auto out = take(*w, 3);
  ASSERT_EQ(out.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(out[i].id, ids[i]);
    ASSERT_TRUE(out[i].ok) << out[i].error;
  }
  // Same seed: the same motion; another seed: a different one.
  EXPECT_EQ(out[0].result.samples[1].joints.positions, out[2].result.samples[1].joints.positions);
  EXPECT_NE(out[0].result.samples[1].joints.positions, out[1].result.samples[1].joints.positions);
  ASSERT_TRUE(w->wait_idle(kTimeout));
  // After a finished request the status has an estimate for the progress bar.
  w->submit(request(1, 1, 24));
  const auto t0 = std::chrono::steady_clock::now();
  bool saw_estimate = false;
  while (!saw_estimate && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60)) {
    const auto s = w->status();
    if (!s.busy()) break;
    if (s.running_id != 0 && s.expected_seconds > 0.0) {
      saw_estimate = true;
      EXPECT_GE(s.fraction(), 0.0);
      EXPECT_LT(s.fraction(), 1.0);
    }
  }
  EXPECT_EQ(take(*w, 1).size(), 1u);
}

TEST_F(GenerationWorkerTest, CancelDropsQueuedAndRunningRequests) {
  auto w = worker();
  ASSERT_TRUE(w->wait_idle(kTimeout));
  for (int i = 0; i < 5; ++i) w->submit(request(4, static_cast<std::uint64_t>(i), 196));
  EXPECT_EQ(w->cancel(), 5);  // the running one (its result discarded) and the 4 queued
  EXPECT_EQ(w->cancel(), 0);  // nothing left to cancel
  ASSERT_TRUE(w->wait_idle(kTimeout));
  EXPECT_FALSE(w->poll());
  EXPECT_FALSE(w->status().busy());
  const std::uint64_t id = w->submit(request(1, 9, 8));
  const auto out = take(*w, 1);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].id, id);
  EXPECT_TRUE(out[0].ok) << out[0].error;
}

// ---- shutdown -------------------------------------------------------------------------------------

TEST_F(GenerationWorkerTest, DestroyingWhileLoadingOrSamplingIsSafe) {
  { auto w = worker(); }  // still loading
  {
    auto w = worker();
    for (int i = 0; i < 3; ++i) w->submit(request(8, static_cast<std::uint64_t>(i), 196));
  }  // queued requests dropped
  {
    auto w = worker();
    ASSERT_TRUE(w->wait_idle(kTimeout));
    w->submit(request(8, 1, 196));
    const auto t0 = std::chrono::steady_clock::now();
    while (w->status().running_id == 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30))
      std::this_thread::yield();
    EXPECT_NE(w->status().running_id, 0u);  // inside the networks now
  }  // joins after the running request; its result is discarded
  SUCCEED();
}


// load_on_request (the viewer's: it loads once its window shows the first frame): nothing is loaded
// until start_loading(), requests wait for it, and a worker destroyed before it ends at once.
TEST_F(GenerationWorkerTest, LoadOnRequestWaitsForStartLoading) {
  app::GenerationWorkerOptions o;
  o.bundle_dir = dir_;
  o.sampler.threads = 2;
  o.load_on_request = true;
  { GenerationWorker never(o); }  // destroyed before it was let load: no hang
  GenerationWorker w(o);
  const std::uint64_t id = w.submit(request(2, 5, 64));
  EXPECT_FALSE(w.wait_idle(0.3));  // 0.3 s: the fixture loads in a few ms once allowed
  EXPECT_EQ(w.status().phase, GenerationPhase::Loading);
  EXPECT_EQ(w.bundle_dir(), fs::path());
  EXPECT_FALSE(w.poll().has_value());
  w.start_loading();
  w.start_loading();  // twice: nothing more
  ASSERT_TRUE(w.wait_idle(kTimeout));
  EXPECT_EQ(w.bundle_dir(), dir_);
  const std::optional<GenerationOutcome> out = w.poll();
  ASSERT_TRUE(out.has_value());
  EXPECT_EQ(out->id, id);
  EXPECT_TRUE(out->ok) << out->error;
}

// ---- estimates of the typed text -------------------------------------------------------------------

TEST_F(GenerationWorkerTest, EstimatesFollowTheTextAheadOfGenerations) {
  std::atomic<int> changes{0};
  app::GenerationWorkerOptions o;
  o.bundle_dir = dir_;
  o.sampler.threads = 1;
  o.on_change = [&] { ++changes; };
  GenerationWorker w(o);
  ASSERT_TRUE(w.wait_idle(kTimeout));
  for (int i = 0; i < 1000 && changes.load() < 1; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_GE(changes.load(), 1);  // loaded (the call follows the state change)
  EXPECT_FALSE(w.poll_estimate());
  // Typing: only the newest estimate not yet started matters, and it runs before queued samplings.
  w.submit(request(4, 1));
  w.submit(request(4, 2));
  w.estimate("a man");
  const std::uint64_t last = w.estimate("a man kicks with his left leg");
  std::optional<app::TextEstimate> e;
  for (int i = 0; i < 3000 && !e; ++i) {
    e = w.poll_estimate();
    if (!e) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(e);
  if (e->id != last) {  // the first may have started before the second replaced it
    EXPECT_EQ(e->text, "a man");
    ASSERT_TRUE(w.wait_idle(kTimeout));
    e = w.poll_estimate();
    ASSERT_TRUE(e);
  }
  EXPECT_EQ(e->id, last);
  ASSERT_TRUE(e->ok) << e->error;
  EXPECT_EQ(e->input.tokens.front(), "a/DET");
  ASSERT_TRUE(e->distribution);
  EXPECT_EQ(e->distribution->probabilities.size(), 50u);
  EXPECT_FALSE(e->coverage_known);  // the plain fixture has no caption_words.json
  ASSERT_TRUE(w.wait_idle(kTimeout));
  EXPECT_EQ(take(w, 2).size(), 2u);  // the samplings still ran
  for (int i = 0; i < 1000 && changes.load() < 4; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_GE(changes.load(), 4);      // load, estimate(s), two outcomes
  // A text without a word the model knows is a message, not a crash.
  w.estimate("   ...   ");
  ASSERT_TRUE(w.wait_idle(kTimeout));
  e = w.poll_estimate();
  ASSERT_TRUE(e);
  EXPECT_FALSE(e->ok);
  EXPECT_FALSE(e->error.empty());
}

TEST_F(GenerationWorkerTest, UntrainedWordsAreNamedWithTheirNearestCoveredWords) {
  // The fixture bundle as if trained on captions without "jump".
  auto fb = test::make_fixture_contents();
  bundle::CaptionWords cw;
  cw.add_caption({"a/DET", "man/NOUN", "walk/VERB", "forward/ADV"});
  cw.add_caption({"a/DET", "person/NOUN", "kick/VERB", "his/PRON", "left/ADJ", "leg/NOUN", "up/ADV"});
  cw.add_caption({"a/DET", "person/NOUN", "sit/VERB", "down/ADV", "and/CCONJ", "stand/VERB", "up/ADV"});
  fb->contents.caption_words = cw;
  bundle::write_bundle(tmp_.path / "cw", fb->contents);
  app::GenerationWorkerOptions o;
  o.bundle_dir = tmp_.path / "cw";
  o.sampler.threads = 1;
  GenerationWorker w(o);
  w.estimate("a person jumps up and down");
  ASSERT_TRUE(w.wait_idle(kTimeout));
  const auto e = w.poll_estimate();
  ASSERT_TRUE(e && e->ok) << (e ? e->error : "no estimate");
  EXPECT_TRUE(e->coverage_known);
  ASSERT_EQ(e->untrained.size(), 1u);
  EXPECT_EQ(e->untrained[0].word, "jump");
  ASSERT_EQ(e->untrained[0].nearest.size(), 3u);
  for (const auto& n : e->untrained[0].nearest) EXPECT_GT(cw.count(n), 0) << n;
  // The same on a generation's outcome; a fully covered text has none.
  w.submit(request(1, 3, 40, "a person jumps up and down"));
  w.submit(request(1, 3, 40, "a man walks forward"));
  const auto out = take(w, 2);
  ASSERT_EQ(out.size(), 2u);
  ASSERT_TRUE(out[0].ok) << out[0].error;
  ASSERT_EQ(out[0].untrained.size(), 1u);
  EXPECT_EQ(out[0].untrained[0].word, "jump");
  EXPECT_TRUE(out[1].coverage_known);
  EXPECT_TRUE(out[1].untrained.empty());
}


// ---- timelines ------------------------------------------------------------------------------------

std::string file_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The viewer's rows for a walk (drawn length), a wave of 2.4 s and a kick of 40 frames.
app::TimelineRows three_rows() {
  app::TimelineRows rows;
  rows.row(0).text = "a man walks forward";
  rows.insert(1);
  rows.row(1).text = "a person waves with the right hand";
  rows.row(1).length = app::RowLength::Seconds;
  rows.row(1).seconds = 2.4;
  rows.insert(2);
  rows.row(2).text = "a person kicks with his left leg";
  rows.row(2).length = app::RowLength::Frames;
  rows.row(2).frames = 40;
  return rows;
}

GenerationRequest timeline_of(const app::TimelineRows& rows, int n, std::uint64_t seed) {
  const timeline::TimelineRequest tr = app::timeline_request(rows, n, seed);
  GenerationRequest r;
  r.num_samples = tr.num_samples;
  r.seed = tr.seed;
  r.timeline = tr.segments;
  return r;
}

TEST_F(GenerationWorkerTest, BadTimelinesComeBackAsMessages) {
  auto w = worker();
  app::TimelineRows rows = three_rows();
  rows.row(1).seconds = 30.0;  // 600 frames
  w->submit(timeline_of(rows, 1, 1));
  rows = three_rows();
  rows.row(2).text = "   ";
  w->submit(timeline_of(rows, 1, 1));
  w->submit(timeline_of(three_rows(), 65, 1));
  const auto out = take(*w, 3);
  ASSERT_EQ(out.size(), 3u);
  for (const auto& o : out) {
    EXPECT_FALSE(o.ok);
    EXPECT_FALSE(o.timeline);
  }
  EXPECT_NE(out[0].error.find("row 2"), std::string::npos) << out[0].error;
  EXPECT_NE(out[0].error.find("outside 4..196 frames"), std::string::npos) << out[0].error;
  EXPECT_NE(out[1].error.find("row 3"), std::string::npos) << out[1].error;
  EXPECT_NE(out[2].error.find("65 samples"), std::string::npos) << out[2].error;
}

TEST_F(GenerationWorkerTest, TimelineEqualsTimelineGenerateAndReproducesBySeed) {
  auto w = worker();
  const app::TimelineRows rows = three_rows();
  const std::uint64_t a = w->submit(timeline_of(rows, 2, 42));
  w->submit(timeline_of(rows, 2, 43));
  w->submit(timeline_of(rows, 2, 42));
  const auto out = take(*w, 3);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].id, a);
  for (const auto& o : out) {
    ASSERT_TRUE(o.ok) << o.error;
    ASSERT_TRUE(o.timeline);
    EXPECT_TRUE(o.result.samples.empty());  // a timeline's result is o.timeline
  }
  const timeline::TimelineResult& r = *out[0].timeline;
  ASSERT_EQ(r.samples.size(), 2u);
  ASSERT_EQ(r.texts.size(), 3u);
  EXPECT_EQ(r.texts[1].text, "a person waves with the right hand");
  for (const auto& s : r.samples) {
    ASSERT_EQ(s.segments.size(), 3u);
    EXPECT_TRUE(s.segments[0].length_sampled);
    EXPECT_EQ(s.segments[1].frames, 48);  // 2.4 s at 20 fps
    EXPECT_EQ(s.segments[2].frames, 40);
    EXPECT_EQ(s.segments[1].start_frame, s.segments[0].frames);
    EXPECT_EQ(s.frames, s.joints.num_frames);
    EXPECT_EQ(app::segment_at(s.segments, s.segments[2].start_frame), 2);
  }
  EXPECT_EQ(out[0].timeline->samples[1].joints.positions, out[2].timeline->samples[1].joints.positions);
  EXPECT_NE(out[0].timeline->samples[1].joints.positions, out[1].timeline->samples[1].joints.positions);
  // The function `t2m sample --timeline` calls, on a sampler of its own: the same motions, bit for bit.
  sampler::SamplerOptions so;
  so.threads = 2;  // as the worker's (the JSON records the count)
  sampler::Sampler direct(bundle::load_bundle(dir_), so);
  const timeline::TimelineResult d = timeline::generate(direct.pipeline(), app::timeline_request(rows, 2, 42));
  ASSERT_EQ(d.samples.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(d.samples[k].features.values, r.samples[k].features.values) << "sample " << k;
    EXPECT_EQ(d.samples[k].joints.positions, r.samples[k].joints.positions) << "sample " << k;
    for (std::size_t j = 0; j < 3; ++j) {
      EXPECT_EQ(d.samples[k].segments[j].start_frame, r.samples[k].segments[j].start_frame);
      EXPECT_EQ(d.samples[k].segments[j].attention, r.samples[k].segments[j].attention);
    }
  }
}

TEST_F(GenerationWorkerTest, CancelDropsTimelinesAsItDropsPrompts) {
  auto w = worker();
  ASSERT_TRUE(w->wait_idle(kTimeout));
  app::TimelineRows rows = three_rows();
  rows.row(0).length = app::RowLength::Frames;
  rows.row(0).frames = 196;
  for (int i = 0; i < 4; ++i) w->submit(timeline_of(rows, 8, static_cast<std::uint64_t>(i)));
  w->cancel();
  ASSERT_TRUE(w->wait_idle(kTimeout));
  EXPECT_FALSE(w->poll());
  const std::uint64_t id = w->submit(timeline_of(three_rows(), 1, 5));
  const auto out = take(*w, 1);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].id, id);
  EXPECT_TRUE(out[0].ok && out[0].timeline) << out[0].error;
}

TEST_F(GenerationWorkerTest, ViewerTimelineIsTheCliTimelineBitForBit) {
#ifndef T2M_CLI
  GTEST_SKIP() << "t2m is not part of this build";
#else
  if (::access(T2M_CLI, X_OK) != 0) GTEST_SKIP() << "t2m is not built at " << T2M_CLI;
  const app::TimelineRows rows = three_rows();
  constexpr std::uint64_t kSeed = 2024;
  // The CLI from the timeline file the viewer's export writes for these rows.
  const fs::path file = tmp_.path / "timeline.txt";
  write_file_atomic(file, app::timeline_file_text(app::timeline_request(rows, 2, kSeed).segments));
  const fs::path cli = tmp_.path / "cli", viewer = tmp_.path / "viewer";
  fs::create_directories(viewer);
  const std::string cmd = std::string("'") + T2M_CLI + "' sample --timeline '" + file.string() + "' --bundle '" +
                          dir_.string() + "' -n 2 --seed " + std::to_string(kSeed) + " --threads 2 --out '" +
                          cli.string() + "' >'" + (tmp_.path / "cli.log").string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << file_bytes(tmp_.path / "cli.log");
  // The viewer: its rows through the worker, written by the export's writer.
  auto w = worker();
  w->submit(timeline_of(rows, 2, kSeed));
  const auto out = take(*w, 1);
  ASSERT_EQ(out.size(), 1u);
  ASSERT_TRUE(out[0].ok && out[0].timeline) << out[0].error;
  for (std::size_t k = 0; k < 2; ++k) {
    app::TimelineExport where;
    where.dir = viewer;
    where.stem = "timeline_0" + std::to_string(k);
    where.source = file;
    where.seed = kSeed;
    where.bundle = w->bundle_dir();
    app::write_timeline_files(where, app::timeline_request(rows, 2, kSeed), *out[0].timeline, k);
    for (const char* suffix : {"_features.npy", "_joints.npy", ".bvh", ".json"}) {
      const std::string name = where.stem + suffix;
      ASSERT_TRUE(fs::exists(cli / name)) << name;
      EXPECT_EQ(file_bytes(viewer / name), file_bytes(cli / name)) << name << " differs";
    }
  }
#endif
}

}  // namespace
}  // namespace t2m
