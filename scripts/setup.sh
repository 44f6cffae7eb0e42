#!/usr/bin/env bash
# Installs every Debian package T2M Studio needs. Idempotent: packages already present are skipped,
# so a second run costs a few seconds. Works as root or through sudo.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libtorch-dev libopenblas0-pthread
  libglm-dev libglfw3-dev libimgui-dev libosmesa6-dev python3-glad
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libstb-dev libcli11-dev zlib1g-dev libgif-dev
  libssl-dev
  wordnet-base fasttext jq
  assimp-testmodels
  fonts-dejavu-core xvfb
  xdotool x11-apps imagemagick  # the viewer's scripted-user test (tests/viewer_scripted_test.cpp)
  clang libclang-rt-14-dev
  # Not used by the product: tools/convert_official.py needs numpy, and its test writes official-layout
  # checkpoints with Python torch (the test skips without them).
  python3-numpy python3-torch
)

if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages are installed"
  exit 0
fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
