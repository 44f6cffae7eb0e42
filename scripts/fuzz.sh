#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/) with clang and runs each for a fixed time, one after the
# other (the CPU is shared), after replaying its seed corpus. A crash is reported, its input saved
# as build-fuzz/crashes/<target>/crash-* and the script goes on, exiting 1 at the end. Copy the
# input to tests/fuzz_regressions/<target>/ so tests/fuzz_regressions_test.cpp replays it in every
# normal build (and under ASan in scripts/test_sanitize.sh).
#   scripts/fuzz.sh [-t SECONDS_PER_TARGET] [-r] [TARGET...]
#     -t N   fuzz each target N seconds (default 60; CI: 20)
#     -r     only replay the corpora (no fuzzing)
#   T2M_FUZZ_BUILD_DIR (default build-fuzz) and T2M_SHARED_DIR (default ../shared) are honoured.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=60
replay_only=0
while getopts "t:r" opt; do
  case $opt in
    t) seconds=$OPTARG ;;
    r) replay_only=1 ;;
    *) echo "usage: $0 [-t seconds] [-r] [target...]" >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
build=${T2M_FUZZ_BUILD_DIR:-$root/build-fuzz}
shared=${T2M_SHARED_DIR:-$root/../shared}
# shellcheck source=scripts/ccache_env.sh
source "$root/scripts/ccache_env.sh"

if [ ! -f "$build/build.ninja" ]; then
  CC=clang CXX=clang++ cmake -S "$root" -B "$build" "${T2M_LAUNCHER[@]}" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DT2M_FUZZ=ON \
    -DT2M_BUILD_MODEL=OFF -DT2M_BUILD_RENDER=OFF -DT2M_BUILD_APP=OFF -DT2M_BUILD_TESTS=OFF -DT2M_BUILD_BENCH=OFF \
    -DT2M_SHARED_DIR="$shared" >/dev/null
fi
ninja -C "$build" -j "${T2M_JOBS:-2}" fuzzers

targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  for f in "$root"/fuzz/*_fuzz.cpp; do targets+=("$(basename "$f" _fuzz.cpp)"); done
fi

# Large seeds read at run time from ../shared (never copied into the repo).
extra_seeds() {
  case $1 in
    npy) ls "$shared"/data/humanml3d/new_joint_vecs/*.npy "$shared"/data/humanml3d/new_joints/*.npy \
            "$shared"/data/humanml3d/Std.npy 2>/dev/null || true ;;
    bvh) ls /usr/share/assimp/models/BVH/*.bvh 2>/dev/null || true ;;
    safetensors) ls "$shared"/reference/fixtures/official_modules/*.safetensors \
                    "$shared"/reference/fixtures/process_file/*.safetensors 2>/dev/null || true ;;
    text_line) ls "$shared"/data/humanml3d/texts/*.txt 2>/dev/null || true ;;
    label_json) ls "$shared"/data/bandai-namco/dataset-1/data/*.json 2>/dev/null | head -50 || true ;;
  esac
}

# ASan and UBSan stop at the first error; malloc_limit catches a small input reserving gigabytes.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
status=0
for t in "${targets[@]}"; do
  exe="$build/fuzz/fuzz_$t"
  seeds="$root/fuzz/corpus/$t"
  [ -x "$exe" ] || { echo "fuzz.sh: no target $t" >&2; exit 2; }
  work="$build/corpus/$t"
  crashes="$build/crashes/$t"
  mkdir -p "$work" "$crashes"
  regress=()
  [ -d "$root/tests/fuzz_regressions/$t" ] && regress=("$root/tests/fuzz_regressions/$t")
  # libFuzzer takes folders: the shared files are linked into one of their own.
  extra=()
  mapfile -t shared_files < <(extra_seeds "$t")
  if [ ${#shared_files[@]} -gt 0 ]; then
    rm -rf "$build/shared-seeds/$t" && mkdir -p "$build/shared-seeds/$t"
    i=0
    for f in "${shared_files[@]}"; do ln -s "$f" "$build/shared-seeds/$t/$((i++))-$(basename "$f")"; done
    extra=("$build/shared-seeds/$t")
  fi
  common=(-rss_limit_mb=2048 -malloc_limit_mb=1024 -timeout=10 "-artifact_prefix=$crashes/")
  echo "== $t: replaying $(ls "$seeds" | wc -l) seeds${regress:+ and the regression inputs}${extra:+, ${#shared_files[@]} shared files}"
  if ! "$exe" "${common[@]}" -runs=0 "$seeds" "${regress[@]}" "${extra[@]}" >"$crashes/replay.log" 2>&1; then
    echo "fuzz.sh: $t: a seed crashes, see $crashes/replay.log" >&2
    tail -30 "$crashes/replay.log" >&2
    status=1
    continue
  fi
  [ "$replay_only" = 1 ] && continue
  echo "== $t: fuzzing for ${seconds}s"
  # The work corpus keeps what earlier runs found; new seeds are merged in from the repo's.
  if ! "$exe" "${common[@]}" -max_len=65536 -max_total_time="$seconds" -print_final_stats=1 "$work" "$seeds" "${regress[@]}" \
      >"$crashes/fuzz.log" 2>&1; then
    echo "fuzz.sh: $t: crash found, input in $crashes/, log in $crashes/fuzz.log" >&2
    grep -m1 -A25 "ERROR\|runtime error\|deadly signal\|uncaught" "$crashes/fuzz.log" >&2 || tail -30 "$crashes/fuzz.log" >&2
    status=1
    continue
  fi
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$crashes/fuzz.log" | sed "s/^/   $t /"
  echo "   $t corpus: $(ls "$work" | wc -l) inputs"
done
exit $status
