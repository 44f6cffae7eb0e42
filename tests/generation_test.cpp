// model/generation.h, the one generation pipeline, on the fixture bundle (seeded official networks at
// small sizes): bad items first, then that an item's motion is a function of its own inputs only
// (other items, texts, timelines, batch cuts, order, thread count: bit for bit in fp32, fp16, int8),
// that Sampler::sample, the viewer's worker and `t2m eval`'s generator source make the same motions
// for a seed bit for bit, and the timeline's promises (segment j does not depend on later segments,
// boundaries, the noise seam over segments, the naive baseline and its cross-fade).
#include "model/generation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <unistd.h>
#include <thread>

#include "app/generation_worker.h"
#include "bundle_fixture.h"
#include "expect_error.h"
#include "model/batched_gemv.h"
#include "model/evaluation.h"
#include "model/safetensors_torch.h"
#include "model/t2m_nets.h"
#include "model/runtime/system_info.h"
#include "model/sampler.h"
#include "model/runtime/thread_pool.h"
#include "model/text/word_vectorizer.h"
#include "model/timeline.h"
#include "skeleton/error.h"

namespace t2m {
namespace {

namespace fs = std::filesystem;
using generation::Boundary;
using generation::GenerateOptions;
using generation::Item;
using generation::ItemResult;
using generation::LengthSpec;
using generation::Pipeline;
using generation::Precision;
using generation::Segment;
using generation::TextInput;
using test::expect_error_with;

const char* kText = "a person walks forward and turns left";
const std::vector<std::string> kTokensA = {"a/DET", "person/NOUN", "walk/VERB", "forward/ADV", "and/CCONJ",
                                           "turn/VERB", "left/ADV"};
const std::vector<std::string> kTokensB = {"a/DET", "man/NOUN", "kick/VERB"};
const std::vector<std::string> kTokensC = {"the/DET", "person/NOUN", "wave/VERB", "his/PRON", "hand/NOUN"};

bool wordnet() { return fs::exists("/usr/share/wordnet"); }

Segment seg(int text, std::optional<LengthSpec> length = std::nullopt, std::string source = "--length") {
  return Segment{text, length, std::move(source)};
}

class GenerationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    T2M_REQUIRE_FIXTURE_BUNDLE();
    auto fb = test::make_fixture_contents();
    dir_ = tmp_.path / "b";
    bundle::write_bundle(dir_, fb->contents);
    p_ = make(1, Precision::kAuto);
    texts_ = {p_->encode_tokens("a person walks forward and turns left", kTokensA),
              p_->encode_tokens("a man kicks", kTokensB), p_->encode_tokens("the person waves his hand", kTokensC)};
  }
  std::unique_ptr<Pipeline> make(int threads, Precision precision) const {
    generation::PipelineOptions o;
    o.threads = threads;
    o.precision = precision;
    return std::make_unique<Pipeline>(bundle::load_bundle(dir_), o);
  }
  static Item item(std::uint64_t seed, int k, std::vector<Segment> segments) {
    Item i;
    i.seed = seed;
    i.sample = k;
    i.segments = std::move(segments);
    return i;
  }
  test::TempDir tmp_;
  fs::path dir_;
  std::unique_ptr<Pipeline> p_;
  std::vector<TextInput> texts_;
};

void expect_same(const ItemResult& a, const ItemResult& b, const std::string& what) {
  ASSERT_EQ(a.frames, b.frames) << what;
  EXPECT_EQ(a.features.values, b.features.values) << what;
  EXPECT_EQ(a.joints.positions, b.joints.positions) << what;
  ASSERT_EQ(a.segments.size(), b.segments.size()) << what;
  for (std::size_t j = 0; j < a.segments.size(); ++j) {
    EXPECT_EQ(a.segments[j].frames, b.segments[j].frames) << what << " segment " << j;
    EXPECT_EQ(a.segments[j].start_frame, b.segments[j].start_frame) << what << " segment " << j;
    EXPECT_EQ(a.segments[j].attention, b.segments[j].attention) << what << " segment " << j;
  }
}

// ---- bad input -------------------------------------------------------------------------------------

// The tokenizer is made beside the networks; without WordNet the pipeline still builds, takes
// tokens, and encode() names the missing folder, every time it is asked.
TEST_F(GenerationTest, WithoutWordNetOnlyEncodeFailsAndSaysWhy) {
  generation::PipelineOptions o;
  o.threads = 2;
  o.wordnet_dir = (tmp_.path / "no_wordnet").string();
  Pipeline p(bundle::load_bundle(dir_), o);
  const TextInput in = p.encode_tokens("a man kicks", kTokensB);
  EXPECT_EQ(in.cap_len, texts_[1].cap_len);
  EXPECT_EQ(in.word_emb, texts_[1].word_emb);
  for (int attempt = 0; attempt < 2; ++attempt)
    expect_error_with([&] { p.encode("a man kicks", "prompt"); }, {"no_wordnet", "WordNet"});
}

TEST_F(GenerationTest, BadItems) {
  expect_error_with([&] { p_->generate(texts_, {item(1, 0, {})}); }, {"item 0 has no segment"});
  expect_error_with([&] { p_->generate(texts_, {item(1, 0, {{3, std::nullopt, "tl.txt: line 4"}})}); },
                    {"tl.txt: line 4", "names text 3 of 3"});
  expect_error_with([&] { p_->generate(texts_, {item(1, 0, {{0, LengthSpec{300, false}, "tl.txt: line 2"}})}); },
                    {"tl.txt: line 2: 300 frames is outside 4..196 frames"});
  expect_error_with([&] { p_->generate(texts_, {item(1, 0, {{0, LengthSpec{0.1, true}, "tl.txt: line 1"}})}); },
                    {"tl.txt: line 1: 0.1 s = 2 frames is outside"});
  expect_error_with([&] { p_->generate({TextInput{}}, {item(1, 0, {seg(0, LengthSpec{40, false})})}); },
                    {"not encoded for this bundle"});
  GenerateOptions o;
  o.batch = 0;
  expect_error_with([&] { p_->generate(texts_, {item(1, 0, {seg(0)})}, o); }, {"generation batch"});
  o = {};
  o.boundary = Boundary::kRestart;
  o.crossfade_frames = 6;
  expect_error_with([&] { p_->generate(texts_, {item(1, 0, {seg(0)})}, o); }, {"cross-fade", "multiple of 4"});
  o.crossfade_frames = 8;
  // A cross-fade's lead-in that would pass 196 frames is cut short (no fade there), not refused.
  const ItemResult longest =
      p_->generate(texts_, {item(1, 0, {seg(0, LengthSpec{40, false}), {1, LengthSpec{196, false}, "line 2"}})}, o)[0];
  EXPECT_EQ(longest.frames, 236);
  EXPECT_EQ(longest.segments[1].frames, 196);
  std::vector<Segment> many(generation::kMaxSegments + 1, Segment{0, LengthSpec{4, false}, "tl.txt"});
  expect_error_with([&] { p_->generate(texts_, {item(1, 0, many)}); }, {"65 segments: at most 64"});
  // No item: nothing to do, no error.
  EXPECT_TRUE(p_->generate(texts_, {}).empty());
}

TEST_F(GenerationTest, TimelineRequestsNameTheLine) {
  timeline::TimelineRequest r;
  expect_error_with([&] { timeline::generate(*p_, r); }, {"the timeline has no segment"});
  r.segments = {{"a person walks", LengthSpec{40, false}, "tl.txt: line 1"}};
  r.num_samples = 0;
  expect_error_with([&] { timeline::generate(*p_, r); }, {"0 samples"});
  r.num_samples = 65;
  expect_error_with([&] { timeline::generate(*p_, r); }, {"65 samples"});
  if (!wordnet()) GTEST_SKIP() << "WordNet (wordnet-base) is not installed";
  r.num_samples = 1;
  r.segments = {{"a person walks", LengthSpec{40, false}, "tl.txt: line 1"},
                {"   ", std::nullopt, "tl.txt: line 2"}};
  expect_error_with([&] { timeline::generate(*p_, r); }, {"tl.txt: line 2: the text is empty"});
  r.segments[1] = {"zzzz qqqq", std::nullopt, "tl.txt: line 2"};
  expect_error_with([&] { timeline::generate(*p_, r); }, {"tl.txt: line 2: none of its words"});
  r.segments[1] = {"a man kicks", LengthSpec{9.9, true}, "tl.txt: line 2"};
  expect_error_with([&] { timeline::generate(*p_, r); }, {"tl.txt: line 2: 9.9 s = 198 frames is outside"});
}

// ---- an item depends on its own inputs only ----------------------------------------------------------

TEST_F(GenerationTest, AnItemIsAFunctionOfItsOwnInputsOnly) {
  const std::vector<Item> items = {
      item(5, 0, {seg(0)}),
      item(5, 1, {seg(0)}),
      item(5, 1, {seg(1)}),
      item(7, 2, {seg(2, LengthSpec{44, false})}),
      item(5, 0, {seg(0, LengthSpec{3.2, true}), seg(1), seg(2, LengthSpec{24, false})}),  // a timeline
      item(9, 3, {seg(1), seg(0)}),
  };
  for (Precision precision : {Precision::kFp32, Precision::kFp16, Precision::kInt8}) {
    SCOPED_TRACE(generation::precision_name(precision));
    std::vector<std::vector<ItemResult>> alone(items.size());
    const auto one = make(1, precision);
    for (std::size_t i = 0; i < items.size(); ++i) alone[i] = one->generate(texts_, {items[i]});
    const auto two = make(2, precision);
    GenerateOptions o;
    const std::vector<ItemResult> together = two->generate(texts_, items, o);
    o.batch = 1;
    const std::vector<ItemResult> cut = two->generate(texts_, items, o);
    std::vector<Item> reversed(items.rbegin(), items.rend());
    const std::vector<ItemResult> back = one->generate(texts_, reversed);
    ASSERT_EQ(together.size(), items.size());
    for (std::size_t i = 0; i < items.size(); ++i) {
      const std::string what = "item " + std::to_string(i);
      expect_same(together[i], alone[i][0], what + " together");
      expect_same(cut[i], alone[i][0], what + " batch 1");
      expect_same(back[items.size() - 1 - i], alone[i][0], what + " reversed");
    }
    // Another sample, seed or text is another motion.
    EXPECT_NE(together[0].features.values, together[1].features.values);
    EXPECT_NE(together[1].features.values, together[2].features.values);
  }
}

// ---- threads -------------------------------------------------------------------------------------------

TEST_F(GenerationTest, GenerationKeepsOpenBlasOnOneThread) {
  // OpenBLAS's helper thread, once a product woke it, spins on a core the runtime's threads need: in
  // the viewer (which draws beside the worker) that made generating 2 to 3 times slower.
  if (runtime::blas_config().empty()) GTEST_SKIP() << "the BLAS in this process is not OpenBLAS: nothing to set";
  runtime::set_blas_threads(2);  // as training leaves it
  EXPECT_EQ(runtime::blas_threads(), 2);
  const auto two = make(2, Precision::kAuto);
  const std::vector<ItemResult> r = two->generate(texts_, {item(5, 0, {seg(0, LengthSpec{24, false})})});
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(runtime::blas_threads(), 1);
  (void)two->length_distribution(texts_[0]);
  EXPECT_EQ(runtime::blas_threads(), 1);
  EXPECT_EQ(runtime::threads(), 2);  // the runtime's own pool keeps the pipeline's count
}

// The length estimator's answer for a text asked again (the viewer asks as the text is typed and on
// Generate; Sampler::sample and generate() ask again) is kept: it equals what a fresh pipeline
// computes, for 10 texts asked in turn (more than the 8 kept, so some are asked again after they
// were let go) and for a text encoded anew from its tokens.
TEST_F(GenerationTest, LengthDistributionsAskedAgainAreTheComputedOnes) {
  std::vector<TextInput> texts;
  for (std::size_t n = 1; n <= kTokensA.size(); ++n)
    texts.push_back(p_->encode_tokens("prefix", std::vector<std::string>(kTokensA.begin(), kTokensA.begin() + n)));
  texts.push_back(texts_[1]);
  texts.push_back(texts_[2]);
  std::vector<std::string> bc = kTokensB;
  bc.insert(bc.end(), kTokensC.begin(), kTokensC.end());
  texts.push_back(p_->encode_tokens("b and c", bc));
  ASSERT_EQ(texts.size(), 10u);
  std::vector<std::vector<double>> fresh;
  const auto other = make(1, Precision::kAuto);
  for (const TextInput& t : texts) fresh.push_back(other->length_distribution(t).probabilities);
  for (std::size_t i = 1; i < fresh.size(); ++i) EXPECT_NE(fresh[i], fresh[i - 1]) << "texts " << i - 1 << " and " << i;
  for (int round = 0; round < 3; ++round)
    for (std::size_t i = 0; i < texts.size(); ++i) {
      const std::size_t t = (i * 3 + static_cast<std::size_t>(round)) % texts.size();
      EXPECT_EQ(p_->length_distribution(texts[t]).probabilities, fresh[t]) << "round " << round << " text " << t;
      EXPECT_EQ(p_->length_distribution(texts[t]).probabilities, fresh[t]) << "asked twice, text " << t;
    }
  const TextInput again = p_->encode_tokens("a person walks forward and turns left", kTokensA);
  EXPECT_EQ(p_->length_distribution(again).probabilities, fresh[kTokensA.size() - 1]);
}

// The pipeline runs on the torch-free runtime and its own copy of libtorch's CPU generator; the
// torch modules (nets::T2MGenerator, loaded from the same bundle, drawing from at::CPUGeneratorImpl)
// are the reference: for a seed and a given length, the same codes' frames and attention bit for bit,
// in fp32 and int8, alone and beside another text in one call.
TEST_F(GenerationTest, PipelineEqualsTheTorchModules) {
  // The fixture (dim_z 4: a small draw a step) and the bundled model (dim_z 128: a step's 128 at once).
  for (const fs::path& dir : {dir_, fs::path(T2M_SOURCE_DIR) / "assets" / "default"}) {
    SCOPED_TRACE(dir.string());
    const bundle::Bundle b = bundle::load_bundle(dir);
    nets::T2MNets reference(b.info.network, nets::kGenerator);
    nets::TensorMap tensors;
    for (const auto& view : b.weights->tensors()) {
      const std::string prefix = view.name.substr(0, view.name.find('.'));
      const auto& wanted = bundle::component_prefixes(bundle::Component::Generator);
      if (std::find(wanted.begin(), wanted.end(), prefix) != wanted.end())
        tensors.emplace(view.name, safetensors::to_tensor(view));
    }
    reference.load(tensors, dir.string(), nets::kGenerator);
    reference.eval();
    const std::int64_t dz = b.info.network.dim_z, unit = b.info.unit_length;
    for (Precision precision : {Precision::kFp32, Precision::kInt8}) {
      SCOPED_TRACE(generation::precision_name(precision));
      reference.generator->set_step_precision(precision == Precision::kFp32 ? nets::StepPrecision::kFp32
                                                                           : nets::StepPrecision::kInt8);
      generation::PipelineOptions po;
      po.threads = 2;
      po.precision = precision;
      Pipeline pipeline(bundle::load_bundle(dir), po);
      const std::vector<TextInput> texts = {pipeline.encode_tokens(kText, kTokensA),
                                            pipeline.encode_tokens("a man kicks", kTokensB)};
      GenerateOptions o;
      o.normalised = true;
      for (const auto& [frames, seed] : {std::pair{24, 3ull}, std::pair{64, 11ull}, std::pair{196, 5ull}}) {
        SCOPED_TRACE("frames " + std::to_string(frames));
        const std::vector<ItemResult> made = pipeline.generate(
            texts, {item(seed, 1, {seg(0, LengthSpec{frames, false})}), item(seed, 2, {seg(1, LengthSpec{40, false})})}, o);
        torch::NoGradGuard no_grad;
        at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(generation::sample_seed(seed, 1));
        const std::int64_t codes = frames / unit;
        // The pipeline's draws: a (codes, dz) tensor at once when dz is a multiple of 16 (the same
        // numbers as a row at a time), else one (dz) draw a step.
        std::vector<torch::Tensor> rows;
        if (dz % 16 == 0) rows.push_back(torch::randn({codes, dz}, gen, torch::kFloat32));
        for (std::int64_t i = 0; dz % 16 != 0 && i < codes; ++i) rows.push_back(torch::randn({1, dz}, gen, torch::kFloat32));
        const torch::Tensor eps = torch::cat(rows, 0);
        const TextInput& t = texts[0];
        nets::Conditions c;
        c.word_embs = torch::from_blob(const_cast<float*>(t.word_emb.data()), {1, 22, b.info.network.dim_word}).clone();
        c.pos_ohot = torch::from_blob(const_cast<float*>(t.pos_ohot.data()), {1, 22, b.info.network.dim_pos_ohot}).clone();
        c.cap_lens = torch::tensor({static_cast<std::int64_t>(t.cap_len)});
        c.text_of = {0};
        c.codes = {codes};
        const nets::Generation g = reference.generator->generate(
            c, [&](std::int64_t step, torch::IntArrayRef) { return eps[step].view({1, dz}); });
        const torch::Tensor motion = reference.generator->decode_each(g.codes, {codes})[0].contiguous();
        EXPECT_EQ(made[0].normalised, std::vector<float>(motion.data_ptr<float>(), motion.data_ptr<float>() + motion.numel()));
        const torch::Tensor att = g.att_weights[0].narrow(0, 0, t.cap_len).t().contiguous();
        EXPECT_EQ(made[0].segments[0].attention,
                  std::vector<float>(att.data_ptr<float>(), att.data_ptr<float>() + att.numel()));
      }
    }
  }
}

// ---- the same motions for sample, the worker and eval ---------------------------------------------------

TEST_F(GenerationTest, SamplerWorkerAndEvalMakeTheSameMotions) {
  const auto b = bundle::load_bundle(dir_);
  sampler::SamplerOptions so;
  so.threads = 1;
  sampler::Sampler s(b, so);
  sampler::SampleRequest rq;
  rq.text = kText;
  if (!wordnet()) rq.tokens = kTokensA;  // else through the tokenizer, as `t2m sample --text`
  rq.num_samples = 3;
  rq.seed = 11;
  const sampler::SampleResult sampled = s.sample(rq);
  ASSERT_EQ(sampled.text.tokens, kTokensA);

  // t2m eval's generator: requests of the caption's 22 encoded rows, the item's seed, repeats 0..2.
  for (bool real_length : {false, true}) {
    SCOPED_TRACE(real_length ? "real length" : "sampled length");
    const TextInput& t = texts_[0];
    std::vector<eval::MotionRequest> requests;
    for (int k = 0; k < 3; ++k) {
      eval::MotionRequest q;
      q.slot = 4;
      q.repeat = k;
      q.seed = 11;
      q.caption = kText;
      q.cap_len = t.cap_len;
      q.text_length = static_cast<int>(text::kTextSequence);
      q.word_dim = static_cast<int>(b.vocabulary.dim);
      q.word_emb = t.word_emb.data();
      q.pos_ohot = t.pos_ohot.data();
      q.real_frames = 64;
      q.dim = b.info.feature_dim;
      requests.push_back(q);
    }
    eval::GeneratorOptions go;
    go.real_length = real_length;
    go.threads = 1;
    eval::GeneratorSource source(b, go);
    const std::vector<eval::Motion> motions = source.make(requests);
    sampler::SampleResult want = sampled;
    if (real_length) {
      rq.length = LengthSpec{64, false};
      want = s.sample(rq);
      rq.length.reset();
    }
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(motions[k].frames, want.samples[k].frames) << k;
      EXPECT_EQ(p_->denormalise(motions[k].features), want.samples[k].features.values) << "eval's motion " << k;
    }
  }

  if (!wordnet()) GTEST_SKIP() << "WordNet (wordnet-base) is not installed: the worker tokenises";
  app::GenerationWorkerOptions wo;
  wo.bundle_dir = dir_;
  wo.sampler.threads = 1;
  app::GenerationWorker worker(wo);
  app::GenerationRequest wr;
  wr.text = kText;
  wr.num_samples = 3;
  wr.seed = 11;
  worker.submit(wr);
  ASSERT_TRUE(worker.wait_idle(300.0));
  const auto outcome = worker.poll();
  ASSERT_TRUE(outcome && outcome->ok) << (outcome ? outcome->error : "no outcome");
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(outcome->result.samples[k].features.values, sampled.samples[k].features.values) << "worker " << k;
    EXPECT_EQ(outcome->result.samples[k].joints.positions, sampled.samples[k].joints.positions) << "worker " << k;
    EXPECT_EQ(outcome->result.samples[k].attention, sampled.samples[k].attention) << "worker " << k;
  }
}

// ---- timelines ---------------------------------------------------------------------------------------

TEST_F(GenerationTest, ASegmentDoesNotDependOnTheSegmentsAfterIt) {
  const std::vector<Segment> three = {seg(0, LengthSpec{40, false}), seg(1), seg(2, LengthSpec{32, false})};
  for (int n : {1, 2, 3}) {
    const std::vector<Segment> first(three.begin(), three.begin() + n);
    const ItemResult r = p_->generate(texts_, {item(3, 1, first)})[0];
    const ItemResult all = p_->generate(texts_, {item(3, 1, three)})[0];
    ASSERT_EQ(r.segments.size(), static_cast<std::size_t>(n));
    const int frames = r.frames;
    const std::size_t values = static_cast<std::size_t>(frames) * r.features.dim;
    EXPECT_TRUE(std::equal(r.features.values.begin(), r.features.values.begin() + static_cast<std::ptrdiff_t>(values),
                           all.features.values.begin()))
        << n << " segments";
    EXPECT_TRUE(std::equal(r.joints.positions.begin(), r.joints.positions.end(), all.joints.positions.begin())) << n;
    for (int j = 0; j < n; ++j) {
      EXPECT_EQ(r.segments[j].frames, all.segments[j].frames);
      EXPECT_EQ(r.segments[j].attention, all.segments[j].attention);
    }
  }
  // A timeline of one segment is the single prompt's sample.
  sampler::SamplerOptions so;
  so.threads = 1;
  sampler::Sampler s(bundle::load_bundle(dir_), so);
  sampler::SampleRequest rq;
  rq.text = "x";
  rq.tokens = kTokensA;
  rq.num_samples = 2;
  rq.seed = 3;
  rq.length = LengthSpec{40, false};
  EXPECT_EQ(p_->generate(texts_, {item(3, 1, {three[0]})})[0].features.values, s.sample(rq).samples[1].features.values);
}

TEST_F(GenerationTest, BoundariesLengthsAndTheNoiseSeam) {
  GenerateOptions o;
  std::vector<std::vector<int>> steps(2);
  o.noise = [&](int item, int step, float* out, int dim) {
    steps[static_cast<std::size_t>(item)].push_back(step);
    std::fill(out, out + dim, 0.1f);
  };
  const std::vector<Item> items = {item(1, 0, {seg(0, LengthSpec{40, false}), seg(1, LengthSpec{2.4, true}), seg(2, LengthSpec{8, false})}),
                                   item(1, 1, {seg(2, LengthSpec{12, false})})};
  const std::vector<ItemResult> r = p_->generate(texts_, items, o);
  ASSERT_EQ(r[0].segments.size(), 3u);
  EXPECT_EQ(r[0].frames, 40 + 48 + 8);
  EXPECT_EQ(r[0].features.num_frames, r[0].frames);
  EXPECT_EQ(r[0].joints.num_frames, r[0].frames);
  const int starts[] = {0, 40, 88};
  const int cap_lens[] = {texts_[0].cap_len, texts_[1].cap_len, texts_[2].cap_len};
  for (int j = 0; j < 3; ++j) {
    EXPECT_EQ(r[0].segments[j].start_frame, starts[j]);
    EXPECT_EQ(r[0].segments[j].text, j);
    EXPECT_FALSE(r[0].segments[j].length_sampled);
    EXPECT_EQ(r[0].segments[j].attention.size(), static_cast<std::size_t>(r[0].segments[j].codes * cap_lens[j]));
  }
  // The seam sees every step of an item once, counted over its segments, and nothing past its end.
  std::vector<int> want(24);
  for (int i = 0; i < 24; ++i) want[i] = i;
  EXPECT_EQ(steps[0], want);
  EXPECT_EQ(steps[1], std::vector<int>({0, 1, 2}));
}

// Decoding an item's codes in one pass changes only the last 3 frames before each boundary (the
// decoder's transposed convolutions reach one code ahead); the code-only carry-over keeps segment 0.
TEST_F(GenerationTest, WholeDecodingAndCodeOnlyCarryOver) {
  const Item it = item(6, 0, {seg(0, LengthSpec{40, false}), seg(1, LengthSpec{32, false})});
  GenerateOptions prefix, whole, code;
  whole.decode_whole = true;
  code.boundary = Boundary::kCarryCode;
  const ItemResult p = p_->generate(texts_, {it}, prefix)[0], w = p_->generate(texts_, {it}, whole)[0],
                   c = p_->generate(texts_, {it}, code)[0];
  const std::size_t dim = static_cast<std::size_t>(p.features.dim);
  auto frames = [dim](const ItemResult& r, int a, int b) {
    return std::vector<float>(r.features.values.begin() + static_cast<std::ptrdiff_t>(a * dim),
                              r.features.values.begin() + static_cast<std::ptrdiff_t>(b * dim));
  };
  // Up to the rounding of convolutions over another length (oneDNN blocks them by length).
  auto max_diff = [&](int a, int b) {
    double m = 0.0;
    for (std::size_t v = a * dim; v < b * dim; ++v) m = std::max(m, double(std::abs(w.features.values[v] - p.features.values[v])));
    return m;
  };
  EXPECT_LT(max_diff(0, 37), 1e-4);
  EXPECT_GT(max_diff(37, 40), 1e-3);
  EXPECT_EQ(frames(w, 40, 72), frames(p, 40, 72));  // the last segment: both decode every code
  EXPECT_EQ(frames(c, 0, 40), frames(p, 0, 40));
  EXPECT_NE(frames(c, 40, 72), frames(p, 40, 72));
}

TEST_F(GenerationTest, NaiveBaselineAndCrossFade) {
  const Item it = item(4, 0, {seg(0, LengthSpec{40, false}), seg(1, LengthSpec{40, false})});
  GenerateOptions carry, naive, fade;
  naive.boundary = fade.boundary = Boundary::kRestart;
  fade.crossfade_frames = 8;
  const ItemResult c = p_->generate(texts_, {it}, carry)[0], n = p_->generate(texts_, {it}, naive)[0],
                   f = p_->generate(texts_, {it}, fade)[0];
  for (const ItemResult* r : {&c, &n, &f}) {
    EXPECT_EQ(r->frames, 80);
    EXPECT_EQ(r->segments[1].start_frame, 40);
    EXPECT_EQ(r->segments[1].attention.size(), static_cast<std::size_t>(10 * texts_[1].cap_len));
  }
  const std::size_t dim = static_cast<std::size_t>(c.features.dim);
  // The first segment is the same in all three (decoded from its own codes), up to the fade.
  EXPECT_TRUE(std::equal(c.features.values.begin(), c.features.values.begin() + 40 * dim, n.features.values.begin()));
  EXPECT_TRUE(std::equal(n.features.values.begin(), n.features.values.begin() + 32 * dim, f.features.values.begin()));
  EXPECT_FALSE(std::equal(n.features.values.begin() + 32 * dim, n.features.values.begin() + 40 * dim,
                          f.features.values.begin() + 32 * dim));
  // The naive second segment starts again (from c0); the carried-over one goes on.
  EXPECT_NE(std::vector<float>(c.features.values.begin() + 40 * dim, c.features.values.end()),
            std::vector<float>(n.features.values.begin() + 40 * dim, n.features.values.end()));
}

#ifdef T2M_CLI
// A seed's motions are the same files on every machine: no product of the generation goes through
// the BLAS, whose sums' order follows the CPU it finds (OpenBLAS picks its kernels by CPU, or by
// OPENBLAS_CORETYPE), and every T2M_ISA path sums in the same order. `t2m sample` on the bundled
// model with OpenBLAS forced to other cores and with each kernel path forced: byte for byte the same.
TEST(GenerationCli, SampleFilesDoNotDependOnTheBlasCoreOrTheKernelPath) {
  const fs::path bundle = fs::path(T2M_SOURCE_DIR) / "assets" / "default";
  if (!fs::exists(bundle / "bundle.json")) GTEST_SKIP() << "the bundled model assets/default is missing";
  if (!fs::exists("/usr/share/wordnet")) GTEST_SKIP() << "WordNet (wordnet-base) is not installed: sample tokenises";
  const fs::path dir = fs::temp_directory_path() / ("t2m_generation_cli_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto sample = [&](const std::string& name, const std::string& env, const std::string& precision) {
    const fs::path out = dir / (name + "-" + precision);
    const std::string cmd = "env -u OPENBLAS_CORETYPE " + env + " " + T2M_CLI + " sample --bundle " + bundle.string() +
                            " --text 'a person walks forward and waves' -n 3 --seed 7 --threads 2 --out " + out.string() +
                            " >" + (dir / (name + ".log")).string() + " 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    return out;
  };
  auto bytes = [](const fs::path& f) {
    std::ifstream in(f, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  std::vector<std::pair<std::string, std::string>> runs = {{"nehalem", "OPENBLAS_CORETYPE=NEHALEM"},
                                                           {"portable", "T2M_ISA=portable"}};
  if (gemv::supports(gemv::Isa::kAvx2)) {
    runs.push_back({"haswell", "OPENBLAS_CORETYPE=HASWELL"});
    runs.push_back({"avx2", "T2M_ISA=avx2"});
  }
  if (gemv::supports(gemv::Isa::kAvxVnni)) runs.push_back({"avxvnni", "T2M_ISA=avxvnni"});
  // auto (the bundle's float16: fp16) and int8, whose products each path makes its own way.
  std::size_t files = 0;
  for (const std::string precision : {"auto", "int8"}) {
    const fs::path reference = sample("default", "", precision);
    for (const auto& [name, env] : runs) {
      const fs::path other = sample(name, env, precision);
      for (const auto& e : fs::directory_iterator(reference)) {
        ++files;
        EXPECT_EQ(bytes(e.path()), bytes(other / e.path().filename()))
            << env << " " << precision << ": " << e.path().filename();
      }
    }
  }
  EXPECT_GE(files, 2 * runs.size() * 3 * 3);  // BVH, JSON and .npy files of 3 samples a run
  fs::remove_all(dir);
}
#endif

}  // namespace
}  // namespace t2m
