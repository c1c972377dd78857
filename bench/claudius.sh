#!/usr/bin/env bash
# The paper's sec. 6.3 workflow on Claudius (issue 14): the five steps of examples/claudius,
# timed one after the other, $runs times; the median of each step and of the whole chain.
# The paper took 150 s for its example. Usage: bench/claudius.sh BUILD_DIR
set -euo pipefail
build=${1:-build}
bin=$(cd "$build/bin" && pwd)
data=${GEOMESH_SHARED_DATA:-$(dirname "$0")/../../shared/data}/implicit-benchmark/Claudius
if [ ! -d "$data" ]; then
  echo "SKIP $data is absent"
  exit 0
fi
box=548800,7816600,-11010,552500,7822000,-8400
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
runs=${RUNS:-5}

now() { date +%s.%N; }
step() {  # step NAME CMD...: runs CMD, appends "NAME seconds" to $tmp/times
  local name=$1; shift
  local s; s=$(now)
  "$@" >/dev/null 2>&1
  echo "$name $(echo "$(now) - $s" | bc)" >> "$tmp/times"
}
for r in $(seq "$runs"); do
  s=$(now)
  step gm-triangulate "$bin/gm-triangulate" "$data"/[ABCD]Points.csv --faults "$data/Fault.ts" \
    --max-edge 8000 -o "$tmp/h.obj" -q
  step gm-extend "$bin/gm-extend" "$tmp/h.obj" "$data/Fault.ts" --tolerance 400 --overshoot 0.5 \
    --box "$box" -o "$tmp/e.obj" -q
  step gm-intersect "$bin/gm-intersect" "$tmp/e.obj" --box "$box" --spacing 100 --trim 400 \
    -o "$tmp/m.obj" -q
  step gm-remesh "$bin/gm-remesh" "$tmp/m.obj" --spacing 100 -o "$tmp/r.inp" -q
  step gm-tet "$bin/gm-tet" "$tmp/r.inp" -o "$tmp/t.inp" -q
  echo "chain $(echo "$(now) - $s" | bc)" >> "$tmp/times"
done
echo "| step | median s ($runs runs) | min | max |"
echo "|---|---|---|---|"
for name in gm-triangulate gm-extend gm-intersect gm-remesh gm-tet chain; do
  awk -v n="$name" '$1 == n {print $2}' "$tmp/times" | sort -n |
    awk -v n="$name" '{a[NR]=$1} END {printf "| %s | %.2f | %.2f | %.2f |\n", n, a[int((NR+1)/2)], a[1], a[NR]}'
done
