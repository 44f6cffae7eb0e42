// model/snippet_decoder: the torch-free snippet decoder, after its bad inputs, against the torch
// module it replaces in inference (model/nets.h MovementConvDecoder, itself tested against the
// official module's fixture in nets_test) within 1e-5, at the edges of the code count. scripts/test.sh
// runs it once more on each other kernel path (T2M_ISA=portable, and avx2 where auto is avx512).
#include "model/snippet_decoder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "expect_error.h"
#include "model/nets.h"
#include "model/t2m_nets.h"
#include "torch_reference.h"

namespace t2m {
namespace {

using test::expect_error_with;

struct Net {
  nets::MovementConvDecoder module{nullptr};
  snippet::DecoderParams params;
};

// A decoder module with seeded random weights (biases too, so none is left at torch's zero).
Net make_net(std::int64_t latent, std::int64_t hidden, std::int64_t pose, std::uint64_t seed) {
  torch::manual_seed(seed);
  Net n;
  n.module = nets::MovementConvDecoder(latent, hidden, pose);
  n.module->eval();
  torch::NoGradGuard no_grad;
  for (auto& p : n.module->parameters()) p.uniform_(-0.1, 0.1);
  auto* d1 = n.module->main[0]->as<torch::nn::ConvTranspose1d>();
  auto* d2 = n.module->main[2]->as<torch::nn::ConvTranspose1d>();
  n.params.deconv1 = {d1->weight.data_ptr<float>(), d1->bias.data_ptr<float>(), latent, hidden};
  n.params.deconv2 = {d2->weight.data_ptr<float>(), d2->bias.data_ptr<float>(), hidden, pose};
  n.params.linear_weight = n.module->out_net->weight.data_ptr<float>();
  n.params.linear_bias = n.module->out_net->bias.data_ptr<float>();
  n.params.slope = static_cast<float>(nets::kLeakySlope);
  return n;
}

// ---- invalid input ----------------------------------------------------------------------------------

TEST(SnippetDecoder, InvalidParamsNameTheField) {
  const Net n = make_net(8, 6, 5, 1);
  struct Case {
    const char* what;
    void (*spoil)(snippet::DecoderParams&);
    const char* field;
  };
  const Case cases[] = {
      {"deconv1 weight", [](snippet::DecoderParams& p) { p.deconv1.weight = nullptr; }, "deconv1.weight"},
      {"deconv1 bias", [](snippet::DecoderParams& p) { p.deconv1.bias = nullptr; }, "deconv1.bias"},
      {"deconv1 in", [](snippet::DecoderParams& p) { p.deconv1.in = 0; }, "deconv1"},
      {"deconv1 out", [](snippet::DecoderParams& p) { p.deconv1.out = -3; }, "deconv1"},
      {"deconv2 weight", [](snippet::DecoderParams& p) { p.deconv2.weight = nullptr; }, "deconv2.weight"},
      {"deconv2 bias", [](snippet::DecoderParams& p) { p.deconv2.bias = nullptr; }, "deconv2.bias"},
      {"deconv2 out", [](snippet::DecoderParams& p) { p.deconv2.out = 0; }, "deconv2"},
      {"channels", [](snippet::DecoderParams& p) { p.deconv2.in = 7; }, "deconv1 gives 6"},
      {"linear weight", [](snippet::DecoderParams& p) { p.linear_weight = nullptr; }, "linear.weight"},
      {"linear bias", [](snippet::DecoderParams& p) { p.linear_bias = nullptr; }, "linear.bias"},
      {"slope", [](snippet::DecoderParams& p) { p.slope = std::nanf(""); }, "slope"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    snippet::DecoderParams p = n.params;
    c.spoil(p);
    expect_error_with([&] { p.validate("mov_dec"); }, {"mov_dec", c.field});
    expect_error_with([&] { snippet::Decoder d(p, "mov_dec"); }, {"mov_dec", c.field});
  }
  // Non-finite weights are refused when packed, naming the layer.
  {
    std::vector<float> w(n.params.deconv2.weight, n.params.deconv2.weight + 6 * 5 * 4);
    w[17] = INFINITY;
    snippet::DecoderParams p = n.params;
    p.deconv2.weight = w.data();
    expect_error_with([&] { snippet::Decoder d(p, "mov_dec"); }, {"mov_dec deconv2", "non-finite"});
  }
  const snippet::Decoder d(n.params, "mov_dec");
  std::vector<float> codes(8 * 3, 0.5f), out(4 * 3 * 5);
  expect_error_with([&] { d.run(codes.data(), 0, out.data(), "sample 2"); }, {"sample 2", "codes", "at least one"});
  expect_error_with([&] { d.run(nullptr, 3, out.data(), "sample 2"); }, {"sample 2", "no data"});
  expect_error_with([&] { d.run(codes.data(), 3, nullptr, "sample 2"); }, {"sample 2", "no data"});
}

// ---- against the torch module ----------------------------------------------------------------------------

TEST(SnippetDecoder, EqualsTheTorchModuleAtTheEdgesOfTheLength) {
  struct Size {
    std::int64_t latent, hidden, pose;
  };
  // The official sizes (dim_movement_latent 512, dim_movement_dec_hidden 512, 263 features), and an
  // odd small one whose sizes are no multiple of a vector.
  const Size sizes[] = {{512, 512, 263}, {13, 7, 5}};
  const std::int64_t steps[] = {1, 2, 7, 8, 9, 16, 49};
  for (const Size& s : sizes) {
    Net n = make_net(s.latent, s.hidden, s.pose, 7);
    const snippet::Decoder d(n.params, "mov_dec");
    EXPECT_EQ(d.latent(), s.latent);
    EXPECT_EQ(d.pose(), s.pose);
    for (std::int64_t t : steps) {
      SCOPED_TRACE(std::to_string(s.latent) + "/" + std::to_string(s.pose) + ", " + std::to_string(t) + " codes");
      torch::manual_seed(100 + t);
      const torch::Tensor codes = torch::randn({1, t, s.latent});
      torch::Tensor want;
      {
        torch::NoGradGuard no_grad;
        want = n.module->forward(codes).squeeze(0);
      }
      ASSERT_EQ(want.size(0), 4 * t);
      std::vector<float> got(static_cast<std::size_t>(4 * t * s.pose));
      d.run(codes.data_ptr<float>(), t, got.data(), "test");
      EXPECT_LT(test::max_rel_diff(got.data(), want), 1e-5);
    }
  }
}

// The staged form (what decode_each shares out over the pool): its chunks in any order, between
// the gathers, give run()'s numbers bit for bit, and each stage's blocks cover its weight rows.
TEST(SnippetDecoder, StagesInAnyOrderEqualRunBitForBit) {
  Net n = make_net(512, 512, 263, 11);
  const snippet::Decoder d(n.params, "mov_dec");
  EXPECT_EQ(d.chunks(0), (4 * 512 + snippet::Decoder::kRowBlock - 1) / snippet::Decoder::kRowBlock);
  EXPECT_EQ(d.chunks(1), (4 * 263 + snippet::Decoder::kRowBlock - 1) / snippet::Decoder::kRowBlock);
  EXPECT_EQ(d.chunks(2), (263 + snippet::Decoder::kRowBlock - 1) / snippet::Decoder::kRowBlock);
  for (std::int64_t t : {1, 9, 49}) {
    SCOPED_TRACE(std::to_string(t) + " codes");
    torch::manual_seed(200 + t);
    const torch::Tensor codes = torch::randn({t, 512});
    std::vector<float> want(static_cast<std::size_t>(4 * t * 263)), got(want.size(), -1.0f);
    d.run(codes.data_ptr<float>(), t, want.data(), "test");
    snippet::Decoder::Work w;
    d.prepare(w, codes.data_ptr<float>(), t, got.data(), "test");
    for (int stage = 0; stage < snippet::Decoder::kStages; ++stage) {
      for (std::int64_t c = d.chunks(stage) - 1; c >= 0; --c) d.run_chunk(stage, c, w);  // last block first
      if (stage + 1 < snippet::Decoder::kStages) d.gather(stage, w);
    }
    EXPECT_EQ(got, want);
  }
  snippet::Decoder::Work w;
  std::vector<float> out(4);
  expect_error_with([&] { d.prepare(w, nullptr, 1, out.data(), "sample 3"); }, {"sample 3", "no data"});
  expect_error_with([&] { d.prepare(w, out.data(), 0, out.data(), "sample 3"); }, {"sample 3", "at least one"});
}

// A Work kept and used again (what decode_each does, one per thread) for other lengths and another
// decoder gives run()'s numbers bit for bit, and reads no value a stage has not written: its
// buffers are filled with NaN before each use.
TEST(SnippetDecoder, AWorkUsedAgainReadsOnlyWhatItsStagesWrote) {
  Net big = make_net(512, 512, 263, 13), small = make_net(13, 7, 5, 17);
  const snippet::Decoder db(big.params, "mov_dec"), ds(small.params, "small");
  struct Use {
    const snippet::Decoder* d;
    std::int64_t steps;
  };
  const Use uses[] = {{&db, 49}, {&db, 1}, {&ds, 9}, {&db, 9}, {&ds, 49}, {&db, 49}};
  snippet::Decoder::Work w;
  for (const Use& u : uses) {
    SCOPED_TRACE(std::to_string(u.d->pose()) + " features, " + std::to_string(u.steps) + " codes");
    torch::manual_seed(300 + u.steps);
    const torch::Tensor codes = torch::randn({u.steps, u.d->latent()});
    std::vector<float> want(static_cast<std::size_t>(4 * u.steps * u.d->pose())), got(want.size(), -1.0f);
    u.d->run(codes.data_ptr<float>(), u.steps, want.data(), "test");
    u.d->prepare(w, codes.data_ptr<float>(), u.steps, got.data(), "test");
    for (std::vector<float>* v : {&w.taps, &w.hidden, &w.pose}) std::fill(v->begin(), v->end(), std::nanf(""));
    u.d->run(w);
    EXPECT_EQ(got, want);
  }
}

}  // namespace
}  // namespace t2m
