// unrolled<N>(f): f(std::integral_constant<int, i>) for i = 0 .. N-1, written out at compile time.
// The kernels index their accumulator arrays with these constants: with plain loops GCC 12 kept
// such arrays on the stack and stored every accumulator at every iteration.
#pragma once

#include <type_traits>
#include <utility>

namespace t2m {

template <typename F, int... I>
__attribute__((always_inline)) inline void unrolled_over(F&& f, std::integer_sequence<int, I...>) {
  (f(std::integral_constant<int, I>{}), ...);
}
template <int N, typename F>
__attribute__((always_inline)) inline void unrolled(F&& f) {
  unrolled_over(f, std::make_integer_sequence<int, N>{});
}

}  // namespace t2m
