#!/usr/bin/env bash
# Does a model bundle do what sentences in everyday phrasing ask for (words and clauses the caption
# templates never use)? The second check beside tools/check_sentences.sh.
#
#   tools/check_everyday.sh BUNDLE [N] [--sentences FILE] [--dataset DIR] [--keep DIR]
#
# FILE (default tools/everyday_sentences.tsv): "sentence<TAB>expected label" lines, '#' comments.
# All sentences are sampled by one `t2m sample --prompts` (N samples each, default 8, seed 1, the
# length from the bundle's estimator), their joints labelled by `t2m motion describe`, and a table
# printed per sentence and per expected action (markdown), then the overall fraction.
# --dataset DIR first checks that no sentence is one of DIR's captions (case and final full stop
# ignored), so the check stays outside the training text. --keep DIR keeps the samples there.
# The t2m executable is $T2M, else `t2m` on PATH, else build/app/t2m of this source tree.
# Exit status: 0 when every sentence was sampled and described (whatever the fractions), else 1;
# 2 for bad arguments or a sentence file that does not parse.
set -euo pipefail

usage() { echo "usage: $0 BUNDLE [N] [--sentences FILE] [--dataset DIR] [--keep DIR]" >&2; exit 2; }
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bundle=
n=8
sentences=$here/tools/everyday_sentences.tsv
dataset=
keep=
positional=0
while [[ $# -gt 0 ]]; do
  case $1 in
  --sentences) [[ $# -ge 2 ]] || usage; sentences=$2; shift 2 ;;
  --dataset) [[ $# -ge 2 ]] || usage; dataset=$2; shift 2 ;;
  --keep) [[ $# -ge 2 ]] || usage; keep=$2; shift 2 ;;
  -*) usage ;;
  *)
    case $positional in
    0) bundle=$1 ;;
    1) n=$1 ;;
    *) usage ;;
    esac
    positional=$((positional + 1))
    shift
    ;;
  esac
done
[[ -n $bundle ]] || usage
[[ -d $bundle ]] || { echo "$0: $bundle: not a folder (a model bundle)" >&2; exit 2; }
[[ $n =~ ^[0-9]+$ && $n -ge 1 && $n -le 64 ]] || { echo "$0: N: must be 1-64, got '$n'" >&2; exit 2; }
[[ -f $sentences ]] || { echo "$0: $sentences: no such file" >&2; exit 2; }
[[ -z $dataset || -d $dataset/texts ]] || { echo "$0: $dataset: no texts/ folder (a dataset)" >&2; exit 2; }

# shellcheck source=tools/find_t2m.sh
source "$here/tools/find_t2m.sh"

labels_known=" stand walk run turn-left turn-right walk-back walk-left walk-right wave-left wave-right wave-both raise-left raise-right raise-both "
tmp=$(mktemp -d "${TMPDIR:-/tmp}/check_everyday.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

# The sentence list: validated, then one prompt per line for t2m sample.
: > "$tmp/list.tsv"
line_no=0
while IFS= read -r line || [[ -n $line ]]; do
  line_no=$((line_no + 1))
  [[ -z ${line//[[:space:]]/} || $line == \#* ]] && continue
  if [[ $line != *$'\t'* ]]; then
    echo "$0: $sentences: line $line_no: expected 'sentence<TAB>label', got '$line'" >&2
    exit 2
  fi
  sentence=${line%%$'\t'*}
  expected=${line#*$'\t'}
  if [[ -z $sentence || $sentence == *'#'* ]]; then
    echo "$0: $sentences: line $line_no: sentence: empty or containing '#'" >&2
    exit 2
  fi
  if [[ $labels_known != *" $expected "* ]]; then
    echo "$0: $sentences: line $line_no: label: '$expected' is not one of$labels_known" >&2
    exit 2
  fi
  printf '%s\t%s\n' "$sentence" "$expected" >> "$tmp/list.tsv"
done < "$sentences"
count=$(wc -l < "$tmp/list.tsv")
[[ $count -ge 1 ]] || { echo "$0: $sentences: no sentences" >&2; exit 2; }

if [[ -n $dataset ]]; then
  find "$dataset/texts" -name '*.txt' -print0 | xargs -0 cat | cut -d'#' -f1 | sed 's/\.$//' \
    | tr '[:upper:]' '[:lower:]' | sort -u > "$tmp/captions.txt"
  cut -f1 "$tmp/list.tsv" | sed 's/\.$//' | tr '[:upper:]' '[:lower:]' | sort -u > "$tmp/ours.txt"
  if comm -12 "$tmp/ours.txt" "$tmp/captions.txt" | grep -q .; then
    echo "$0: these sentences are captions of $dataset (the check must be outside the training text):" >&2
    comm -12 "$tmp/ours.txt" "$tmp/captions.txt" >&2
    exit 1
  fi
  echo "none of the $count sentences is among the $(wc -l < "$tmp/captions.txt") distinct captions of $dataset"
  echo
fi

cut -f1 "$tmp/list.tsv" | sed 's/$/#NA/' > "$tmp/prompts.txt"
out=${keep:-$tmp/samples}
start=$(date +%s)
if ! "$t2m" sample --prompts "$tmp/prompts.txt" -n "$n" --seed 1 --bundle "$bundle" --format joints --out "$out" \
  > "$tmp/sample.log" 2>&1; then
  echo "$0: t2m sample failed:" >&2
  cat "$tmp/sample.log" >&2
  exit 1
fi
shopt -s nullglob
files=("$out"/prompt_*_sample_*_joints.npy)
shopt -u nullglob
if [[ ${#files[@]} -ne $((count * n)) ]]; then
  echo "$0: expected $((count * n)) joint files in $out, found ${#files[@]}" >&2
  exit 1
fi
# "prompt_007_sample_03_joints.npy" -> prompt index and label, one per line.
"$t2m" motion describe --json "${files[@]}" \
  | sed -n 's/.*"file": "[^"]*prompt_\([0-9]*\)_sample_[0-9]*_joints\.npy".*"label": "\([a-z-]*\)".*/\1 \2/p' \
  > "$tmp/labels.txt"
if [[ $(wc -l < "$tmp/labels.txt") -ne $((count * n)) ]]; then
  echo "$0: t2m motion describe gave $(wc -l < "$tmp/labels.txt") labels for $((count * n)) files" >&2
  exit 1
fi
end=$(date +%s)

awk -F'\t' -v n="$n" -v secs="$((end - start))" '
  FNR == NR { sentence[FNR - 1] = $1; expected[FNR - 1] = $2; count = FNR; next }
  {
    split($0, f, " "); i = f[1] + 0; l = f[2]
    got[i, l]++; seen[i] = seen[i] " " l
    if (l == expected[i]) hits[i]++
  }
  END {
    print "| sentence | expected | right | labels of the samples |"
    print "|---|---|---|---|"
    for (i = 0; i < count; i++) {
      e = expected[i]
      if (!(e in order)) { order[e] = ++actions; name[actions] = e }
      sent[e]++; ok[e] += hits[i]; if (hits[i] >= 0.75 * n) good[e]++
      delete uniq; summary = ""; nl = split(seen[i], ls, " ")
      for (k = 1; k <= nl; k++) uniq[ls[k]]++
      # most frequent first
      while (length(uniq) > 0) {
        best = ""; for (u in uniq) if (best == "" || uniq[u] > uniq[best] || (uniq[u] == uniq[best] && u < best)) best = u
        summary = summary (summary == "" ? "" : ", ") best " " uniq[best]; delete uniq[best]
        if (best != e) miss[e, best] += got[i, best]
      }
      printf "| %s | %s | %d/%d | %s |\n", sentence[i], e, hits[i], n, summary
      total += hits[i]
    }
    print ""
    print "| action | sentences | samples right | sentences with >= 75 % right | most frequent wrong label |"
    print "|---|---|---|---|---|"
    for (a = 1; a <= actions; a++) {
      e = name[a]; worst = ""; wc = 0
      for (k in miss) { split(k, p, SUBSEP); if (p[1] == e && miss[k] > wc) { wc = miss[k]; worst = p[2] } }
      printf "| %s | %d | %d/%d (%.0f %%) | %d/%d | %s |\n", e, sent[e], ok[e], sent[e] * n, 100 * ok[e] / (sent[e] * n),
        good[e] + 0, sent[e], (worst == "" ? "–" : worst " " wc)
      all_good += good[e]
    }
    printf "| all | %d | %d/%d (%.1f %%) | %d/%d | |\n", count, total, count * n, 100 * total / (count * n), all_good, count
    printf "\noverall: %d of %d samples (%.1f %%) got the expected label (%d sentences x %d samples, %d s)\n",
      total, count * n, 100 * total / (count * n), count, n, secs
  }' "$tmp/list.tsv" "$tmp/labels.txt"
