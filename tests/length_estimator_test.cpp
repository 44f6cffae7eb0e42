// model/length_estimator: text2length's estimator, torch-free, after its bad inputs, against the
// torch MotionLenEstimatorBiGRU (its logits) within 1e-5 for captions of 1 to 22 words, its
// parameters read from the module as the pipeline reads them (nets::estimator_params).
// scripts/test.sh runs it once more on each other kernel path (T2M_ISA=portable, and avx2 where auto is avx512).
#include "model/length_estimator.h"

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

nets::MotionLenEstimatorBiGRU make_module(std::uint64_t seed) {
  torch::manual_seed(seed);
  nets::MotionLenEstimatorBiGRU m(300, 15, 512, 50);  // the official sizes: 300-d words, 15 parts of speech
  m->eval();
  torch::NoGradGuard no_grad;
  for (auto& p : m->parameters()) p.uniform_(-0.1, 0.1);  // LayerNorm's weights and biases off 1 and 0 too
  return m;
}

// ---- invalid input ----------------------------------------------------------------------------------

TEST(LengthEstimator, InvalidParamsNameTheField) {
  auto m = make_module(1);
  std::vector<torch::Tensor> keep;
  const lengthest::Params good = nets::estimator_params(*m, keep);
  ASSERT_EQ(good.mlp.blocks.size(), 3u);
  struct Case {
    const char* what;
    void (*spoil)(lengthest::Params&);
    std::vector<std::string> parts;
  };
  const Case cases[] = {
      {"front", [](lengthest::Params& p) { p.front.pos_emb.weight = nullptr; }, {"pos_emb.weight"}},
      {"no block", [](lengthest::Params& p) { p.mlp.blocks.clear(); }, {"blocks", "at least one"}},
      {"block weight", [](lengthest::Params& p) { p.mlp.blocks[1].linear.weight = nullptr; }, {"blocks[1].weight"}},
      {"block norm", [](lengthest::Params& p) { p.mlp.blocks[2].norm_bias = nullptr; }, {"blocks[2].norm"}},
      {"block chain", [](lengthest::Params& p) { p.mlp.blocks[1].linear.in = 300; }, {"blocks[1]", "gives 512"}},
      {"first block", [](lengthest::Params& p) { p.mlp.blocks[0].linear.in = 512; }, {"blocks[0]", "gives 1024"}},
      {"output chain", [](lengthest::Params& p) { p.mlp.output.in = 7; }, {"output", "gives 128"}},
      {"output bias", [](lengthest::Params& p) { p.mlp.output.bias = nullptr; }, {"output.bias"}},
      {"slope", [](lengthest::Params& p) { p.mlp.slope = INFINITY; }, {"slope"}},
      {"eps", [](lengthest::Params& p) { p.mlp.norm_eps = 0.0f; }, {"norm_eps"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    lengthest::Params p = good;
    c.spoil(p);
    std::vector<std::string> parts = c.parts;
    parts.insert(parts.begin(), "estimator");
    expect_error_with([&] { p.validate("estimator"); }, parts);
    expect_error_with([&] { lengthest::Estimator e(p, "estimator"); }, parts);
  }
  const lengthest::Estimator e(good, "estimator");
  EXPECT_EQ(e.classes(), 50);
  std::vector<float> w(300, 0.1f), pos(15, 0.0f);
  expect_error_with([&] { (void)e.logits(w.data(), pos.data(), 0, "--text"); }, {"--text", "length"});
  expect_error_with([&] { (void)e.logits(nullptr, pos.data(), 1, "--text"); }, {"--text", "no data"});
}

// ---- against the torch module ----------------------------------------------------------------------------

TEST(LengthEstimator, EqualsTheTorchModule) {
  auto m = make_module(4);
  std::vector<torch::Tensor> keep;
  const lengthest::Estimator e(nets::estimator_params(*m, keep), "estimator");
  keep.clear();  // the estimator holds its own copies
  const std::vector<std::int64_t> lengths = {22, 1, 2, 8, 9, 13};
  const auto batch = static_cast<std::int64_t>(lengths.size());
  torch::manual_seed(2);
  const torch::Tensor words = torch::randn({batch, 22, 300});
  const torch::Tensor pos = torch::one_hot(torch::randint(0, 15, {batch, 22}), 15).to(torch::kFloat32);
  torch::Tensor want;
  {
    torch::NoGradGuard no_grad;
    want = m->forward(words, pos, torch::tensor(lengths)).contiguous();
  }
  for (std::int64_t b = 0; b < batch; ++b) {
    const std::int64_t len = lengths[static_cast<std::size_t>(b)];
    SCOPED_TRACE("length " + std::to_string(len));
    const torch::Tensor wb = words[b].narrow(0, 0, len).contiguous(), pb = pos[b].narrow(0, 0, len).contiguous();
    const std::vector<float> got = e.logits(wb.data_ptr<float>(), pb.data_ptr<float>(), len, "test");
    ASSERT_EQ(static_cast<std::int64_t>(got.size()), want.size(1));
    EXPECT_LT(test::max_rel_diff(got.data(), want[b]), 1e-5);
  }
}

}  // namespace
}  // namespace t2m
