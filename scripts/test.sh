#!/usr/bin/env bash
# The README's test command: installs the Debian packages, builds everything and runs the whole suite.
# Golden data is read from ../shared when present; tests that need it skip otherwise.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/setup.sh"
export T2M_BUILD_DIR=${T2M_BUILD_DIR:-$root/build}
# Benchmarks are not needed to test (scripts/run.sh builds them).
bash "$root/scripts/build.sh" -DT2M_BUILD_BENCH=OFF
cd "$T2M_BUILD_DIR"
ctest --output-on-failure -j "$(nproc)" --timeout 900
