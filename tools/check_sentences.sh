#!/usr/bin/env bash
# Does a model bundle give the right motion for the sentences its training set covers?
#
#   tools/check_sentences.sh BUNDLE [N]
#
# For each sentence below: `t2m sample` N motions (seed 1), `t2m motion describe --json` their
# joints, and print the fraction whose coarse action label (skeleton/motion_descriptors.h) is the
# expected one, with the labels the other samples got. N defaults to 10.
# The t2m executable is $T2M, else `t2m` on PATH, else build/app/t2m of this source tree.
# Exit status: 0 when every sentence was sampled and described (whatever the fractions), else 1.
set -euo pipefail

usage() { echo "usage: $0 BUNDLE [N]" >&2; exit 2; }
[[ $# -ge 1 && $# -le 2 ]] || usage
bundle=$1
n=${2:-10}
[[ -d $bundle ]] || { echo "$0: $bundle: not a folder (a model bundle)" >&2; exit 2; }
[[ $n =~ ^[0-9]+$ && $n -ge 1 && $n -le 64 ]] || { echo "$0: N: must be 1-64, got '$n'" >&2; exit 2; }

here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# shellcheck source=tools/find_t2m.sh
source "$here/tools/find_t2m.sh"

# sentence|expected label. The sentences of the check, then a few more the training set covers.
checks=(
  "a person waves with the right hand|wave-right"
  "someone runs fast|run"
  "a man walks forward and turns left|turn-left"
  "a man walks forward and turns right|turn-right"
  "a person waves with the left hand|wave-left"
  "a person waves with both hands|wave-both"
  "a person raises both hands|raise-both"
  "a person raises the right hand|raise-right"
  "a person walks forward|walk"
  "a person walks backwards|walk-back"
)

tmp=$(mktemp -d "${TMPDIR:-/tmp}/check_sentences.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

printf '%-44s %-11s %8s  %s\n' "sentence" "expected" "correct" "labels of the samples"
total=0
hits=0
for entry in "${checks[@]}"; do
  sentence=${entry%|*}
  expected=${entry##*|}
  out=$tmp/$total
  if ! "$t2m" sample --text "$sentence" -n "$n" --seed 1 --bundle "$bundle" --out "$out" > "$tmp/sample.log" 2>&1; then
    echo "$0: t2m sample failed for '$sentence':" >&2
    cat "$tmp/sample.log" >&2
    exit 1
  fi
  shopt -s nullglob
  files=("$out"/sample_*_joints.npy)
  shopt -u nullglob
  if [[ ${#files[@]} -ne $n ]]; then
    echo "$0: expected $n joint files in $out, found ${#files[@]}" >&2
    exit 1
  fi
  # One JSON object per line; the label is a fixed word, so sed reads it without a JSON tool.
  labels=$("$t2m" motion describe --json "${files[@]}" | sed -n 's/.*"label": "\([a-z-]*\)".*/\1/p')
  got=$(grep -cx -- "$expected" <<< "$labels" || true)
  if [[ $(wc -l <<< "$labels") -ne $n ]]; then
    echo "$0: t2m motion describe gave $(wc -l <<< "$labels") labels for $n files" >&2
    exit 1
  fi
  summary=$(sort <<< "$labels" | uniq -c | sort -rn | awk '{printf "%s%s %d", (NR > 1 ? ", " : ""), $2, $1}')
  printf '%-44s %-11s %3d/%-3d   %s\n' "\"$sentence\"" "$expected" "$got" "$n" "$summary"
  total=$((total + 1))
  hits=$((hits + got))
done
awk -v h="$hits" -v t="$((total * n))" 'BEGIN { printf "overall: %d of %d samples (%.1f %%) got the expected label\n", h, t, 100 * h / t }'
