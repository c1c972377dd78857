#!/usr/bin/env bash
# Extraction speed and memory: gm-extract (velocity cube -> stair-case surface model) against
# numpy + VTK's vtkDiscreteFlyingEdges3D (bench/extract_vtk.py: np.searchsorted classification,
# then the discrete flying edges on the uint8 label image, vtkSMPTools with THREADS threads), in
# the same run, on the synthetic layered and faulted cube of bench/extract_gen.py (5 layers
# dipping 8 degrees, a normal fault, small lenses; float32 raw + JSON sidecar) at three sizes up
# to the issue's 1000 x 500 x 500 = 250M cells (1 GB of float32). Both classify the same 5 ranges.
# Wall time and peak RSS from /usr/bin/time -v (whole process: reading, classifying, building the
# surfaces; gm-extract also writes its binary PLY, the peer writes nothing); the phases are each
# tool's own (gm-extract's --report timings, extract_vtk.py's JSON line).
# Triangles are not counted alike: VTK closes one surface per label, so an interface between two
# layers is made twice (coincident), and cuts marching-cubes-like between cell centres; gm-extract
# makes every interface once, as a stair case (2 triangles per cell face), the cube's outer faces
# included (the peer's label image is padded by a layer of 0 so that it closes there too).
# Usage: bench/extract.sh BUILD_DIR   (prints a Markdown table on stdout)
# Environment: SIZES ("400x200x200 630x315x315 1000x500x500": NXxNYxNZ, 16M, 62.5M, 250M cells),
#   THREADS (2: the peer's vtkSMPTools threads), RUNS (1: median of RUNS).
set -euo pipefail
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
sizes=${SIZES:-400x200x200 630x315x315 1000x500x500}
threads=${THREADS:-2}
runs=${RUNS:-1}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# The tools go to BUILD_DIR/bin (CMAKE_RUNTIME_OUTPUT_DIRECTORY); BUILD_DIR/tools/gm-extract/ if
# a build put it there.
gm=$build/bin/gm-extract
[[ -x $gm ]] || gm=$build/tools/gm-extract/gm-extract
have_gm=0
[[ -x $gm ]] && have_gm=1
if ! /usr/bin/python3 -c "import vtkmodules.vtkFiltersGeneral" 2> /dev/null; then
  echo "extract.sh: VTK is missing for /usr/bin/python3 (Debian package python3-vtk9)" >&2
  exit 2
fi

median() { sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }

# timed NAME CMD...: runs CMD $runs times under /usr/bin/time -v; keeps the last stdout in
# $tmp/NAME.out, the median wall seconds and peak RSS (KB) in $tmp/NAME.time. Returns CMD's exit
# code.
timed() {
  local name=$1; shift
  local rc=0
  rm -f "$tmp/$name.time"
  : > "$tmp/$name.all"
  for _ in $(seq "$runs"); do
    rc=0
    /usr/bin/time -v -o "$tmp/t" "$@" > "$tmp/$name.out" 2> "$tmp/$name.err" || rc=$?
    [[ $rc -ne 0 ]] && break
    awk -F': ' '/Elapsed \(wall clock\)/ { n = split($2, p, ":"); s = 0
                                           for (i = 1; i <= n; i++) s = s * 60 + p[i]; w = s }
                /Maximum resident set size/ { m = $2 }
                END { print w, m }' "$tmp/t" >> "$tmp/$name.all"
  done
  if [[ $rc -ne 0 ]]; then
    echo "extract.sh: $name failed (exit $rc):" >&2
    tail -n 5 "$tmp/$name.err" >&2
    return $rc
  fi
  echo "$(awk '{print $1}' "$tmp/$name.all" | median) $(awk '{print $2}' "$tmp/$name.all" | median)" \
    > "$tmp/$name.time"
}

# row CELLS GM_STATUS: one table row from $tmp/gm.{time,json} and $tmp/vtk.{time,out}.
row() {
  /usr/bin/python3 - "$1" "$2" "$tmp" <<'EOF'
import json, os, sys
cells, gm_status, tmp = int(sys.argv[1]), sys.argv[2], sys.argv[3]
def times(name):
    try:
        w, kb = open(os.path.join(tmp, name + ".time")).read().split()
        return float(w), float(kb) / 1024
    except (OSError, ValueError):
        return None, None
def f2(v):
    return "-" if v is None else "%.2f" % v
def mb(v):
    return "-" if v is None else "%.0f" % v
def ratio(a, b):
    return "-" if a is None or b is None or b <= 0 else "%.2f" % (a / b)
def count(v):
    return "-" if v is None else "{:,}".format(v)
gm_wall, gm_mb = times("gm")
gm_stair = gm_classify = gm_tri = None
gm_phases = "-"
if gm_status == "ok":
    try:
        r = json.load(open(os.path.join(tmp, "gm.json")))
        t = r.get("timings", {})
        gm_stair, gm_tri = t.get("staircase"), r.get("triangles")
        gm_classify = t.get("read", 0.0) + t.get("classify", 0.0)
        gm_phases = " / ".join("%.2f" % t.get(k, 0.0) for k in ("read", "classify", "cleanup", "staircase", "write"))
    except (OSError, ValueError):
        pass
vtk_wall, vtk_mb = times("vtk")
v = {}
try:
    v = json.loads(open(os.path.join(tmp, "vtk.out")).read().strip().splitlines()[-1])
except (OSError, ValueError, IndexError):
    pass
gm_cols = ([f2(gm_wall), mb(gm_mb), f2(gm_classify), f2(gm_stair), count(gm_tri)]
           if gm_status == "ok" else [gm_status, "", "", "", ""])
vtk_cols = ([f2(vtk_wall), mb(vtk_mb), f2(v.get("classify_s")), f2(v.get("surface_s")),
             count(v.get("triangles"))] if v else ["failed", "", "", "", ""])
ratios = [ratio(gm_wall, vtk_wall), ratio(gm_mb, vtk_mb), ratio(gm_stair, v.get("surface_s"))] \
    if gm_status == "ok" and v else ["-", "-", "-"]
print("| " + " | ".join(["{:,}".format(cells)] + gm_cols + vtk_cols + ratios + [gm_phases]) + " |")
EOF
}

versions=$(/usr/bin/python3 -c 'import numpy
from vtkmodules.vtkCommonCore import vtkVersion
print("numpy %s + VTK %s" % (numpy.__version__, vtkVersion.GetVTKVersion()))')
echo "Cube: bench/extract_gen.py (5 layers, 8 degree dip, normal fault, lenses), float32. Peer:"
echo "$versions vtkDiscreteFlyingEdges3D, $threads thread(s). Machine: $(nproc) cores, $(uname -m)."
echo "Wall and peak RSS: /usr/bin/time -v, median of $runs run(s). Ratios: gm-extract / peer"
echo "(stair case phase / VTK's Update())."
echo
if [[ $have_gm -eq 0 ]]; then
  echo "**gm-extract is not built** ($build/bin/gm-extract missing): peer columns only."
  echo
fi
echo "| cells | gm-extract wall s | gm peak RSS MB | gm read+classify s | gm stair case s | gm triangles | numpy+VTK wall s | peer peak RSS MB | numpy classify s | VTK surface s | VTK triangles | wall ratio | RSS ratio | surface phase ratio | gm read / classify / cleanup / stair case / write s |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for size in $sizes; do
  IFS=x read -r nx ny nz <<< "$size"
  cube=$tmp/cube
  rm -rf "$cube"
  if ! /usr/bin/python3 "$here/extract_gen.py" "$cube" --nx "$nx" --ny "$ny" --nz "$nz" \
      > "$tmp/gen.out" 2> "$tmp/gen.err"; then
    echo "extract.sh: extract_gen.py $size failed:" >&2
    tail -n 5 "$tmp/gen.err" >&2
    exit 1
  fi
  ranges=$(tail -n 1 "$tmp/gen.out")
  gm_status="not built"
  rm -f "$tmp/gm.time" "$tmp/gm.json" "$tmp/vtk.time" "$tmp/vtk.out"
  if [[ $have_gm -eq 1 ]]; then
    if timed gm "$gm" "$cube/cube.json" --ranges "$ranges" --binary -o "$tmp/out.ply" \
        --report "$tmp/gm.json" -q; then
      gm_status=ok
    else
      gm_status="failed (exit $?)"
    fi
    rm -f "$tmp/out.ply"
  fi
  timed vtk /usr/bin/python3 "$here/extract_vtk.py" "$cube" --ranges "$ranges" \
    --threads "$threads" || true
  row $((nx * ny * nz)) "$gm_status"
  rm -rf "$cube"
done
