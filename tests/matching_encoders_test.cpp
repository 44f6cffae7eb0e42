// model/matching_encoders: the evaluator's text and motion encoders, torch-free, after their bad
// inputs, against the torch modules (TextEncoderBiGRUCo; MovementConvEncoder + MotionEncoderBiGRUCo
// as t2m eval calls them, on motions zero-padded to 196 frames) within 1e-5, at the official
// sizes, captions of 1 to 22 words and motions of 4 to 196 frames; their parameters read from the
// modules as the evaluation reads them (nets::matching_text_params, nets::matching_motion_params).
// scripts/test.sh runs it once more on each other kernel path (T2M_ISA=portable, and avx2 where auto is avx512).
#include "model/matching_encoders.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "expect_error.h"
#include "model/nets.h"
#include "torch_reference.h"

namespace t2m {
namespace {

using test::expect_error_with;

// The official evaluator's sizes: 300-d words, 15 parts of speech, text hidden 512, motion hidden
// 1024, movement 259 -> 512 -> 512, co-embedding 512.
constexpr std::int64_t kWord = 300, kPos = 15, kTextHidden = 512, kMotionHidden = 1024, kFeatures = 263,
                       kMovementIn = 259, kMovement = 512, kOut = 512, kPadded = 196;

template <class M>
void randomise(M& m) {
  m->eval();
  torch::NoGradGuard no_grad;
  for (auto& p : m->parameters()) p.uniform_(-0.1, 0.1);  // LayerNorm's weights and biases off 1 and 0 too
}

struct Nets {
  nets::TextEncoderBiGRUCo text{nullptr};
  nets::MovementConvEncoder movement{nullptr};
  nets::MotionEncoderBiGRUCo motion{nullptr};
};

Nets make_nets(std::uint64_t seed) {
  torch::manual_seed(seed);
  Nets n;
  n.text = nets::TextEncoderBiGRUCo(kWord, kPos, kTextHidden, kOut);
  n.movement = nets::MovementConvEncoder(kMovementIn, kMovement, kMovement);
  n.motion = nets::MotionEncoderBiGRUCo(kMovement, kMotionHidden, kOut);
  randomise(n.text);
  randomise(n.movement);
  randomise(n.motion);
  return n;
}

// ---- invalid input ----------------------------------------------------------------------------------

TEST(MatchingEncoders, InvalidTextParamsNameTheField) {
  Nets n = make_nets(1);
  std::vector<torch::Tensor> keep;
  const matching::TextParams good = nets::matching_text_params(*n.text, keep);
  ASSERT_EQ(good.head.blocks.size(), 1u);
  struct Case {
    const char* what;
    void (*spoil)(matching::TextParams&);
    std::vector<std::string> parts;
  };
  const Case cases[] = {
      {"front", [](matching::TextParams& p) { p.front.input_emb.bias = nullptr; }, {"input_emb.bias"}},
      {"front chain", [](matching::TextParams& p) { p.front.input_emb.in = 15; }, {"input_emb", "pos_emb gives 300"}},
      {"no block", [](matching::TextParams& p) { p.head.blocks.clear(); }, {"blocks", "at least one"}},
      {"first block", [](matching::TextParams& p) { p.head.blocks[0].linear.in = 512; }, {"blocks[0]", "gives 1024"}},
      {"block norm", [](matching::TextParams& p) { p.head.blocks[0].norm_weight = nullptr; }, {"blocks[0].norm"}},
      {"output chain", [](matching::TextParams& p) { p.head.output.in = 3; }, {"output", "gives 512"}},
      {"output weight", [](matching::TextParams& p) { p.head.output.weight = nullptr; }, {"output.weight"}},
      {"eps", [](matching::TextParams& p) { p.head.norm_eps = -1.0f; }, {"norm_eps"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    matching::TextParams p = good;
    c.spoil(p);
    std::vector<std::string> parts = c.parts;
    parts.insert(parts.begin(), "text_encoder");
    expect_error_with([&] { p.validate("text_encoder"); }, parts);
    expect_error_with([&] { matching::TextEncoder e(p, "text_encoder"); }, parts);
  }
  const matching::TextEncoder e(good, "text_encoder");
  EXPECT_EQ(e.outputs(), kOut);
  std::vector<float> w(kWord, 0.1f), pos(kPos, 0.0f), out(kOut);
  expect_error_with([&] { e.run(w.data(), pos.data(), 0, out.data(), "--text"); }, {"--text", "length"});
  expect_error_with([&] { e.run(nullptr, pos.data(), 1, out.data(), "--text"); }, {"--text", "no data"});
  expect_error_with([&] { e.run(w.data(), pos.data(), 1, nullptr, "--text"); }, {"--text", "out", "no data"});
}

TEST(MatchingEncoders, InvalidMotionParamsNameTheField) {
  Nets n = make_nets(2);
  std::vector<torch::Tensor> keep;
  const matching::MotionParams good = nets::matching_motion_params(*n.movement, *n.motion, keep);
  struct Case {
    const char* what;
    void (*spoil)(matching::MotionParams&);
    std::vector<std::string> parts;
  };
  const Case cases[] = {
      {"movement", [](matching::MotionParams& p) { p.movement.conv1.weight = nullptr; }, {"movement", "conv1.weight"}},
      {"movement chain", [](matching::MotionParams& p) { p.movement.linear.in = 7; }, {"movement", "linear"}},
      {"input_emb", [](matching::MotionParams& p) { p.input_emb.weight = nullptr; }, {"input_emb.weight"}},
      {"input_emb chain", [](matching::MotionParams& p) { p.input_emb.in = 259; }, {"input_emb", "gives 512"}},
      {"gru", [](matching::MotionParams& p) { p.gru.backward.h0 = nullptr; }, {"gru"}},
      {"gru chain", [](matching::MotionParams& p) { p.gru.input = 512; }, {"gru", "input_emb gives 1024"}},
      {"first block", [](matching::MotionParams& p) { p.head.blocks[0].linear.in = 1024; }, {"blocks[0]", "gives 2048"}},
      {"output", [](matching::MotionParams& p) { p.head.output.bias = nullptr; }, {"output.bias"}},
      {"slope", [](matching::MotionParams& p) { p.head.slope = INFINITY; }, {"slope"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    matching::MotionParams p = good;
    c.spoil(p);
    std::vector<std::string> parts = c.parts;
    parts.insert(parts.begin(), "motion_encoder");
    expect_error_with([&] { p.validate("motion_encoder"); }, parts);
    expect_error_with([&] { matching::MotionEncoder e(p, "motion_encoder"); }, parts);
  }
  const matching::MotionEncoder e(good, "motion_encoder");
  EXPECT_EQ(e.input(), kMovementIn);
  EXPECT_EQ(e.outputs(), kOut);
  std::vector<float> x(kPadded * kFeatures, 0.1f), out(kOut);
  expect_error_with([&] { e.run(x.data(), 3, kFeatures, kPadded, out.data(), "--motion"); },
                    {"--motion", "frames", "at least 4"});
  expect_error_with([&] { e.run(x.data(), 197, kFeatures, kPadded, out.data(), "--motion"); },
                    {"--motion", "padded"});
  expect_error_with([&] { e.run(x.data(), 8, 258, kPadded, out.data(), "--motion"); }, {"--motion", "frames"});
  expect_error_with([&] { e.run(x.data(), 8, kFeatures, kPadded, nullptr, "--motion"); }, {"--motion", "out"});
  // run_many: no motion, then a bad one among good ones, named by its place.
  using Motion = matching::MotionEncoder::Motion;
  expect_error_with([&] { e.run_many(nullptr, 0, kFeatures, kPadded, "--motions"); }, {"--motions", "none given"});
  std::vector<float> out2(kOut);
  const Motion fine{x.data(), 8, out.data()};
  const Motion bad[] = {{x.data(), 3, out2.data()}, {x.data(), 197, out2.data()}, {x.data(), 8, nullptr}};
  const char* fields[] = {"frames", "padded", "out"};
  for (std::size_t k = 0; k < std::size(bad); ++k) {
    const Motion two[] = {fine, bad[k]};
    expect_error_with([&] { e.run_many(two, 2, kFeatures, kPadded, "--motions"); }, {"--motions motion 1", fields[k]});
  }
}

// ---- against the torch modules ----------------------------------------------------------------------------

TEST(MatchingEncoders, TextEqualsTheTorchModule) {
  Nets n = make_nets(3);
  std::vector<torch::Tensor> keep;
  const matching::TextEncoder e(nets::matching_text_params(*n.text, keep), "text_encoder");
  keep.clear();  // the encoder holds its own copies
  const std::vector<std::int64_t> lengths = {22, 1, 2, 9, 14, 5};
  const auto batch = static_cast<std::int64_t>(lengths.size());
  torch::manual_seed(7);
  const torch::Tensor words = torch::randn({batch, 22, kWord});
  const torch::Tensor pos = torch::one_hot(torch::randint(0, kPos, {batch, 22}), kPos).to(torch::kFloat32);
  torch::Tensor want;
  {
    torch::NoGradGuard no_grad;
    want = n.text->forward(words, pos, torch::tensor(lengths)).contiguous();
  }
  for (std::int64_t b = 0; b < batch; ++b) {
    const std::int64_t len = lengths[static_cast<std::size_t>(b)];
    SCOPED_TRACE("length " + std::to_string(len));
    const torch::Tensor wb = words[b].narrow(0, 0, len).contiguous(), pb = pos[b].narrow(0, 0, len).contiguous();
    std::vector<float> got(kOut);
    e.run(wb.data_ptr<float>(), pb.data_ptr<float>(), len, got.data(), "test");
    EXPECT_LT(test::max_rel_diff(got.data(), want[b]), 1e-5);
  }
}

// As the evaluation calls torch: the batch padded to 196 frames, the movement encoder over the 259
// features without foot contacts, the motion encoder over frames / 4 codes.
TEST(MatchingEncoders, MotionEqualsTheTorchModules) {
  Nets n = make_nets(4);
  std::vector<torch::Tensor> keep;
  const matching::MotionEncoder e(nets::matching_motion_params(*n.movement, *n.motion, keep), "motion_encoder");
  keep.clear();
  const std::vector<std::int64_t> lengths = {196, 4, 7, 55, 120, 193};
  const auto batch = static_cast<std::int64_t>(lengths.size());
  torch::manual_seed(8);
  torch::Tensor motion = torch::zeros({batch, kPadded, kFeatures});
  for (std::int64_t b = 0; b < batch; ++b) {
    const std::int64_t len = lengths[static_cast<std::size_t>(b)];
    motion[b].narrow(0, 0, len).copy_(torch::randn({len, kFeatures}));
  }
  torch::Tensor want;
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor movements = n.movement->forward(motion.narrow(2, 0, kMovementIn));
    want = n.motion->forward(movements, torch::div(torch::tensor(lengths), 4, "floor")).contiguous();
  }
  for (std::int64_t b = 0; b < batch; ++b) {
    const std::int64_t len = lengths[static_cast<std::size_t>(b)];
    SCOPED_TRACE(std::to_string(len) + " frames");
    std::vector<float> got(kOut);
    e.run(motion[b].data_ptr<float>(), len, kFeatures, kPadded, got.data(), "test");
    EXPECT_LT(test::max_rel_diff(got.data(), want[b]), 1e-5);
  }
  // All of them at once (as t2m eval runs a group of motions a chunk): each the same bits as alone.
  std::vector<std::vector<float>> many(lengths.size(), std::vector<float>(kOut, NAN));
  std::vector<matching::MotionEncoder::Motion> group;
  for (std::int64_t b = 0; b < batch; ++b) {
    const auto k = static_cast<std::size_t>(b);
    group.push_back({motion[b].data_ptr<float>(), lengths[k], many[k].data()});
  }
  e.run_many(group.data(), group.size(), kFeatures, kPadded, "test");
  for (std::int64_t b = 0; b < batch; ++b) {
    std::vector<float> alone(kOut);
    e.run(motion[b].data_ptr<float>(), lengths[static_cast<std::size_t>(b)], kFeatures, kPadded, alone.data(), "test");
    EXPECT_EQ(many[static_cast<std::size_t>(b)], alone) << lengths[static_cast<std::size_t>(b)] << " frames";
  }
}

}  // namespace
}  // namespace t2m
