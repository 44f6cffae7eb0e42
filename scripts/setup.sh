#!/usr/bin/env bash
# Installs every Debian package T2M Studio needs. Idempotent: packages already present are skipped,
# so a second run costs a few seconds. Works as root or through sudo.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git ccache
  libtorch-dev libopenblas0-pthread libblas-dev  # libblas-dev: cblas.h for the runtime's GEMMs (OpenBLAS runs them)
  libglm-dev libglfw3-dev libimgui-dev libosmesa6-dev python3-glad
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libstb-dev libcli11-dev zlib1g-dev libgif-dev
  libtinygltf-dev nodejs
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
else
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The Khronos glTF Validator (npm gltf-validator) for tests/gltf_validate.mjs, in the gitignored
# .npm-tools/ of the checkout (the pinned 2.0.0-dev.3.10: its releases are all pre-release versions, which a plain "@2" range does not match). Skipped when present; a failed install (no network) only means the
# validator test skips.
root=$(cd "$(dirname "$0")/.." && pwd)
if [ ! -f "$root/.npm-tools/node_modules/gltf-validator/package.json" ]; then
  if command -v npm >/dev/null && mkdir -p "$root/.npm-tools" &&
     (cd "$root/.npm-tools" && npm install --no-save --no-audit --no-fund --prefix . gltf-validator@2.0.0-dev.3.10 >/dev/null 2>&1); then
    echo "setup: installed gltf-validator into .npm-tools/"
  else
    echo "setup: could not install gltf-validator with npm (the glTF validator test will skip)"
  fi
fi
