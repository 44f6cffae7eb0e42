#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer (build-asan; CI runs
# this through scripts/test.sh), and the code that shares state between threads under
# ThreadSanitizer: the folder converter of `t2m motion convert` (build-tsan, run by fault_test
# through the t2m binary), the dataset builder's pool (dataset_build_test) and the viewer's
# generation worker (generation_worker_test) in build-tsan-model.
#   scripts/test_sanitize.sh [asan|tsan|all]      (default all)
# Environment: T2M_JOBS (default 2), T2M_SHARED_DIR (default ../shared).
#
# Leaks: LeakSanitizer stays on, with scripts/lsan.supp silencing libtorch's and Mesa's
# process-lifetime allocations (registries, thread pools, JIT state: not built with ASan, so not
# ours to fix); a leak in our code still fails the test.
# TSan: the tests it runs are torch-free (libtorch is not TSan-instrumented): our own threads, the
# runtime's pool through whole generations on two threads (the pipeline alone, and the viewer's
# worker with its requests and cancels from the test's thread).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
what=${1:-all}
jobs=${T2M_JOBS:-2}
shared=${T2M_SHARED_DIR:-$root/../shared}
# shellcheck source=scripts/ccache_env.sh
source "$root/scripts/ccache_env.sh"
common=("${T2M_LAUNCHER[@]}" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DT2M_BUILD_BENCH=OFF -DT2M_SHARED_DIR="$shared")

stamp() { date +%s; }

if [ "$what" = asan ] || [ "$what" = all ]; then
  t0=$(stamp)
  # -O1 -g1 (line tables), asserts on: compiling skeleton/kinematics.cpp took 3.2 s of CPU this
  # way against 5.1 s at RelWithDebInfo's -O2 -g (Release -O3: 2.5 s), and ASan reports still
  # name file and line. The difference decides whether CI's two passes fit in 30 minutes.
  cmake -S "$root" -B "$root/build-asan" "${common[@]}" -DT2M_SANITIZE=ON \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1" >/dev/null
  ninja -C "$root/build-asan" -j "$jobs"
  t1=$(stamp)
  # shellcheck source=scripts/sanitizer_env.sh
  source "$root/scripts/sanitizer_env.sh"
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
  # The dataset builder's pool, the runtime's pool, the generation pipeline on two threads and the
  # generation worker: model/ is configured (libtorch found); only these tests are built, all
  # torch-free (generation runs without libtorch).
  model_tests=(dataset_build_test thread_pool_test generation_torch_free_test)
  model_filter='^DatasetBuild|^ThreadPool|^RuntimeThreads|^GenerationWithoutTorch'
  if [ -f "$root/tests/generation_worker_test.cpp" ]; then
    model_tests+=(generation_worker_test)
    model_filter+='|^GenerationWorker'
  fi
  cmake -S "$root" -B "$root/build-tsan-model" "${common[@]}" -DT2M_TSAN=ON -DT2M_BUILD_RENDER=OFF >/dev/null
  ninja -C "$root/build-tsan-model" -j "$jobs" "${model_tests[@]}"
  t1=$(stamp)
  (cd "$root/build-tsan" && ctest --output-on-failure -j "$jobs" --timeout 1800 -R '^CliFaults')
  (cd "$root/build-tsan-model" && ctest --output-on-failure -j "$jobs" --timeout 1800 -R "$model_filter")
  t2=$(stamp)
  echo "tsan: build $((t1 - t0)) s, tests $((t2 - t1)) s"
fi
