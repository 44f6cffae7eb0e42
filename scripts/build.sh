#!/usr/bin/env bash
# Configures and builds T2M Studio into build/ (or $T2M_BUILD_DIR). Extra arguments go to CMake.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${T2M_BUILD_DIR:-$root/build}
jobs=${T2M_JOBS:-$(nproc)}
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=${T2M_BUILD_TYPE:-Release} "$@"
cmake --build "$build" -j "$jobs"
