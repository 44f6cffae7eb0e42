# Sourced by the check tools: sets t2m to $T2M, else `t2m` on PATH, else build/app/t2m of this source
# tree (given as $here), and exits 2 with a message when none is executable.
if [[ -n ${T2M:-} ]]; then
  t2m=$T2M
elif command -v t2m > /dev/null; then
  t2m=t2m
else
  t2m=$here/build/app/t2m
fi
[[ -x $(command -v "$t2m" || true) ]] || { echo "$0: no t2m executable (set T2M): $t2m" >&2; exit 2; }
