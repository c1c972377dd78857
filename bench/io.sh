#!/usr/bin/env bash
# Read+write speed of the whole SCEC CFM native set (77 TSurfs) and of the RING A4 model, with
# meshio (Debian python3-meshio) reading and writing the same .inp as the peer, in one run.
# Usage: bench/io.sh BUILD_DIR   (prints a Markdown table)
set -euo pipefail
build=${1:-build}
bin=$(cd "$build/bin" && pwd)
data=${GEOMESH_SHARED_DATA:-$(dirname "$0")/../../shared/data}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
runs=5

median() { sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
# time_cmd LABEL CMD...: median wall seconds and peak RSS (MB) over $runs runs
time_cmd() {
  local label=$1; shift
  local t m
  for _ in $(seq $runs); do
    /usr/bin/time -f "%e %M" -o "$tmp/t" "$@" >/dev/null 2>&1
    cat "$tmp/t"
  done > "$tmp/all"
  t=$(awk '{print $1}' "$tmp/all" | median)
  m=$(awk '{print $2}' "$tmp/all" | median)
  awk -v l="$label" -v t="$t" -v m="$m" 'BEGIN { printf "| %s | %s | %.0f |\n", l, t, m / 1024 }'
}

echo "| case | median wall s ($runs runs) | peak RSS MB |"
echo "|---|---|---|"
time_cmd "gm-convert CFM native 77 .ts -> .inp (read+weld+write)" "$bin/gm-convert" "$data"/scec-cfm7-wtra/native/*.ts -o "$tmp/cfm.inp" -q
"$bin/gm-convert" "$data"/scec-cfm7-wtra/native/*.ts -o "$tmp/cfm.inp" -q
time_cmd "gm-convert CFM .inp -> .inp" "$bin/gm-convert" "$tmp/cfm.inp" -o "$tmp/cfm2.inp" -q
time_cmd "gm-convert CFM .inp -> .ts" "$bin/gm-convert" "$tmp/cfm.inp" -o "$tmp/cfm.ts" -q
time_cmd "meshio CFM .inp -> .inp (peer)" /usr/bin/python3 -c "import meshio,sys; meshio.write('$tmp/m.inp', meshio.read('$tmp/cfm.inp'))"
time_cmd "gm-convert RING A4 .ml -> .inp" "$bin/gm-convert" "$data"/ringmesh-models/modelA4.ml -o "$tmp/a4.inp" -q
"$bin/gm-convert" "$data"/ringmesh-models/modelA4.ml -o "$tmp/a4.inp" -q
time_cmd "gm-convert RING A4 .inp -> .vtu" "$bin/gm-convert" "$tmp/a4.inp" -o "$tmp/a4.vtu" -q
time_cmd "meshio RING A4 .inp -> .vtu (peer)" /usr/bin/python3 -c "import meshio; meshio.write('$tmp/m.vtu', meshio.read('$tmp/a4.inp'))"
# A generated 2M-triangle surface (bench/make_big_surface.py, 80 MB of .obj), issue 20's case.
/usr/bin/python3 "$(dirname "$0")/make_big_surface.py" "$tmp/big.obj" --nx 1000 --ny 1000 >/dev/null
"$bin/gm-convert" "$tmp/big.obj" -o "$tmp/big.inp" -q
time_cmd "gm-convert 2M triangles .obj (80 MB) -> .inp" "$bin/gm-convert" "$tmp/big.obj" -o "$tmp/big2.inp" -q
time_cmd "gm-convert 2M triangles .inp -> .inp" "$bin/gm-convert" "$tmp/big.inp" -o "$tmp/big2.inp" -q
time_cmd "gm-convert 2M triangles .inp -> .ts" "$bin/gm-convert" "$tmp/big.inp" -o "$tmp/big2.ts" -q
time_cmd "meshio 2M triangles .obj -> .inp (peer)" /usr/bin/python3 -c "import meshio; meshio.write('$tmp/m2.inp', meshio.read('$tmp/big.obj'))"
# Every text format of the 2M-triangle surface, written from the .inp and read back: time and
# throughput (the text parsed plus the text written, over the wall time of the conversion).
echo
inp_mb=$(du -m "$tmp/big.inp" | awk '{print $1}')
echo "| 2M triangles, format | file MB | .inp ($inp_mb MB) -> format: median s ($runs runs) | MB/s | format -> .inp: median s | MB/s |"
echo "|---|---|---|---|---|---|"
for f in obj off stl ply ts vtu msh; do
  w=$(for _ in $(seq $runs); do /usr/bin/time -f "%e" -o "$tmp/t" "$bin/gm-convert" "$tmp/big.inp" -o "$tmp/big_out.$f" -q >/dev/null 2>&1; cat "$tmp/t"; done | median)
  mb=$(du -m "$tmp/big_out.$f" | awk '{print $1}')
  if "$bin/gm-convert" "$tmp/big_out.$f" -o "$tmp/big_back.inp" -q >/dev/null 2>&1; then
    r=$(for _ in $(seq $runs); do /usr/bin/time -f "%e" -o "$tmp/t" "$bin/gm-convert" "$tmp/big_out.$f" -o "$tmp/big_back.inp" -q >/dev/null 2>&1; cat "$tmp/t"; done | median)
    awk -v f="$f" -v mb="$mb" -v i="$inp_mb" -v w="$w" -v r="$r" 'BEGIN { printf "| .%s | %d | %s | %.0f | %s | %.0f |\n", f, mb, w, (mb + i) / w, r, (mb + i) / r }'
  else
    awk -v f="$f" -v mb="$mb" -v i="$inp_mb" -v w="$w" 'BEGIN { printf "| .%s | %d | %s | %.0f | (not read) | |\n", f, mb, w, (mb + i) / w }'
  fi
done
