#!/usr/bin/env bash
# Configures and builds T2M Studio into build/ (or $T2M_BUILD_DIR). Extra arguments go to CMake.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${T2M_BUILD_DIR:-$root/build}
jobs=${T2M_JOBS:-$(nproc)}
# shellcheck source=scripts/ccache_env.sh
source "$root/scripts/ccache_env.sh"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=${T2M_BUILD_TYPE:-Release} "${T2M_LAUNCHER[@]}" "$@"
cmake --build "$build" -j "$jobs"
