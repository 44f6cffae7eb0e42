#!/usr/bin/env bash
# The README's test command: installs the Debian packages, builds everything and runs the whole suite.
# Golden data is read from ../shared when present; tests that need it skip otherwise.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/setup.sh"
export T2M_BUILD_DIR=${T2M_BUILD_DIR:-$root/build}
bash "$root/scripts/build.sh"
cd "$T2M_BUILD_DIR"
ctest --output-on-failure -j "$(nproc)" --timeout 900
