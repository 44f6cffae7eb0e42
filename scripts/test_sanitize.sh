#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer (build-asan), and the
# code that shares state between threads under ThreadSanitizer: the folder converter of
# `t2m motion convert` (build-tsan, run by fault_test through the t2m binary) and the dataset
# builder's pool (build-tsan-dataset, dataset_build_test).
#   scripts/test_sanitize.sh [asan|tsan|all]      (default all)
# Environment: T2M_JOBS (default 2), T2M_SHARED_DIR (default ../shared).
#
# Leaks: LeakSanitizer stays on, with scripts/lsan.supp silencing libtorch's and Mesa's
# process-lifetime allocations (registries, thread pools, JIT state: not built with ASan, so not
# ours to fix); a leak in our code still fails the test.
# TSan: libtorch is not TSan-instrumented (its OpenMP pool would report races TSan cannot see
# through), so only torch-free targets run under TSan.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
what=${1:-all}
jobs=${T2M_JOBS:-2}
shared=${T2M_SHARED_DIR:-$root/../shared}
common=(-G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DT2M_BUILD_BENCH=OFF -DT2M_SHARED_DIR="$shared")

stamp() { date +%s; }

if [ "$what" = asan ] || [ "$what" = all ]; then
  t0=$(stamp)
  cmake -S "$root" -B "$root/build-asan" "${common[@]}" -DT2M_SANITIZE=ON >/dev/null
  ninja -C "$root/build-asan" -j "$jobs"
  t1=$(stamp)
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:halt_on_error=1:strict_string_checks=1
  export LSAN_OPTIONS=suppressions=$root/scripts/lsan.supp:print_suppressions=0
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  (cd "$root/build-asan" && ctest --output-on-failure -j "$jobs" --timeout 1800)
  t2=$(stamp)
  echo "asan: build $((t1 - t0)) s, tests $((t2 - t1)) s"
fi

if [ "$what" = tsan ] || [ "$what" = all ]; then
  # halt_on_error: the first race fails the test (and a t2m child's exit code, 66, fails fault_test).
  export TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1
  t0=$(stamp)
  # The folder converter: the torch-free t2m (motion commands) driven by fault_test, whose
  # CliFaults tests convert a folder on two threads (a race makes t2m exit 66 and fail them).
  cmake -S "$root" -B "$root/build-tsan" "${common[@]}" -DT2M_TSAN=ON -DT2M_BUILD_MODEL=OFF \
    -DT2M_BUILD_RENDER=OFF >/dev/null
  ninja -C "$root/build-tsan" -j "$jobs" t2m fault_test
  # The dataset builder's pool: model/ is configured (it needs libtorch found) but only the
  # torch-free dataset_build_test is built.
  cmake -S "$root" -B "$root/build-tsan-dataset" "${common[@]}" -DT2M_TSAN=ON -DT2M_BUILD_APP=OFF \
    -DT2M_BUILD_RENDER=OFF >/dev/null
  ninja -C "$root/build-tsan-dataset" -j "$jobs" dataset_build_test
  t1=$(stamp)
  (cd "$root/build-tsan" && ctest --output-on-failure -j "$jobs" --timeout 1800 -R '^CliFaults')
  (cd "$root/build-tsan-dataset" && ctest --output-on-failure -j "$jobs" --timeout 1800 -R '^DatasetBuild')
  t2=$(stamp)
  echo "tsan: build $((t1 - t0)) s, tests $((t2 - t1)) s"
fi
