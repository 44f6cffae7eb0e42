// model/bigru: the torch-free bidirectional GRU, after its bad inputs, against torch's GRU run as
// the networks run it (model/nets.h run_bigru: a padded batch packed by its lengths, the learned
// initial state) within 1e-5, at the edges of the length. scripts/test.sh runs it once more on each
// other kernel path (T2M_ISA=portable, and avx2 where auto is avx512).
#include "model/bigru.h"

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
  torch::nn::GRU gru{nullptr};
  torch::Tensor hidden;  // (2, 1, H)
  bigru::Params params;
};

Net make_net(std::int64_t input, std::int64_t hidden, std::uint64_t seed) {
  torch::manual_seed(seed);
  Net n;
  n.gru = torch::nn::GRU(torch::nn::GRUOptions(input, hidden).batch_first(true).bidirectional(true));
  n.gru->eval();
  n.hidden = torch::randn({2, 1, hidden});
  auto& p = n.params;
  p.input = input;
  p.hidden = hidden;
  auto dir = [&](const std::string& suffix, std::int64_t which) {
    bigru::DirectionParams d;
    d.w_ih = n.gru->named_parameters()["weight_ih_l0" + suffix].data_ptr<float>();
    d.w_hh = n.gru->named_parameters()["weight_hh_l0" + suffix].data_ptr<float>();
    d.b_ih = n.gru->named_parameters()["bias_ih_l0" + suffix].data_ptr<float>();
    d.b_hh = n.gru->named_parameters()["bias_hh_l0" + suffix].data_ptr<float>();
    d.h0 = n.hidden[which][0].data_ptr<float>();
    return d;
  };
  p.forward = dir("", 0);
  p.backward = dir("_reverse", 1);
  return n;
}

// ---- invalid input ----------------------------------------------------------------------------------

TEST(BiGru, InvalidParamsNameTheField) {
  const Net n = make_net(6, 4, 1);
  struct Case {
    const char* what;
    void (*spoil)(bigru::Params&);
    const char* field;
  };
  const Case cases[] = {
      {"input", [](bigru::Params& p) { p.input = 0; }, "input"},
      {"hidden", [](bigru::Params& p) { p.hidden = -1; }, "hidden"},
      {"forward w_ih", [](bigru::Params& p) { p.forward.w_ih = nullptr; }, "forward.w_ih"},
      {"forward w_hh", [](bigru::Params& p) { p.forward.w_hh = nullptr; }, "forward.w_hh"},
      {"forward b_ih", [](bigru::Params& p) { p.forward.b_ih = nullptr; }, "forward.b_ih"},
      {"forward b_hh", [](bigru::Params& p) { p.forward.b_hh = nullptr; }, "forward.b_hh"},
      {"forward h0", [](bigru::Params& p) { p.forward.h0 = nullptr; }, "forward.h0"},
      {"backward w_ih", [](bigru::Params& p) { p.backward.w_ih = nullptr; }, "backward.w_ih"},
      {"backward h0", [](bigru::Params& p) { p.backward.h0 = nullptr; }, "backward.h0"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    bigru::Params p = n.params;
    c.spoil(p);
    expect_error_with([&] { p.validate("text_enc.gru"); }, {"text_enc.gru", c.field});
    expect_error_with([&] { bigru::BiGru g(p, "text_enc.gru"); }, {"text_enc.gru", c.field});
  }
  {
    std::vector<float> w(n.params.backward.w_hh, n.params.backward.w_hh + 3 * 4 * 4);
    w[5] = NAN;
    bigru::Params p = n.params;
    p.backward.w_hh = w.data();
    expect_error_with([&] { bigru::BiGru g(p, "text_enc.gru"); }, {"text_enc.gru backward w_hh", "non-finite"});
    std::vector<float> h0(4, 0.0f);
    h0[2] = INFINITY;
    p = n.params;
    p.forward.h0 = h0.data();
    expect_error_with([&] { bigru::BiGru g(p, "text_enc.gru"); }, {"text_enc.gru forward", "h0"});
  }
  const bigru::BiGru g(n.params, "text_enc.gru");
  std::vector<float> x(6 * 3, 0.1f), seq(3 * 8), last(8);
  expect_error_with([&] { g.run(x.data(), 0, seq.data(), last.data(), "caption 4"); }, {"caption 4", "steps"});
  expect_error_with([&] { g.run(nullptr, 3, seq.data(), last.data(), "caption 4"); }, {"caption 4", "no data"});
  // run_many: no sequence, then each bad field of one sequence among good ones.
  using Sequence = bigru::BiGru::Sequence;
  expect_error_with([&] { g.run_many(nullptr, 0, "motions"); }, {"motions", "none given"});
  const Sequence good{x.data(), 3, last.data()};
  const Sequence bad[] = {{x.data(), 0, last.data()}, {nullptr, 3, last.data()}, {x.data(), 3, nullptr}};
  const char* fields[] = {"sequence 1 steps", "sequence 1 inputs", "sequence 1 last"};
  for (std::size_t k = 0; k < std::size(bad); ++k) {
    const Sequence two[] = {good, bad[k]};
    expect_error_with([&] { g.run_many(two, 2, "motions"); }, {"motions", fields[k]});
  }
}

// ---- against torch ------------------------------------------------------------------------------------

TEST(BiGru, EqualsTorchsPackedGruAtTheEdgesOfTheLength) {
  struct Size {
    std::int64_t input, hidden;
  };
  // The text encoders' size (dim_text_hidden 512 after input_emb), the motion encoder's (1024 in
  // the evaluator: movement latent 512 -> hidden 1024 is the official dim_motion_hidden), a small odd one.
  const Size sizes[] = {{512, 512}, {512, 1024}, {13, 7}};
  const std::int64_t lengths[] = {22, 1, 2, 8, 9, 17};  // one padded batch: the longest first
  for (const Size& s : sizes) {
    Net n = make_net(s.input, s.hidden, 3);
    const bigru::BiGru g(n.params, "gru");
    EXPECT_EQ(g.input(), s.input);
    EXPECT_EQ(g.hidden(), s.hidden);
    const auto batch = static_cast<std::int64_t>(std::size(lengths));
    torch::manual_seed(11);
    const torch::Tensor x = torch::randn({batch, lengths[0], s.input});
    const torch::Tensor lens = torch::tensor(std::vector<std::int64_t>(std::begin(lengths), std::end(lengths)));
    nets::BiGruOutput want;
    {
      torch::NoGradGuard no_grad;
      want = nets::run_bigru(n.gru, n.hidden, x, lens, /*want_sequence=*/true);
    }
    for (std::int64_t b = 0; b < batch; ++b) {
      const std::int64_t len = lengths[b];
      SCOPED_TRACE(std::to_string(s.input) + "->" + std::to_string(s.hidden) + ", length " + std::to_string(len));
      const torch::Tensor xb = x[b].narrow(0, 0, len).contiguous();
      std::vector<float> seq(static_cast<std::size_t>(len * 2 * s.hidden)), last(static_cast<std::size_t>(2 * s.hidden));
      g.run(xb.data_ptr<float>(), len, seq.data(), last.data(), "test");
      EXPECT_LT(test::max_rel_diff(seq.data(), want.sequence[b].narrow(0, 0, len)), 1e-5);
      EXPECT_LT(test::max_rel_diff(last.data(), want.last[b]), 1e-5);
      // Without the sequence, the same last states.
      std::vector<float> last_only(last.size());
      g.run(xb.data_ptr<float>(), len, nullptr, last_only.data(), "test");
      EXPECT_EQ(last_only, last);
    }
  }
}

// Several sequences at once (the evaluator's motions, a batch of them a chunk): each sequence's last
// states equal run()'s of it alone, bit for bit, in any order of lengths and with ties, at the
// motion encoder's size and a small odd one.
TEST(BiGru, ManySequencesAtOnceEqualEachAloneBitForBit) {
  struct Size {
    std::int64_t input, hidden;
  };
  const Size sizes[] = {{512, 1024}, {13, 7}};
  const std::vector<std::int64_t> lengths = {5, 1, 49, 3, 49, 2, 17, 5, 9};
  for (const Size& s : sizes) {
    SCOPED_TRACE(std::to_string(s.input) + "->" + std::to_string(s.hidden));
    const Net n = make_net(s.input, s.hidden, 5);
    const bigru::BiGru g(n.params, "gru");
    torch::manual_seed(13);
    std::vector<torch::Tensor> xs;
    for (std::int64_t len : lengths) xs.push_back(torch::randn({len, s.input}));
    for (std::size_t count : {std::size_t{1}, std::size_t{2}, lengths.size()}) {
      std::vector<std::vector<float>> lasts(count, std::vector<float>(static_cast<std::size_t>(2 * s.hidden), NAN));
      std::vector<bigru::BiGru::Sequence> seqs;
      for (std::size_t b = 0; b < count; ++b) seqs.push_back({xs[b].data_ptr<float>(), lengths[b], lasts[b].data()});
      g.run_many(seqs.data(), seqs.size(), "motions");
      for (std::size_t b = 0; b < count; ++b) {
        std::vector<float> alone(static_cast<std::size_t>(2 * s.hidden));
        g.run(xs[b].data_ptr<float>(), lengths[b], nullptr, alone.data(), "alone");
        EXPECT_EQ(lasts[b], alone) << count << " sequences, sequence " << b << " of length " << lengths[b];
      }
    }
  }
}

}  // namespace
}  // namespace t2m
