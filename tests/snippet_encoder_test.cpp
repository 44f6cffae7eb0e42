// model/snippet_encoder: the torch-free snippet encoder, after its bad inputs, against the torch
// module (model/nets.h MovementConvEncoder, itself tested against the official module's fixture in
// nets_test) within 1e-5: motions padded to 196 frames as the evaluation pads them (1 to 49 codes,
// the last codes reading the padding) and motions taken as they are. scripts/test.sh runs it once
// more on each other kernel path (T2M_ISA=portable, and avx2 where auto is avx512).
#include "model/snippet_encoder.h"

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

struct Net {
  nets::MovementConvEncoder module{nullptr};
  snippet::EncoderParams params;
};

// An encoder module with seeded random weights (biases too, so none is left at torch's zero).
Net make_net(std::int64_t input, std::int64_t hidden, std::int64_t latent, std::uint64_t seed) {
  torch::manual_seed(seed);
  Net n;
  n.module = nets::MovementConvEncoder(input, hidden, latent);
  n.module->eval();
  torch::NoGradGuard no_grad;
  for (auto& p : n.module->parameters()) p.uniform_(-0.1, 0.1);
  auto* c1 = n.module->main[0]->as<torch::nn::Conv1d>();
  auto* c2 = n.module->main[3]->as<torch::nn::Conv1d>();
  n.params.conv1 = {c1->weight.data_ptr<float>(), c1->bias.data_ptr<float>(), input, hidden};
  n.params.conv2 = {c2->weight.data_ptr<float>(), c2->bias.data_ptr<float>(), hidden, latent};
  n.params.linear = {n.module->out_net->weight.data_ptr<float>(), n.module->out_net->bias.data_ptr<float>(), latent,
                     latent};
  n.params.slope = static_cast<float>(nets::kLeakySlope);
  return n;
}

// ---- invalid input ----------------------------------------------------------------------------------

TEST(SnippetEncoder, InvalidParamsNameTheField) {
  const Net n = make_net(9, 6, 5, 1);
  struct Case {
    const char* what;
    void (*spoil)(snippet::EncoderParams&);
    std::vector<std::string> parts;
  };
  const Case cases[] = {
      {"conv1 weight", [](snippet::EncoderParams& p) { p.conv1.weight = nullptr; }, {"conv1.weight"}},
      {"conv1 bias", [](snippet::EncoderParams& p) { p.conv1.bias = nullptr; }, {"conv1.bias"}},
      {"conv1 in", [](snippet::EncoderParams& p) { p.conv1.in = 0; }, {"conv1", "channel"}},
      {"conv2 out", [](snippet::EncoderParams& p) { p.conv2.out = -1; }, {"conv2", "channel"}},
      {"conv2 chain", [](snippet::EncoderParams& p) { p.conv2.in = 7; }, {"conv2", "conv1 gives 6"}},
      {"linear weight", [](snippet::EncoderParams& p) { p.linear.weight = nullptr; }, {"linear.weight"}},
      {"linear bias", [](snippet::EncoderParams& p) { p.linear.bias = nullptr; }, {"linear.bias"}},
      {"linear in", [](snippet::EncoderParams& p) { p.linear.in = 4; }, {"linear", "conv2 gives 5"}},
      {"linear out", [](snippet::EncoderParams& p) { p.linear.out = 6; }, {"linear", "conv2 gives 5"}},
      {"slope", [](snippet::EncoderParams& p) { p.slope = NAN; }, {"slope"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    snippet::EncoderParams p = n.params;
    c.spoil(p);
    std::vector<std::string> parts = c.parts;
    parts.insert(parts.begin(), "encoder");
    expect_error_with([&] { p.validate("encoder"); }, parts);
    expect_error_with([&] { snippet::Encoder e(p, "encoder"); }, parts);
  }
}

TEST(SnippetEncoder, InvalidRunsNameTheField) {
  const Net n = make_net(9, 6, 5, 2);
  const snippet::Encoder e(n.params, "encoder");
  EXPECT_EQ(e.input(), 9);
  EXPECT_EQ(e.latent(), 5);
  std::vector<float> x(20 * 9, 0.5f), out(5 * 5);
  struct Case {
    const char* what;
    const float* x;
    std::int64_t frames, stride, padded, codes;
    float* out;
    std::vector<std::string> parts;
  };
  const Case cases[] = {
      {"null frames", nullptr, 20, 9, 20, 5, out.data(), {"frames", "no data"}},
      {"null out", x.data(), 20, 9, 20, 5, nullptr, {"frames", "no data"}},
      {"negative frames", x.data(), -1, 9, 20, 5, out.data(), {"frames", "9 features"}},
      {"stride below the input", x.data(), 20, 8, 20, 5, out.data(), {"frames", "8 floats apart"}},
      {"padding shorter than the motion", x.data(), 20, 9, 19, 4, out.data(), {"padded", "20 frames"}},
      {"no code", x.data(), 20, 9, 20, 0, out.data(), {"codes", "1..5"}},
      {"more codes than the padded motion gives", x.data(), 20, 9, 20, 6, out.data(), {"codes", "1..5"}},
      {"odd padding", x.data(), 7, 9, 7, 2, out.data(), {"codes", "1..1"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    std::vector<std::string> parts = c.parts;
    parts.insert(parts.begin(), "--motion");
    expect_error_with([&] { e.run(c.x, c.frames, c.stride, c.padded, c.codes, c.out, "--motion"); }, parts);
  }
}

// ---- against the torch module ----------------------------------------------------------------------------

// The evaluation's case: the official sizes (259 features of 263, 512 hidden, 512 latent), motions of
// 4..196 frames padded with zeros to 196, codes = frames / 4.
TEST(SnippetEncoder, EqualsTheTorchModuleOnPaddedMotions) {
  Net n = make_net(259, 512, 512, 3);
  const snippet::Encoder e(n.params, "encoder");
  const std::vector<std::int64_t> lengths = {196, 4, 7, 40, 101, 193};
  const auto batch = static_cast<std::int64_t>(lengths.size());
  torch::manual_seed(5);
  torch::Tensor motion = torch::zeros({batch, 196, 263});
  for (std::int64_t b = 0; b < batch; ++b)
    motion[b].narrow(0, 0, lengths[static_cast<std::size_t>(b)]).copy_(torch::randn({lengths[static_cast<std::size_t>(b)], 263}));
  torch::Tensor want;
  {
    torch::NoGradGuard no_grad;
    want = n.module->forward(motion.narrow(2, 0, 259)).contiguous();
  }
  ASSERT_EQ(want.size(1), 49);
  for (std::int64_t b = 0; b < batch; ++b) {
    const std::int64_t frames = lengths[static_cast<std::size_t>(b)], codes = frames / 4;
    SCOPED_TRACE(std::to_string(frames) + " frames");
    std::vector<float> got(static_cast<std::size_t>(codes * 512));
    e.run(motion[b].data_ptr<float>(), frames, 263, 196, codes, got.data(), "test");
    EXPECT_LT(test::max_rel_diff(got.data(), want[b].narrow(0, 0, codes)), 1e-5);
  }
}

// A motion taken as it is (padded = frames): every code torch gives, short and odd lengths too.
TEST(SnippetEncoder, EqualsTheTorchModuleOnUnpaddedMotions) {
  Net n = make_net(11, 16, 8, 4);
  const snippet::Encoder e(n.params, "encoder");
  for (std::int64_t frames : {4, 5, 6, 7, 8, 9, 13, 64}) {
    SCOPED_TRACE(std::to_string(frames) + " frames");
    torch::manual_seed(static_cast<std::uint64_t>(frames));
    const torch::Tensor x = torch::randn({1, frames, 11});
    torch::Tensor want;
    {
      torch::NoGradGuard no_grad;
      want = n.module->forward(x).contiguous();
    }
    const std::int64_t codes = want.size(1);
    ASSERT_EQ(codes, (frames / 2) / 2);
    std::vector<float> got(static_cast<std::size_t>(codes * 8));
    e.run(x.data_ptr<float>(), frames, 11, frames, codes, got.data(), "test");
    EXPECT_LT(test::max_rel_diff(got.data(), want[0]), 1e-5);
  }
}

}  // namespace
}  // namespace t2m
