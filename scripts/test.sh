#!/usr/bin/env bash
# The README's test command (and CI's): installs the Debian packages, builds everything and runs
# the whole suite, then builds it again with AddressSanitizer + UBSan (build-asan) and runs the
# whole suite once more under them (scripts/test_sanitize.sh asan, LeakSanitizer with
# scripts/lsan.supp), and last fuzzes every parser for a short bounded time after replaying its
# seeds (scripts/fuzz.sh -t 10: 12 targets, about 3 minutes with the build). T2M_ASAN=0 and
# T2M_FUZZ=0 skip those passes for a quick local run.
# Golden data is read from ../shared when present; tests that need it skip otherwise.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/setup.sh"
export T2M_BUILD_DIR=${T2M_BUILD_DIR:-$root/build}
# Benchmarks are not needed to test (scripts/run.sh builds them).
bash "$root/scripts/build.sh" -DT2M_BUILD_BENCH=OFF
(cd "$T2M_BUILD_DIR" && ctest --output-on-failure -j "$(nproc)" --timeout 900)
# The exactness tests (kernels, the official fixtures within 1e-5, sample k independent of N and
# threads, auto = fp32 bit for bit) once more on each other kernel path forced (T2M_ISA): portable,
# as a CPU without AVX2 runs them; avx2 where a wider path is auto (AVX-512 or AVX-VNNI); avxvnni
# where the CPU has it and auto is avx512. About a minute a path.
has() { grep -qw "$1" /proc/cpuinfo 2>/dev/null; }
avx512=0
if has avx512_vnni && has avx512bw && has avx512vl && has avx512dq; then avx512=1; fi
isas=(portable)
if has avx2 && { [ "$avx512" = 1 ] || has avx_vnni; }; then isas+=(avx2); fi
if [ "$avx512" = 1 ] && has avx_vnni; then isas+=(avxvnni); fi
for isa in "${isas[@]}"; do
  for t in batched_gemv_test panel_gemm_test linear_rows_test snippet_decoder_test snippet_encoder_test bigru_test text_gru_encoder_test length_estimator_test matching_encoders_test nets_test sampler_test; do
    echo "T2M_ISA=$isa $t"
    T2M_ISA=$isa "$T2M_BUILD_DIR/tests/$t" --gtest_brief=1
  done
done
if [ "${T2M_ASAN:-1}" != 0 ]; then
  T2M_JOBS=${T2M_JOBS:-$(nproc)} bash "$root/scripts/test_sanitize.sh" asan
fi
if [ "${T2M_FUZZ:-1}" != 0 ]; then
  T2M_JOBS=${T2M_JOBS:-$(nproc)} bash "$root/scripts/fuzz.sh" -t "${T2M_FUZZ_SECONDS:-10}"
fi
