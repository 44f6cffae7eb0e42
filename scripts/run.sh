#!/usr/bin/env bash
# The README's main command: installs the Debian packages, builds T2M Studio, and runs the main job
# into out/ (or $T2M_OUT):
#   - with a model bundle (assets/default, or $T2M_BUNDLE): text -> length distribution -> 4 motions
#     (features, joints, BVH), what each does (t2m motion describe) and a key-frame figure of them;
#   - without one (a checkout without assets/default): the motion pipeline on real data instead,
#     a HumanML3D sample through process_file, BVH and back, and its key-frame figure.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/setup.sh"
export T2M_BUILD_DIR=${T2M_BUILD_DIR:-$root/build}
bash "$root/scripts/build.sh"
t2m="$T2M_BUILD_DIR/app/t2m"
out=${T2M_OUT:-$root/out}
mkdir -p "$out"
text=${T2M_TEXT:-"a person walks forward and turns left"}
bundle=${T2M_BUNDLE:-$root/assets/default}

"$t2m" info
if [ -f "$bundle/bundle.json" ]; then
  "$t2m" bundle check "$bundle"
  "$t2m" length --bundle "$bundle" --text "$text"
  "$t2m" sample --bundle "$bundle" --text "$text" -n 4 --seed 7 --out "$out/sample"
  motions=("$out"/sample/*_joints.npy)
  "$t2m" motion describe "${motions[@]}"  # what each sample does, measured on its joints
  captions=()
  for m in "${motions[@]}"; do captions+=("$text ($(basename "$m" _joints.npy), seed 7)"); done
  "$t2m" render --motion "${motions[@]}" --caption "${captions[@]}" --keyframes 8 --out "$out/sample.png"
  echo "main job: 4 samples of \"$text\" in $out/sample, figure $out/sample.png"
  exit 0
fi

echo "No model bundle at $bundle: running the motion pipeline on real data instead."
shared=${T2M_SHARED:-$root/../shared}
joints="$shared/data/humanml3d/new_joints/012314.npy"
bvh_in="$shared/data/bandai-namco/dataset-2/data/dataset-2_walk-turn-left_normal_001.bvh.gz"
if [ ! -f "$joints" ]; then
  echo "the HumanML3D sample $joints is absent (set T2M_SHARED to the shared/ folder)" >&2
  exit 1
fi
"$t2m" motion convert "$joints" "$out/012314_features.npy" --to features
"$t2m" motion convert "$out/012314_features.npy" "$out/012314.bvh"
"$t2m" motion info "$out/012314.bvh"
"$t2m" render --motion "$out/012314_features.npy" --keyframes 8 --caption "HumanML3D 012314" --out "$out/012314.png"
if [ -f "$bvh_in" ]; then
  "$t2m" motion convert "$bvh_in" "$out/bandai_walk_turn_left.npy" --to features
  "$t2m" render --motion "$bvh_in" --mode strip --keyframes 7 --caption "Bandai-Namco walk-turn-left" \
    --out "$out/bandai_walk_turn_left.png"
fi
echo "main job: features, BVH and figures in $out"
