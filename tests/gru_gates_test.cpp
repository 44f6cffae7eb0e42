// model/gru_gates.h: every invalid input first (a path the CPU lacks, units outside the cell, no
// data), then cases at the edges (one unit, ranges the vectors do not divide, in place, saturating
// and non-finite gates), each path against one unit at a time and against every other path, bit
// for bit.
#include "model/gru_gates.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "model/vector_math.h"
#include "expect_error.h"

namespace {

using t2m::gemv::Isa;
namespace vmath = t2m::vmath;

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr Isa kIsas[] = {Isa::kPortable, Isa::kAvx2, Isa::kAvxVnni, Isa::kAvx512};

std::uint32_t bits(float v) {
  std::uint32_t u;
  std::memcpy(&u, &v, sizeof u);
  return u;
}

// at::gru_cell's arithmetic for unit j, one call at a time (kept out of any vectorised loop).
[[gnu::noinline]] float unit_alone(const float* gi, const float* gh, std::int64_t n, std::int64_t j, float h) {
  const float reset = vmath::sigmoid(gh[j] + gi[j]);
  const float input = vmath::sigmoid(gh[n + j] + gi[n + j]);
  const float fresh = vmath::tanh(gi[2 * n + j] + gh[2 * n + j] * reset);
  return (h - fresh) * input + fresh;
}

struct Cell {
  std::int64_t hidden;
  std::vector<float> gi, gh, h;
};

Cell random_cell(std::int64_t hidden, unsigned seed, float spread) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal(0.0f, spread);
  Cell c{hidden, std::vector<float>(3 * hidden), std::vector<float>(3 * hidden), std::vector<float>(hidden)};
  for (float& v : c.gi) v = normal(rng);
  for (float& v : c.gh) v = normal(rng);
  for (float& v : c.h) v = std::tanh(normal(rng));
  return c;
}

TEST(GruUpdateInvalid, APathTheCpuLacksIsAnError) {
  Cell c = random_cell(8, 1, 1.0f);
  std::vector<float> out(8);
  bool any = false;
  for (Isa isa : kIsas) {
    if (t2m::gemv::supports(isa)) continue;
    any = true;
    t2m::test::expect_error_with(
        [&] { t2m::gru::update(isa, c.gi.data(), c.gh.data(), 8, 0, 8, c.h.data(), out.data()); },
        {"isa", t2m::gemv::isa_name(isa)});
  }
  if (!any) GTEST_SKIP() << "this CPU has every path";
}

TEST(GruUpdateInvalid, UnitsOutsideTheCellOrNoDataAreErrors) {
  Cell c = random_cell(8, 2, 1.0f);
  std::vector<float> out(8, 5.0f);
  const float* gi = c.gi.data();
  const float* gh = c.gh.data();
  const float* h = c.h.data();
  struct Bad {
    std::int64_t hidden, begin, end;
    const char* what;
  };
  for (const Bad& b : {Bad{0, 0, 0, "hidden 0"}, Bad{8, -1, 4, "begin below 0"}, Bad{8, 0, 9, "end past hidden"},
                       Bad{8, 5, 4, "begin past end"}}) {
    SCOPED_TRACE(b.what);
    t2m::test::expect_error_with([&] { t2m::gru::update(gi, gh, b.hidden, b.begin, b.end, h, out.data()); },
                                 {"GRU update", "of " + std::to_string(b.hidden)});
  }
  for (int missing = 0; missing < 4; ++missing) {
    SCOPED_TRACE(missing);
    t2m::test::expect_error_with(
        [&] {
          t2m::gru::update(missing == 0 ? nullptr : gi, missing == 1 ? nullptr : gh, 8, 0, 8,
                           missing == 2 ? nullptr : h, missing == 3 ? nullptr : out.data());
        },
        {"GRU update", "no data"});
  }
  for (float v : out) EXPECT_EQ(v, 5.0f);  // nothing written by a refused call
}

TEST(GruUpdateEdges, AnEmptyRangeWritesNothing) {
  Cell c = random_cell(8, 3, 1.0f);
  std::vector<float> out(8, 5.0f);
  for (Isa isa : kIsas) {
    if (!t2m::gemv::supports(isa)) continue;
    t2m::gru::update(isa, c.gi.data(), c.gh.data(), 8, 3, 3, c.h.data(), out.data());
    for (float v : out) EXPECT_EQ(v, 5.0f);
  }
}

// Table: hidden sizes and ranges that vectors of 4, 8 and 16 do and do not divide, starting
// anywhere; gates of small and of saturating size. Every path, unit for unit, equals one call at a
// time; only [begin, end) is written.
TEST(GruUpdateTable, EveryPathGivesTheBitsOfOneUnitAtATime) {
  struct Case {
    std::int64_t hidden, begin, end;
    float spread;
  };
  const Case cases[] = {{1, 0, 1, 1.0f},     {7, 0, 7, 1.0f},      {16, 0, 16, 1.0f},  {17, 1, 17, 3.0f},
                        {33, 5, 30, 0.1f},   {64, 32, 64, 1.0f},   {100, 0, 100, 30.0f}, {1024, 0, 1024, 2.0f},
                        {1024, 992, 1024, 2.0f}, {1024, 13, 781, 8.0f}};
  unsigned seed = 10;
  for (const Case& k : cases) {
    SCOPED_TRACE("hidden " + std::to_string(k.hidden) + " [" + std::to_string(k.begin) + ", " + std::to_string(k.end) + ")");
    const Cell c = random_cell(k.hidden, seed++, k.spread);
    for (Isa isa : kIsas) {
      if (!t2m::gemv::supports(isa)) continue;
      SCOPED_TRACE(t2m::gemv::isa_name(isa));
      std::vector<float> out(static_cast<std::size_t>(k.hidden), 5.0f);
      t2m::gru::update(isa, c.gi.data(), c.gh.data(), k.hidden, k.begin, k.end, c.h.data(), out.data());
      for (std::int64_t j = 0; j < k.hidden; ++j) {
        const float want = j >= k.begin && j < k.end ? unit_alone(c.gi.data(), c.gh.data(), k.hidden, j, c.h[j]) : 5.0f;
        ASSERT_EQ(bits(out[j]), bits(want)) << "unit " << j;
      }
    }
  }
}

TEST(GruUpdateEdges, InPlaceEqualsASeparateOutput) {
  const Cell c = random_cell(70, 4, 2.0f);
  for (Isa isa : kIsas) {
    if (!t2m::gemv::supports(isa)) continue;
    SCOPED_TRACE(t2m::gemv::isa_name(isa));
    std::vector<float> out(70), h = c.h;
    t2m::gru::update(isa, c.gi.data(), c.gh.data(), 70, 3, 67, c.h.data(), out.data());
    t2m::gru::update(isa, c.gi.data(), c.gh.data(), 70, 3, 67, h.data(), h.data());
    for (std::int64_t j = 0; j < 70; ++j)
      ASSERT_EQ(bits(h[j]), bits(j >= 3 && j < 67 ? out[j] : c.h[j])) << "unit " << j;
  }
}

TEST(GruUpdateEdges, SaturatedAndNonFiniteGatesGiveTheSameBitsOnEveryPath) {
  // Each of the 3 gates' sums at an extreme in turn, in units the vectors' remainders cover too.
  const float extremes[] = {kInf, -kInf, kNaN, 1e30f, -1e30f, 88.0f, -88.0f, 0.0f, -0.0f};
  const std::int64_t n = 9 * 3 + 2;
  Cell c = random_cell(n, 5, 1.0f);
  for (std::int64_t j = 0; j < 27; ++j) c.gi[static_cast<std::size_t>((j % 3) * n + j)] = extremes[j / 3];
  c.h[n - 1] = kNaN;
  std::vector<float> want(static_cast<std::size_t>(n));
  for (std::int64_t j = 0; j < n; ++j) want[j] = unit_alone(c.gi.data(), c.gh.data(), n, j, c.h[j]);
  // NaN in h stays NaN out.
  EXPECT_TRUE(std::isnan(want[n - 1]));
  for (Isa isa : kIsas) {
    if (!t2m::gemv::supports(isa)) continue;
    SCOPED_TRACE(t2m::gemv::isa_name(isa));
    std::vector<float> out(static_cast<std::size_t>(n));
    t2m::gru::update(isa, c.gi.data(), c.gh.data(), n, 0, n, c.h.data(), out.data());
    for (std::int64_t j = 0; j < n; ++j) ASSERT_EQ(bits(out[j]), bits(want[j])) << "unit " << j;
  }
}

}  // namespace
