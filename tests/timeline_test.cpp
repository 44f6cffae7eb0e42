// model/timeline.h's named transitions (how a timeline's segments meet), on the bundled model
// (assets/default): bad names and option values first, then, for every transition, its promise
// about the segments after a segment (docs/timeline.md: tail_frames), the inertialization's exact
// properties, and continuity at the boundaries (no joint jumps, no snap to rest) for the transitions
// that claim it.
#include "model/timeline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sys/wait.h>
#include <unistd.h>
#include <sstream>

#include <nlohmann/json.hpp>

#include "expect_error.h"
#include "model/bundle.h"
#include "skeleton/features.h"
#include "skeleton/skeleton_def.h"
#include "skeleton/transitions.h"

namespace t2m {
namespace {

namespace fs = std::filesystem;
using generation::Boundary;
using generation::GenerateOptions;
using generation::Item;
using generation::ItemResult;
using generation::LengthSpec;
using generation::Pipeline;
using test::expect_error_with;

const fs::path kBundle = fs::path(T2M_SOURCE_DIR) / "assets" / "default";

// Tokens as the caption tokenizer makes them (no WordNet needed).
const std::vector<std::vector<std::string>> kTokens = {
    {"a/DET", "person/NOUN", "walk/VERB", "forward/ADV"},
    {"a/DET", "person/NOUN", "wave/VERB", "with/ADP", "the/DET", "right/ADJ", "hand/NOUN"},
    {"someone/PRON", "run/VERB", "fast/ADV"},
    {"a/DET", "person/NOUN", "raise/VERB", "both/DET", "hand/NOUN"},
};

class TimelineTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!fs::exists(kBundle / "bundle.json")) return;
    generation::PipelineOptions o;
    o.threads = 1;
    pipeline_ = new Pipeline(bundle::load_bundle(kBundle), o);
    for (std::size_t i = 0; i < kTokens.size(); ++i)
      texts_.push_back(pipeline_->encode_tokens("text " + std::to_string(i), kTokens[i]));
  }
  static void TearDownTestSuite() {
    delete pipeline_;
    pipeline_ = nullptr;
    texts_.clear();
  }
  void SetUp() override {
    if (pipeline_ == nullptr) GTEST_SKIP() << "the bundled model assets/default is missing";
  }
  static Item item(std::uint64_t seed, int k, const std::vector<int>& texts, const std::vector<int>& frames) {
    Item it;
    it.seed = seed;
    it.sample = k;
    for (std::size_t j = 0; j < texts.size(); ++j)
      it.segments.push_back({texts[j], LengthSpec{static_cast<double>(frames[j]), false}, "line " + std::to_string(j + 1)});
    return it;
  }
  static Pipeline* pipeline_;
  static std::vector<generation::TextInput> texts_;
};
Pipeline* TimelineTest::pipeline_ = nullptr;
std::vector<generation::TextInput> TimelineTest::texts_;

// ---- bad input -------------------------------------------------------------------------------------

TEST_F(TimelineTest, UnknownTransitionNamesEveryOne) {
  std::string names;
  for (const timeline::Transition& t : timeline::transitions()) names += std::string(names.empty() ? "" : ", ") + t.name;
  expect_error_with([] { timeline::transition_by_name("blend"); }, {"--transition", "\"blend\" is not a transition", names});
  expect_error_with([] { timeline::transition_by_name(""); }, {"\"\" is not a transition"});
  expect_error_with([] { timeline::transition_by_name("Inertialize"); }, {"is not a transition"});  // names are exact
  timeline::TimelineRequest r;
  r.segments = {{"a person walks", LengthSpec{40, false}, "tl.txt: line 1"}};
  r.transition = "fade";
  expect_error_with([&] { timeline::generate(*pipeline_, r); }, {"\"fade\" is not a transition"});
}

TEST_F(TimelineTest, BadTransitionOptions) {
  const std::vector<Item> one = {item(1, 0, {0, 1}, {40, 40})};
  struct Case {
    const char* what;
    GenerateOptions o;
    std::vector<std::string> message;
  };
  std::vector<Case> cases;
  auto restart = [] {
    GenerateOptions o;
    o.boundary = Boundary::kRestart;
    return o;
  };
  cases.push_back({"lead-in not a multiple of 4", restart(), {"lead-in", "6 frames", "multiple of 4"}});
  cases.back().o.lead_in_frames = 6;
  cases.push_back({"negative lead-in", restart(), {"lead-in", "-4 frames"}});
  cases.back().o.lead_in_frames = -4;
  cases.push_back({"inertialization not a multiple of 4", restart(), {"inertialization", "multiple of 4"}});
  cases.back().o.inertialize_frames = 10;
  cases.push_back({"inertialization too long", restart(), {"inertialization", "up to 98"}});
  cases.back().o.inertialize_frames = 100;
  cases.push_back({"negative smoothing", restart(), {"smoothing", "-1 frames", "0 up to 98"}});
  cases.back().o.smooth_frames = -1;
  cases.push_back({"smoothing too long", restart(), {"smoothing", "99 frames"}});
  cases.back().o.smooth_frames = 99;
  cases.push_back({"smoothing on the carry-over", {}, {"needs the restart boundary"}});
  cases.back().o.smooth_frames = 16;
  cases.push_back({"negative smoothing sigma", restart(), {"smoothing sigma", "0 (none) up to 4"}});
  cases.back().o.smooth_sigma = -0.5;
  cases.push_back({"smoothing sigma too wide", restart(), {"smoothing sigma", "up to 4"}});
  cases.back().o.smooth_sigma = 4.5;
  cases.push_back({"smoothing sigma not a number", restart(), {"smoothing sigma"}});
  cases.back().o.smooth_sigma = std::nan("");
  cases.push_back({"cross-fade and inertialization", restart(), {"inertialization", "not both"}});
  cases.back().o.crossfade_frames = 8;
  cases.back().o.inertialize_frames = 8;
  cases.push_back({"cross-fade on the carry-over", {}, {"boundary", "needs the restart boundary"}});
  cases.back().o.crossfade_frames = 8;
  cases.push_back({"inertialization on the code carry-over", {}, {"needs the restart boundary"}});
  cases.back().o.boundary = Boundary::kCarryCode;
  cases.back().o.inertialize_frames = 16;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    expect_error_with([&] { pipeline_->generate(texts_, one, c.o); }, c.message);
  }
}

// ---- the table -------------------------------------------------------------------------------------

TEST_F(TimelineTest, TheTransitionsTable) {
  const auto& all = timeline::transitions();
  ASSERT_FALSE(all.empty());
  EXPECT_STREQ(all.front().name, timeline::kDefaultTransition);
  EXPECT_EQ(timeline::TimelineRequest{}.transition, timeline::kDefaultTransition);
  std::set<std::string> names;
  const std::string help = timeline::transition_help();
  for (const timeline::Transition& t : all) {
    EXPECT_TRUE(names.insert(t.name).second) << t.name;
    EXPECT_EQ(&timeline::transition_by_name(t.name), &t);
    EXPECT_NE(help.find(t.name), std::string::npos) << t.name;
    const GenerateOptions o = timeline::transition_options(t);
    EXPECT_EQ(o.boundary, t.boundary);
    EXPECT_EQ(o.crossfade_frames, t.crossfade_frames);
    EXPECT_EQ(o.lead_in_frames, t.lead_in_frames);
    EXPECT_EQ(o.inertialize_frames, t.inertialize_frames);
    EXPECT_EQ(o.smooth_frames, t.smooth_frames);
    EXPECT_EQ(o.smooth_sigma, t.smooth_sigma);
    // Only a cross-fade changes the frames before a boundary, exactly those it blends.
    EXPECT_EQ(t.tail_frames, t.crossfade_frames) << t.name;
  }
}

// ---- the promise about the segments after ------------------------------------------------------------

// For every transition: a timeline cut after segment n has the same frames, bit for bit, as the
// whole timeline up to segment n's last tail_frames (every frame for all but the cross-fades), the
// same lengths and attention; with a cross-fade those last frames do change.
TEST_F(TimelineTest, EachTransitionKeepsItsPromiseAboutLaterSegments) {
  const std::vector<int> texts = {0, 1, 2}, frames = {48, 40, 56};
  for (const timeline::Transition& t : timeline::transitions()) {
    SCOPED_TRACE(t.name);
    GenerateOptions o = timeline::transition_options(t);
    o.normalised = true;
    const ItemResult all = pipeline_->generate(texts_, {item(5, 2, texts, frames)}, o)[0];
    ASSERT_EQ(all.frames, 48 + 40 + 56);
    const std::size_t dim = static_cast<std::size_t>(all.features.dim);
    for (std::size_t n = 1; n < texts.size(); ++n) {
      const std::vector<int> tn(texts.begin(), texts.begin() + static_cast<std::ptrdiff_t>(n));
      const std::vector<int> fn(frames.begin(), frames.begin() + static_cast<std::ptrdiff_t>(n));
      const ItemResult cut = pipeline_->generate(texts_, {item(5, 2, tn, fn)}, o)[0];
      ASSERT_EQ(cut.segments.size(), n);
      const int kept = cut.frames - t.tail_frames;
      auto same = [&](const std::vector<float>& a, const std::vector<float>& b, int first, int last) {
        return std::equal(a.begin() + static_cast<std::ptrdiff_t>(first * dim), a.begin() + static_cast<std::ptrdiff_t>(last * dim),
                          b.begin() + static_cast<std::ptrdiff_t>(first * dim));
      };
      EXPECT_TRUE(same(cut.features.values, all.features.values, 0, kept)) << n << " segments";
      EXPECT_TRUE(same(cut.normalised, all.normalised, 0, kept)) << n << " segments";
      if (t.tail_frames > 0)
        EXPECT_FALSE(same(cut.features.values, all.features.values, kept, cut.frames)) << n << " segments";
      for (std::size_t j = 0; j < n; ++j) {
        EXPECT_EQ(cut.segments[j].frames, all.segments[j].frames);
        EXPECT_EQ(cut.segments[j].start_frame, all.segments[j].start_frame);
        EXPECT_EQ(cut.segments[j].attention, all.segments[j].attention);
      }
    }
  }
}

// ---- inertialization ----------------------------------------------------------------------------------

// The naive concatenation with an offset on the new segment's first 16 frames: the previous segment
// untouched, the first new frame where the previous end extrapolates (value + velocity, each
// channel), the offset gone from frame 16 on. With a lead-in the segment's own frames are its
// later ones, generated from a longer run.
TEST_F(TimelineTest, InertializationOnlyOffsetsTheNewSegmentsFirstFrames) {
  GenerateOptions naive, inert;
  naive.boundary = inert.boundary = Boundary::kRestart;
  naive.normalised = inert.normalised = true;
  inert.inertialize_frames = 16;
  const Item it = item(9, 0, {0, 3}, {40, 48});
  const ItemResult n = pipeline_->generate(texts_, {it}, naive)[0], i = pipeline_->generate(texts_, {it}, inert)[0];
  ASSERT_EQ(n.frames, 88);
  ASSERT_EQ(i.frames, 88);
  const std::size_t dim = static_cast<std::size_t>(n.features.dim);
  const auto& a = n.normalised;
  const auto& b = i.normalised;
  EXPECT_TRUE(std::equal(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(40 * dim), b.begin()));
  EXPECT_TRUE(std::equal(a.begin() + static_cast<std::ptrdiff_t>(56 * dim), a.end(), b.begin() + static_cast<std::ptrdiff_t>(56 * dim)));
  double worst = 0.0, moved = 0.0;
  for (std::size_t c = 0; c < dim; ++c) {
    const double want = 2.0 * b[39 * dim + c] - b[38 * dim + c];
    worst = std::max(worst, std::abs(b[40 * dim + c] - want));
    moved = std::max(moved, std::abs(double(b[40 * dim + c]) - a[40 * dim + c]));
  }
  EXPECT_LT(worst, 1e-4);
  EXPECT_GT(moved, 0.1);  // the naive boundary jumps, in normalised units
  GenerateOptions lead = inert;
  lead.lead_in_frames = 8;
  const ItemResult l = pipeline_->generate(texts_, {it}, lead)[0];
  ASSERT_EQ(l.frames, 88);
  EXPECT_EQ(l.segments[1].start_frame, 40);
  EXPECT_EQ(l.segments[1].codes, 12);
  EXPECT_TRUE(std::equal(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(40 * dim), l.normalised.begin()));
  EXPECT_FALSE(std::equal(a.begin() + static_cast<std::ptrdiff_t>(56 * dim), a.end(), l.normalised.begin() + static_cast<std::ptrdiff_t>(56 * dim)));
  // A lead-in that would pass 196 frames is cut short rather than refused.
  const ItemResult longest = pipeline_->generate(texts_, {item(9, 0, {0, 3}, {40, 196})}, lead)[0];
  EXPECT_EQ(longest.frames, 236);
}

// Restarted segments, inertialized over 8 frames, with the normalised features kept.
GenerateOptions inertialized_8() {
  GenerateOptions o;
  o.boundary = Boundary::kRestart;
  o.normalised = true;
  o.inertialize_frames = 8;
  return o;
}

// The sum of |third differences| of normalised features (frames x dim) over frames from .. to - 1.
double feature_jerk(const std::vector<float>& m, std::size_t dim, std::size_t from, std::size_t to) {
  double sum = 0.0;
  for (std::size_t t = from; t + 3 < to; ++t)
    for (std::size_t c = 0; c < dim; ++c)
      sum += std::abs(m[(t + 3) * dim + c] - 3.0 * m[(t + 2) * dim + c] + 3.0 * m[(t + 1) * dim + c] - m[t * dim + c]);
  return sum;
}

// The smoothing changes only the new segment's first 32 frames, lowers their jerk (the sum of
// |third differences| of the normalised features there), and leaves everything before the boundary
// and from frame 32 after it as the inertialization made it.
TEST_F(TimelineTest, SmoothingOnlyTouchesTheNewSegmentsFirstFrames) {
  const GenerateOptions inert = inertialized_8();
  GenerateOptions smooth = inertialized_8();
  smooth.smooth_frames = 32;
  const Item it = item(11, 1, {2, 1}, {40, 64});
  const ItemResult a = pipeline_->generate(texts_, {it}, inert)[0], b = pipeline_->generate(texts_, {it}, smooth)[0];
  ASSERT_EQ(a.frames, 104);
  const std::size_t dim = static_cast<std::size_t>(a.features.dim);
  const auto& x = a.normalised;
  const auto& y = b.normalised;
  EXPECT_TRUE(std::equal(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(40 * dim), y.begin()));
  EXPECT_TRUE(std::equal(x.begin() + static_cast<std::ptrdiff_t>(72 * dim), x.end(), y.begin() + static_cast<std::ptrdiff_t>(72 * dim)));
  EXPECT_FALSE(std::equal(x.begin() + static_cast<std::ptrdiff_t>(40 * dim), x.begin() + static_cast<std::ptrdiff_t>(72 * dim),
                          y.begin() + static_cast<std::ptrdiff_t>(40 * dim)));
  EXPECT_LT(feature_jerk(y, dim, 40, 72), 0.7 * feature_jerk(x, dim, 40, 72));
}

// smooth_sigma smooths every frame of every segment, the first too: the third differences of the
// normalised features fall in each segment, and segment j's frames are those of the timeline cut
// after it (the Gaussian never reads past its own segment's end).
TEST_F(TimelineTest, SmoothingAllFramesStaysWithinEachSegment) {
  const GenerateOptions plain = inertialized_8();
  GenerateOptions smooth = inertialized_8();
  smooth.smooth_sigma = 1.0;
  const Item three = item(12, 2, {0, 2, 1}, {40, 48, 64}), two = item(12, 2, {0, 2}, {40, 48});
  const ItemResult a = pipeline_->generate(texts_, {three}, plain)[0];
  const ItemResult b = pipeline_->generate(texts_, {three}, smooth)[0];
  const ItemResult cut = pipeline_->generate(texts_, {two}, smooth)[0];
  ASSERT_EQ(b.frames, 152);
  const std::size_t dim = static_cast<std::size_t>(a.features.dim);
  EXPECT_TRUE(std::equal(cut.normalised.begin(), cut.normalised.end(), b.normalised.begin()));
  for (const auto& [from, to] : {std::pair<std::size_t, std::size_t>{0, 40}, {40, 88}, {88, 152}, {0, 152}}) {
    SCOPED_TRACE(std::to_string(from) + ".." + std::to_string(to));
    EXPECT_LT(feature_jerk(b.normalised, dim, from, to), 0.6 * feature_jerk(a.normalised, dim, from, to));
  }
}

// ---- continuity ----------------------------------------------------------------------------------------

// Timelines of four sentences, 4 samples each, against the real clips' 99th percentiles
// (docs/timeline.md): 0.163 m of frame-to-frame motion at the pelvis (the smallest of any joint,
// so stricter than the per-joint limits) and 0.076 m of pose change. A boundary jumps when a joint
// moves across it more than that limit and more than 1.25 times its own step on the frame before
// (the previous segment's own speed: a wave's wrist may move 0.3 m a frame); the inertialization
// continues that velocity, so no kind of it jumps or snaps towards the rest pose. The
// naive concatenation does jump (so the check bites).
TEST_F(TimelineTest, InertializedBoundariesNeitherJumpNorSnapToRest) {
  const SkeletonDef& skeleton = skeleton_by_name(pipeline_->bundle().info.skeleton);
  FrameStepLimits limits;
  limits.joint.assign(static_cast<std::size_t>(skeleton.num_joints), 0.163);
  limits.pose = 0.076;
  FeatureMotion mean_pose(1, pipeline_->bundle().info.feature_dim);
  mean_pose.values = pipeline_->bundle().mean;
  RecoverFromRicJob rest_job;
  rest_job.features = &mean_pose;
  rest_job.skeleton = &skeleton;
  const JointMotion rest_motion = rest_job.run();
  const std::vector<glm::vec3> rest = pose_in_body_frame(rest_motion, 0, skeleton);
  std::vector<Item> items;
  const std::vector<std::vector<int>> orders = {{0, 1, 2}, {2, 3, 0}, {1, 0, 3}};
  for (std::size_t o = 0; o < orders.size(); ++o)
    for (int k = 0; k < 4; ++k) items.push_back(item(20 + o, k, orders[o], {48, 56, 40}));
  struct Count {
    int boundaries = 0, jumps = 0, snaps = 0;
    double worst = 0.0;  // the largest step across a boundary over max(limit, 1.25 x the step before)
  };
  auto count = [&](const char* name) {
    Count n;
    for (const ItemResult& r : pipeline_->generate(texts_, items, timeline::transition_options(timeline::transition_by_name(name)))) {
      BoundaryContinuityJob c;
      c.joints = &r.joints;
      c.limits = &limits;
      c.rest_pose = &rest;
      c.skeleton = &skeleton;
      c.source = name;
      for (std::size_t j = 1; j < r.segments.size(); ++j) c.boundaries.push_back(r.segments[j].start_frame);
      for (const BoundaryCheck& b : c.run()) {
        ++n.boundaries;
        n.snaps += b.snap;
        double worst = 0.0;
        for (int j = 0; j < skeleton.num_joints; ++j) {
          const double across = glm::length(r.joints.at(b.boundary, j) - r.joints.at(b.boundary - 1, j));
          const double before = glm::length(r.joints.at(b.boundary - 1, j) - r.joints.at(b.boundary - 2, j));
          worst = std::max(worst, across / std::max(limits.joint[static_cast<std::size_t>(j)], 1.25 * before));
        }
        n.jumps += worst > 1.0;
        n.worst = std::max(n.worst, worst);
      }
    }
    return n;
  };
  for (const char* name : {"inertialize-smooth", "inertialize-smooth-start", "inertialize", "inertialize-lead"}) {
    const Count n = count(name);
    EXPECT_EQ(n.boundaries, 24) << name;
    EXPECT_EQ(n.jumps, 0) << name << ": worst step " << n.worst << " of its limit";
    EXPECT_EQ(n.snaps, 0) << name;
  }
  const Count naive = count("naive");
  EXPECT_GT(naive.jumps, 0) << "the naive concatenation: worst step " << naive.worst << " of its limit";
}

// ---- the command line -------------------------------------------------------------------------------

#ifdef T2M_CLI
struct CliRun {
  int code = -1;
  std::string out;
};

CliRun run_cli(const std::string& args, const fs::path& dir) {
  const fs::path log = dir / "log.txt";
  const int status = std::system((std::string(T2M_CLI) + " " + args + " >" + log.string() + " 2>&1").c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, ss.str()};
}

// `t2m sample|render --timeline FILE --transition NAME`: an unknown name or --transition without a
// timeline is an error before the model loads (exit 1, nothing written); a known one is recorded in
// each sample's JSON with its promise about the next segment.
TEST_F(TimelineTest, TheTransitionOnTheCommandLine) {
  const fs::path dir = fs::temp_directory_path() / ("t2m_timeline_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path file = dir / "tl.txt";
  std::ofstream(file) << "a person walks forward#40\na person waves with the right hand#40\n";
  const std::string bundle = " --bundle " + kBundle.string();
  CliRun r = run_cli("sample --timeline " + file.string() + " --transition blend --out " + (dir / "a").string() + bundle, dir);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("t2m: error: --transition: \"blend\" is not a transition: give one of inertialize"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "a" / "timeline_00.json"));
  r = run_cli("sample --text 'a person walks' --transition naive --out " + (dir / "b").string() + bundle, dir);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("--transition: only with --timeline"), std::string::npos) << r.out;
  r = run_cli("render --timeline " + file.string() + " --transition Naive --out " + (dir / "f.png").string() + bundle, dir);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("\"Naive\" is not a transition"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "f.png"));
  if (!fs::exists("/usr/share/wordnet")) GTEST_SKIP() << "WordNet (wordnet-base) is not installed: sample tokenises";
  for (const char* name : {"crossfade"}) {
    const fs::path out = dir / name;
    r = run_cli("sample --timeline " + file.string() + " --transition " + std::string(name) + " --threads 1 --format npy --out " +
                    out.string() + bundle,
                dir);
    ASSERT_EQ(r.code, 0) << r.out;
    std::ifstream in(out / "timeline_00.json");
    const nlohmann::json j = nlohmann::json::parse(in);
    EXPECT_EQ(j.at("transition"), name);
    EXPECT_EQ(j.at("boundary"), "restart");
    EXPECT_EQ(j.at("tail_frames_depending_on_next"), timeline::transition_by_name(name).tail_frames);
  }
  // The default when none is given.
  r = run_cli("sample --timeline " + file.string() + " --threads 1 --format npy --out " + (dir / "d").string() + bundle, dir);
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream in(dir / "d" / "timeline_00.json");
  EXPECT_EQ(nlohmann::json::parse(in).at("transition"), timeline::kDefaultTransition);
  fs::remove_all(dir);
}
#endif

}  // namespace
}  // namespace t2m
