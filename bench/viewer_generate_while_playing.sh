#!/usr/bin/env bash
# Issue 14's viewer measurement: in `t2m view`, generating 8 samples while the window plays must take
# at most 1.5x the time `t2m sample` needs for the same request, and the window must keep drawing.
#
# A private Xvfb; `t2m view` opened on three existing motions (written by `t2m sample` first), which
# play; Generate clicked with xdotool (tests/viewer_scripted_test.cpp drives the viewer the same way)
# for 8 samples of a text with a fixed seed; the viewer's state file (--state-file) then reports
# last_generation: seconds from Generate to the motions in the scene, the worker's own seconds and
# the frames the window drew meanwhile (and its "fps" just before, only playing). Beside it, `t2m sample` with the same text, seed, 8 samples
# and threads: its whole run (load, generate, write) and its generation alone (its stderr line
# "sampled 8 motions in X s": the model and the tokenizer loaded, as in the viewer's worker). The two alternate (viewer first in odd runs, sample first in even
# ones), so both see the same load; medians and ratios at the end.
#
#   bench/viewer_generate_while_playing.sh [--t2m build/app/t2m] [--runs 5] [--threads 2]
#       [--text "..."] [--seed 7] [--samples 8] [--clicks 2] [--json FILE] [--paused]
#       [--generating-fps N (the viewer's default)]
#
# --paused: the control: the window paused before each Generate (it sleeps until the result), so
# the difference to a playing window is the cost of drawing beside the generation.
# --clicks N: Generate N times in each viewer session (the first is cold like `t2m sample`'s one
# generation; later ones reuse the warm worker). Needs Xvfb, xdotool, jq, python3.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
t2m=$root/build/app/t2m
runs=5 threads=2 seed=7 samples=8 clicks=2 json="" paused=0 gen_fps=()
text="a person walks forward and waves the right hand"
while [ $# -gt 0 ]; do
  case $1 in
    --t2m) t2m=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --text) text=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --samples) samples=$2; shift 2 ;;
    --clicks) clicks=$2; shift 2 ;;
    --json) json=$2; shift 2 ;;
    --paused) paused=1; shift ;;
    --generating-fps) gen_fps=(--generating-fps "$2"); shift 2 ;;
    *) echo "viewer_generate_while_playing: error: $1: unknown option" >&2; exit 2 ;;
  esac
done
for tool in Xvfb xdotool jq python3; do
  command -v $tool >/dev/null || { echo "viewer_generate_while_playing: error: $tool is not installed (scripts/setup.sh)" >&2; exit 2; }
done
[ -x "$t2m" ] || { echo "viewer_generate_while_playing: error: $t2m: not built" >&2; exit 2; }

work=$(mktemp -d /tmp/t2m_viewer_bench.XXXXXX)
xvfb_pid="" viewer_pid=""
cleanup() {
  [ -n "$viewer_pid" ] && kill "$viewer_pid" 2>/dev/null && wait "$viewer_pid" 2>/dev/null || true
  [ -n "$xvfb_pid" ] && kill "$xvfb_pid" 2>/dev/null && wait "$xvfb_pid" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

# A display of our own.
display=""
for d in $(seq $((150 + $$ % 50)) 250); do
  if [ ! -e /tmp/.X11-unix/X$d ] && [ ! -e /tmp/.X$d-lock ]; then display=:$d; break; fi
done
[ -n "$display" ] || { echo "viewer_generate_while_playing: error: no free X display" >&2; exit 2; }
Xvfb "$display" -screen 0 1280x720x24 -nolisten tcp >/dev/null 2>&1 &
xvfb_pid=$!
for _ in $(seq 100); do [ -e /tmp/.X11-unix/X${display#:} ] && break; sleep 0.1; done

# Waits until the state file satisfies the jq condition $1 (timeout $2 s, default 300). With $3, jq
# runs only once the file holds that text (read by the shell itself): a jq process takes ~20 ms of a
# core here, as long as the generation it would wait for, and one started beside the networks took
# a core from the pool (which then ran its stages solo); `t2m sample` has nothing beside it.
until_state() {
  local cond=$1 timeout=${2:-300} needs=${3:-} start=$SECONDS content
  while [ $((SECONDS - start)) -lt "$timeout" ]; do
    if [ -s "$work/state.json" ]; then
      content=""
      [ -z "$needs" ] || IFS= read -r content <"$work/state.json" || true
      if [ -z "$needs" ] || [[ $content == *"$needs"* ]]; then
        jq -e "$cond" "$work/state.json" >/dev/null 2>&1 && return 0
      fi
    fi
    sleep 0.1  # the timing is the viewer's own: polling slower costs the measured processes nothing
  done
  echo "viewer_generate_while_playing: error: timed out waiting for: $cond" >&2
  [ -s "$work/state.json" ] && jq -c '{phase, busy, playing, message, last_generation}' "$work/state.json" >&2
  return 1
}
click() {  # the centre of widget $1
  local x y
  x=$(jq -r ".rects[\"$1\"] | (.[0] + .[2] / 2) | floor" "$work/state.json")
  y=$(jq -r ".rects[\"$1\"] | (.[1] + .[3] / 2) | floor" "$work/state.json")
  DISPLAY=$display xdotool mousemove --sync "$x" "$y" click 1
}

# The motions that play while the viewer generates.
"$t2m" sample --text "a person runs forward and jumps" -n 3 --seed 1 --threads "$threads" \
  --out "$work/playing" --format joints >/dev/null 2>&1
motions=()
for f in "$work"/playing/sample_0*_joints.npy; do motions+=(--motion "$f"); done

results=$work/results.jsonl
: >"$results"

run_viewer() {
  rm -f "$work/state.json"
  DISPLAY=$display OMP_WAIT_POLICY=PASSIVE "$t2m" view "${motions[@]}" --size 1280x720 --threads "$threads" \
    --text "$text" -n "$samples" --seed "$seed" --state-file "$work/state.json" "${gen_fps[@]}" >"$work/viewer.log" 2>&1 &
  viewer_pid=$!
  until_state '.phase == "ready" and .playing == true and .num_samples == '"$samples"' and .rects.generate != null'
  sleep 2.5  # the first frames' layout settled; playing steadily, the fps meter past a full second
  for c in $(seq "$clicks"); do
    local before
    before=$(jq -r '.last_generation.id // 0' "$work/state.json")
    playing_fps=$(jq -r '.fps' "$work/state.json")  # just playing, over the last second
    if [ "$paused" = 1 ]; then  # the control: the same request with the window paused (no drawing)
      click play
      until_state '.playing == false and .idle == true' 30
    fi
    click generate
    sleep 0.1  # the click handled and the state rewritten (busy) before the first look at it
    until_state "(.last_generation.id // 0) > $before and .busy == false and .playing == true" 300 '"busy":false'
    jq -c --argjson click "$c" --argjson pfps "$playing_fps" '{kind: "viewer", click: $click,
      playing_fps: $pfps, seconds: .last_generation.seconds,
      worker_seconds: .last_generation.worker_seconds, frames: .last_generation.frames_drawn,
      fps: .last_generation.fps, samples: .last_generation.samples, solo: .last_generation.pool_solo_share,
      frames_of_samples: [.samples[].frames]}' "$work/state.json" >>"$results"
    sleep 2.5
  done
  kill "$viewer_pid"
  wait "$viewer_pid" 2>/dev/null || true
  viewer_pid=""
}

run_sample() {
  local t0 t1 gen
  rm -rf "$work/sampled"
  t0=$(date +%s.%N)
  OMP_WAIT_POLICY=PASSIVE "$t2m" sample --text "$text" -n "$samples" --seed "$seed" --threads "$threads" \
    --out "$work/sampled" --format joints >"$work/sample.log" 2>&1
  t1=$(date +%s.%N)
  gen=$(sed -n 's/^sampled [0-9]* motions\? in \([0-9.]*\) s.*/\1/p' "$work/sample.log")
  solo=$(sed -n 's/^sampled .*; \([0-9.]*\) % of the pool.*/\1/p' "$work/sample.log")
  frames=$(sed -n 's/.*: \([0-9]*\) frames (.*/\1/p' "$work/sample.log" | paste -sd, -)
  python3 -c "import json,sys; print(json.dumps({'kind': 'sample', 'wall_seconds': $t1 - $t0, 'seconds': float('$gen'),
    'solo': float('${solo:-0}') / 100, 'frames_of_samples': [$frames]}))" >>"$results"
}

for r in $(seq "$runs"); do
  if [ $((r % 2)) -eq 1 ]; then run_viewer; run_sample; else run_sample; run_viewer; fi
  echo "run $r/$runs done" >&2
done

isa=$("$t2m" info 2>/dev/null | grep -i -m1 "isa\|kernel\|path" || true)
python3 - "$results" "$json" "$threads" "$samples" "$isa" <<'EOF'
import json, os, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
out_file, threads, samples, isa = sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
med = lambda xs: statistics.median(xs) if xs else float("nan")
viewer = [r for r in rows if r["kind"] == "viewer"]
sample = [r for r in rows if r["kind"] == "sample"]
cold = [r for r in viewer if r["click"] == 1]
warm = [r for r in viewer if r["click"] > 1]
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
flags = next((l.split(":", 1)[1].split() for l in open("/proc/cpuinfo") if l.startswith("flags")), [])
keep = [f for f in ("avx2", "fma", "f16c", "avx512f", "avx512bw", "avx512vl", "avx512_vnni", "avx512_bf16") if f in flags]
s_gen, s_wall = med([r["seconds"] for r in sample]), med([r["wall_seconds"] for r in sample])
rep = {
    "cores": os.cpu_count(), "cpu": cpu, "flags": keep, "isa": isa, "threads": threads, "samples": samples,
    "load_average": os.getloadavg(), "runs": len(sample),
    "sample_generation_s": s_gen, "sample_wall_s": s_wall,
    "viewer_cold_s": med([r["seconds"] for r in cold]), "viewer_warm_s": med([r["seconds"] for r in warm]),
    "viewer_cold_worker_s": med([r["worker_seconds"] for r in cold]),
    "viewer_cold_fps": med([r["fps"] for r in cold]), "viewer_warm_fps": med([r["fps"] for r in warm]),
    "viewer_cold_frames": med([r["frames"] for r in cold]),
    "viewer_playing_fps": med([r["playing_fps"] for r in viewer]),
    "sample_solo_share": med([r["solo"] for r in sample]), "viewer_cold_solo_share": med([r["solo"] for r in cold]),
    "same_lengths": all(r["frames_of_samples"] == sample[0]["frames_of_samples"] for r in viewer + sample),
    "rows": rows,
}
rep["ratio_cold_to_generation"] = rep["viewer_cold_s"] / s_gen
rep["ratio_warm_to_generation"] = rep["viewer_warm_s"] / s_gen if warm else None
rep["ratio_cold_to_whole_sample"] = rep["viewer_cold_s"] / s_wall
print(f"{rep['cores']} cores, {cpu}, flags {' '.join(keep)}; {isa.strip()}; --threads {threads}; "
      f"load average {rep['load_average'][0]:.1f} at the end; {len(sample)} interleaved runs, medians:")
print(f"  t2m sample -n {samples}: generation {s_gen:.2f} s, whole command {s_wall:.2f} s")
print(f"  viewer, playing 3 motions: Generate -> {samples} motions in the scene {rep['viewer_cold_s']:.2f} s cold"
      f" (worker {rep['viewer_cold_worker_s']:.2f} s), {rep['viewer_warm_s']:.2f} s warm")
print(f"  frames drawn meanwhile: {rep['viewer_cold_frames']:.0f} ({rep['viewer_cold_fps']:.1f} fps cold, "
      f"{rep['viewer_warm_fps']:.1f} fps warm; {rep['viewer_playing_fps']:.1f} fps playing just before)")
print(f"  the pool's stages run solo: t2m sample {100 * rep['sample_solo_share']:.0f} %, viewer {100 * rep['viewer_cold_solo_share']:.0f} %;"
      f" the same 8 lengths everywhere: {rep['same_lengths']}")
print(f"  ratio viewer / t2m sample generation: {rep['ratio_cold_to_generation']:.2f} cold"
      + (f", {rep['ratio_warm_to_generation']:.2f} warm" if warm else "")
      + f"; viewer / whole t2m sample command: {rep['ratio_cold_to_whole_sample']:.2f} (limit 1.5)")
if out_file:
    json.dump(rep, open(out_file, "w"), indent=1)
EOF
