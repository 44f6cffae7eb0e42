#include "model/gru_gates.h"

#include <string>

#include "model/vector_math.h"
#include "skeleton/error.h"

namespace t2m::gru {

namespace {

// The loop each path compiles with its own vector width; always inline, so each copy is vectorised
// for the target of the function it sits in.
__attribute__((always_inline)) inline void update_units(const float* gi, const float* gh, std::int64_t n,
                                                        std::int64_t begin, std::int64_t end, const float* h,
                                                        float* h_next) {
  for (std::int64_t j = begin; j < end; ++j) {
    const float reset = vmath::sigmoid(gh[j] + gi[j]);
    const float input = vmath::sigmoid(gh[n + j] + gi[n + j]);
    const float fresh = vmath::tanh(gi[2 * n + j] + gh[2 * n + j] * reset);
    h_next[j] = (h[j] - fresh) * input + fresh;
  }
}

void update_portable(const float* gi, const float* gh, std::int64_t n, std::int64_t begin, std::int64_t end,
                     const float* h, float* h_next) {
  update_units(gi, gh, n, begin, end, h, h_next);
}

#if defined(__x86_64__) || defined(__i386__)
// No "fma" in either target: a * b + c must stay two roundings (see the header).
__attribute__((target("avx2"))) void update_avx2(const float* gi, const float* gh, std::int64_t n,
                                                 std::int64_t begin, std::int64_t end, const float* h,
                                                 float* h_next) {
  update_units(gi, gh, n, begin, end, h, h_next);
}
__attribute__((target("avx512f,avx512dq,avx512vl,avx512bw,avx2"))) void update_avx512(
    const float* gi, const float* gh, std::int64_t n, std::int64_t begin, std::int64_t end, const float* h,
    float* h_next) {
  update_units(gi, gh, n, begin, end, h, h_next);
}
#else
// No such paths off x86 (gemv::supports refuses them before any call).
constexpr auto update_avx2 = update_portable;
constexpr auto update_avx512 = update_portable;
#endif

}  // namespace

void update(gemv::Isa isa, const float* gi, const float* gh, std::int64_t hidden, std::int64_t begin,
            std::int64_t end, const float* h, float* h_next) {
  if (!gemv::supports(isa)) fail("", "isa", std::string("the GRU update has no ") + gemv::isa_name(isa) + " path on this CPU");
  if (hidden < 1 || begin < 0 || end > hidden || begin > end)
    fail("", "GRU update", "units [" + std::to_string(begin) + ", " + std::to_string(end) + ") of " +
                               std::to_string(hidden) + ": give 0 <= begin <= end <= hidden, hidden >= 1");
  if (gi == nullptr || gh == nullptr || h == nullptr || h_next == nullptr) fail("", "GRU update", "no data");
  switch (isa) {
    case gemv::Isa::kPortable: return update_portable(gi, gh, hidden, begin, end, h, h_next);
    case gemv::Isa::kAvxVnni:  // the AVX2 code (only int8 products differ)
    case gemv::Isa::kAvx2: return update_avx2(gi, gh, hidden, begin, end, h, h_next);
    case gemv::Isa::kAvx512: return update_avx512(gi, gh, hidden, begin, end, h, h_next);
  }
}

void update(const float* gi, const float* gh, std::int64_t hidden, std::int64_t begin, std::int64_t end,
            const float* h, float* h_next) {
  update(gemv::chosen_isa(), gi, gh, hidden, begin, end, h, h_next);
}

}  // namespace t2m::gru
