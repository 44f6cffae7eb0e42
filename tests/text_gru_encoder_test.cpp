// model/text_gru_encoder: the torch-free front of the text encoders, after its bad inputs, against
// the generator's torch TextEncoderBiGRU (its word states, with the official flip of the backward
// half, and its sentence state) within 1e-5, for captions of 1 to 22 words in one padded batch.
// scripts/test.sh runs it once more on each other kernel path (T2M_ISA=portable, and avx2 where auto is avx512).
#include "model/text_gru_encoder.h"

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
  nets::TextEncoderBiGRU module{nullptr};
  textenc::Params params;
};

Net make_net(std::int64_t word, std::int64_t pos, std::int64_t hidden, std::uint64_t seed) {
  torch::manual_seed(seed);
  Net n;
  n.module = nets::TextEncoderBiGRU(word, pos, hidden);
  n.module->eval();
  auto& m = *n.module;
  auto& p = n.params;
  p.pos_emb = {m.pos_emb->weight.data_ptr<float>(), m.pos_emb->bias.data_ptr<float>(), word, pos};
  p.input_emb = {m.input_emb->weight.data_ptr<float>(), m.input_emb->bias.data_ptr<float>(), hidden, word};
  auto params = m.gru->named_parameters();
  auto dir = [&](const std::string& suffix, std::int64_t which) {
    bigru::DirectionParams d;
    d.w_ih = params["weight_ih_l0" + suffix].data_ptr<float>();
    d.w_hh = params["weight_hh_l0" + suffix].data_ptr<float>();
    d.b_ih = params["bias_ih_l0" + suffix].data_ptr<float>();
    d.b_hh = params["bias_hh_l0" + suffix].data_ptr<float>();
    d.h0 = m.hidden[which][0].data_ptr<float>();
    return d;
  };
  p.gru.input = hidden;
  p.gru.hidden = hidden;
  p.gru.forward = dir("", 0);
  p.gru.backward = dir("_reverse", 1);
  return n;
}

// ---- invalid input ----------------------------------------------------------------------------------

TEST(TextGruEncoder, InvalidParamsNameTheField) {
  const Net n = make_net(6, 3, 4, 1);
  struct Case {
    const char* what;
    void (*spoil)(textenc::Params&);
    std::vector<std::string> parts;
  };
  const Case cases[] = {
      {"pos_emb weight", [](textenc::Params& p) { p.pos_emb.weight = nullptr; }, {"pos_emb.weight"}},
      {"pos_emb bias", [](textenc::Params& p) { p.pos_emb.bias = nullptr; }, {"pos_emb.bias"}},
      {"pos_emb size", [](textenc::Params& p) { p.pos_emb.in = 0; }, {"pos_emb", "at least one"}},
      {"input_emb weight", [](textenc::Params& p) { p.input_emb.weight = nullptr; }, {"input_emb.weight"}},
      {"input_emb size", [](textenc::Params& p) { p.input_emb.out = -1; }, {"input_emb", "at least one"}},
      {"chain words", [](textenc::Params& p) { p.input_emb.in = 5; }, {"input_emb", "pos_emb gives 6"}},
      {"chain gru", [](textenc::Params& p) { p.gru.input = 3; }, {"gru", "input_emb gives 4"}},
      {"gru weights", [](textenc::Params& p) { p.gru.backward.w_hh = nullptr; }, {"gru", "backward.w_hh"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    textenc::Params p = n.params;
    c.spoil(p);
    std::vector<std::string> parts = c.parts;
    parts.insert(parts.begin(), "text_enc");
    expect_error_with([&] { p.validate("text_enc"); }, parts);
    expect_error_with([&] { textenc::Encoder e(p, "text_enc"); }, parts);
  }
  const textenc::Encoder e(n.params, "text_enc");
  EXPECT_EQ(e.word_size(), 6);
  EXPECT_EQ(e.pos_size(), 3);
  EXPECT_EQ(e.hidden(), 4);
  std::vector<float> w(6 * 2, 0.1f), pos(3 * 2, 0.0f), seq(2 * 8), last(8);
  expect_error_with([&] { e.run(w.data(), pos.data(), 0, seq.data(), last.data(), "caption 3"); }, {"caption 3", "length"});
  expect_error_with([&] { e.run(nullptr, pos.data(), 2, seq.data(), last.data(), "caption 3"); }, {"caption 3", "no data"});
  expect_error_with([&] { e.run(w.data(), nullptr, 2, seq.data(), last.data(), "caption 3"); }, {"caption 3", "no data"});
}

// ---- against the torch module ----------------------------------------------------------------------------

TEST(TextGruEncoder, EqualsTheGeneratorsTextEncoder) {
  // The official sizes (300-d words, 15 part-of-speech classes, dim_text_hidden 512).
  Net n = make_net(300, 15, 512, 5);
  const textenc::Encoder e(n.params, "text_enc");
  const std::vector<std::int64_t> lengths = {22, 1, 2, 8, 9, 13};
  const auto batch = static_cast<std::int64_t>(lengths.size());
  torch::manual_seed(9);
  const torch::Tensor words = torch::randn({batch, 22, 300});
  // One-hot parts of speech, as the tokenizer gives them.
  const torch::Tensor pos = torch::one_hot(torch::randint(0, 15, {batch, 22}), 15).to(torch::kFloat32);
  torch::Tensor word_hids, sentence;
  {
    torch::NoGradGuard no_grad;
    std::tie(word_hids, sentence) = n.module->forward(words, pos, torch::tensor(lengths));
  }
  const std::int64_t h = 512;
  for (std::int64_t b = 0; b < batch; ++b) {
    const std::int64_t len = lengths[static_cast<std::size_t>(b)];
    SCOPED_TRACE("length " + std::to_string(len));
    const torch::Tensor wb = words[b].narrow(0, 0, len).contiguous(), pb = pos[b].narrow(0, 0, len).contiguous();
    std::vector<float> seq(static_cast<std::size_t>(len * 2 * h)), last(static_cast<std::size_t>(2 * h));
    e.run(wb.data_ptr<float>(), pb.data_ptr<float>(), len, seq.data(), last.data(), "test");
    EXPECT_LT(test::max_rel_diff(last.data(), sentence[b]), 1e-5);
    // The module's word states: forward half as is, backward half flipped within the length.
    std::vector<float> flipped(seq.size());
    for (std::int64_t t = 0; t < len; ++t)
      for (std::int64_t j = 0; j < h; ++j) {
        flipped[static_cast<std::size_t>(t * 2 * h + j)] = seq[static_cast<std::size_t>(t * 2 * h + j)];
        flipped[static_cast<std::size_t>(t * 2 * h + h + j)] = seq[static_cast<std::size_t>((len - 1 - t) * 2 * h + h + j)];
      }
    EXPECT_LT(test::max_rel_diff(flipped.data(), word_hids[b].narrow(0, 0, len)), 1e-5);
  }
}

}  // namespace
}  // namespace t2m
