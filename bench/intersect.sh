#!/usr/bin/env bash
# Intersection speed: gm-intersect (one conforming surface model from crossing surfaces, bounded
# by a box, with regions) against CGAL 5.5's pairwise corefinement with exact constructions
# (bench_cgal_corefine: Epeck, surface by surface, faults first, every pair whose bounding boxes
# overlap), in the same run, on the 77 SCEC CFM faults and on the synthetic crossing sheets of
# bench/make_sheets.py (10 surfaces x 100k triangles), plus scaling rows (10 x 25k, 50k, 100k).
# Usage: bench/intersect.sh BUILD_DIR   (prints a Markdown table on stdout)
# Environment: GEOMESH_SHARED_DATA (default ../shared/data), CFM_SPACING (1000),
#   SHEETS_SPACING (400), SHEETS_SURFACES (10), SHEETS_TRIANGLES (100000: the main case),
#   SCALING_TRIANGLES ("25000 50000": more sizes of the scaling rows), RUNS (1: median of RUNS).
set -euo pipefail
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
bin=$(cd "$build/bin" && pwd)
data=${GEOMESH_SHARED_DATA:-$here/../../shared/data}
cfm_spacing=${CFM_SPACING:-1000}
sheets_spacing=${SHEETS_SPACING:-400}
sheets_surfaces=${SHEETS_SURFACES:-10}
sheets_triangles=${SHEETS_TRIANGLES:-100000}
scaling=${SCALING_TRIANGLES:-25000 50000}
runs=${RUNS:-1}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

if [[ ! -x $bin/bench_cgal_corefine ]]; then
  # EXCLUDE_FROM_ALL (CGAL's corefinement with Epeck is long to compile): build it on demand.
  echo "intersect.sh: building bench_cgal_corefine (about a minute)" >&2
  cmake --build "$build" --target bench_cgal_corefine -j1 >&2
fi
# Checked per case, so a gm-intersect built while the script runs is picked up.
have_gm() { [[ -x $bin/gm-intersect ]]; }

median() { sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }

# timed NAME CMD...: runs CMD $runs times; keeps the last stdout in $tmp/NAME.out, the median
# wall seconds and peak RSS (KB) in $tmp/NAME.time. Returns CMD's exit code.
timed() {
  local name=$1; shift
  local rc=0
  : > "$tmp/$name.all"
  rm -f "$tmp/$name.time"
  for _ in $(seq "$runs"); do
    rc=0
    /usr/bin/time -f "%e %M" -o "$tmp/t" "$@" > "$tmp/$name.out" 2> "$tmp/$name.err" || rc=$?
    [[ $rc -ne 0 ]] && break
    tail -n 1 "$tmp/t" >> "$tmp/$name.all"
  done
  if [[ $rc -ne 0 ]]; then
    echo "intersect.sh: $name failed (exit $rc):" >&2
    tail -n 5 "$tmp/$name.err" >&2
    return $rc
  fi
  echo "$(awk '{print $1}' "$tmp/$name.all" | median) $(awk '{print $2}' "$tmp/$name.all" | median)" \
    > "$tmp/$name.time"
}

# row LABEL TOOL NAME [CGAL_NAME]: one table row from $tmp/NAME.time and the tool's JSON
# (CGAL: the stdout line $tmp/NAME.out; gm-intersect: its report $tmp/NAME.json and its output
# $tmp/NAME.inp). With CGAL_NAME (gm-intersect rows), the ratios to that CGAL run; triangles in
# come from CGAL's count when the report has none (same reader, same inputs).
row() {
  /usr/bin/python3 - "$tmp" "$@" <<'EOF'
import json, sys
tmp, label, tool, name = sys.argv[1:5]
ref = sys.argv[5] if len(sys.argv) > 5 else ""

def load_time(n):
    try:
        t = open("%s/%s.time" % (tmp, n)).read().split()
        return float(t[0]), float(t[1]) / 1024.0
    except (OSError, IndexError, ValueError):
        return None

def load_json(path, last_line=False):
    try:
        text = open(path).read()
        return json.loads(text.strip().splitlines()[-1] if last_line else text)
    except (OSError, ValueError, IndexError):
        return {}

def count(v):
    return len(v) if isinstance(v, (list, dict)) else v

def inp_triangles(path):
    """Triangles of the *ELEMENT, TYPE=S3 blocks of an .inp (the surface, box included)."""
    n, on = 0, False
    try:
        for line in open(path):
            if line.startswith("*"):
                head = line.upper().replace(" ", "")
                on = head.startswith("*ELEMENT,") and "TYPE=S3" in head
            elif on and line.strip():
                n += 1
    except OSError:
        return None
    return n

def first(d, *keys):
    for k in keys:
        if isinstance(d.get(k), (int, float)):
            return d[k]
    return None

t = load_time(name)
cgal = load_json("%s/%s.out" % (tmp, ref or name), last_line=True)
if ref:
    rep = load_json("%s/%s.json" % (tmp, name))
    own = first(rep, "seconds_total", "seconds")
    tri_in = first(rep, "triangles_in", "input_triangles")
    if tri_in is None:
        tri_in = cgal.get("triangles_in")
    tri_out = first(rep, "triangles_out", "output_triangles")
    if tri_out is None:
        tri_out = inp_triangles("%s/%s.inp" % (tmp, name))
    details = []
    for key in ("curves", "regions", "self_intersecting_pairs"):
        if key in rep:
            details.append("%s %s" % (key.replace("_", " "), count(rep[key])))
    details = ", ".join(details)
else:
    own, tri_in, tri_out = cgal.get("seconds"), cgal.get("triangles_in"), cgal.get("triangles_out")
    details = "pairs %s (cut %s, failed %s)" % (cgal.get("pairs", "-"), cgal.get("pairs_cut", "-"),
                                               cgal.get("pairs_failed", "-"))
    if cgal.get("pairs_failed"):
        details += ": " + "; ".join(" x ".join(f["surfaces"]) + ": " + f["error"]
                                    for f in cgal.get("failures", []))

fmt = lambda v, f: "-" if v is None else f % v
wall, rss = t if t else (None, None)
per_m = wall / (tri_in / 1e6) if wall is not None and tri_in else None
time_ratio = mem_ratio = None
if ref and t:
    r = load_time(ref)
    if r and r[0] > 0:
        time_ratio, mem_ratio = wall / r[0], rss / r[1]
print("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
    label, tool, fmt(tri_in, "%d"), fmt(tri_out, "%d"), fmt(wall, "%.2f"), fmt(rss, "%.0f"),
    fmt(time_ratio, "%.2f"), fmt(mem_ratio, "%.2f"), fmt(own, "%.2f"), fmt(per_m, "%.2f"),
    details))
EOF
}

# bench_case ID LABEL BOX SPACING INPUT...: the CGAL row, then the gm-intersect row.
bench_case() {
  local id=$1 label=$2 box=$3 spacing=$4
  shift 4
  if timed "$id.cgal" "$bin/bench_cgal_corefine" "$@" -o "$tmp/$id.cgal.obj"; then
    row "$label" "CGAL corefine (Epeck)" "$id.cgal"
  else
    echo "| $label | CGAL corefine (Epeck) | failed (exit $?): $(tail -n 1 "$tmp/$id.cgal.err") | | | | | | | | |"
  fi
  if ! have_gm; then
    echo "| $label | gm-intersect: not built | | | | | | | | | |"
  elif timed "$id.gm" "$bin/gm-intersect" "$@" --box "$box" --spacing "$spacing" \
      "${gm_extra[@]}" -o "$tmp/$id.gm.inp" --report "$tmp/$id.gm.json" -q; then
    row "$label" "gm-intersect" "$id.gm" "$id.cgal"
  else
    echo "| $label | gm-intersect | failed (exit $?): $(tail -n 1 "$tmp/$id.gm.err") | | | | | | | | |"
  fi
}

echo "## Intersection (bench/intersect.sh)"
echo
echo "Wall time and peak RSS from /usr/bin/time (median of $runs run(s)), including I/O; the"
echo "tool's own seconds exclude reading and writing (gm-intersect: seconds_total of its report;"
echo "CGAL: the corefine calls only). CGAL: CGAL::Polygon_mesh_processing::corefine with"
echo "Exact_predicates_exact_constructions_kernel, surface by surface, faults first, on every pair"
echo "whose bounding boxes overlap, with throw_on_self_intersection (a pair that throws is"
echo "counted as failed and skipped: without the check CGAL's corefine aborts or crashes there)."
echo "Note: CGAL only corefines: no box, no clipping, no regions; it gets the same input surfaces"
echo "as gm-intersect, whose output also holds the box faces (spacing H) and is clipped to the box."
echo
if ! have_gm; then
  echo "**gm-intersect is not built** ($bin/gm-intersect missing): CGAL rows only."
  echo
fi

header() {
  echo "| case | tool | triangles in | triangles out | wall s | peak RSS MB | time ratio gm/CGAL | memory ratio gm/CGAL | tool's own s | wall s per 1M triangles in | details |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|"
}

shopt -s nullglob
cfm=("$data"/scec-cfm7-wtra/native/*.ts)
cfm_box=""
if [[ ${#cfm[@]} -gt 0 ]]; then
  # The middle 80 % of the faults' union bounding box in x and y, and its z range with the top
  # 10 % cut off, so the box's sides and top cut the faults. The bottom is put 1 % of the depth
  # below the deepest vertex: a box face through that single vertex would only add a degenerate
  # touching contact, which is not what this case measures.
  cfm_box=$(/usr/bin/python3 - "${cfm[@]}" <<'EOF'
import sys
lo, hi = [float("inf")] * 3, [float("-inf")] * 3
for path in sys.argv[1:]:
    for line in open(path):
        t = line.split()
        if t and t[0] in ("VRTX", "PVRTX"):
            for c in range(3):
                v = float(t[2 + c])
                lo[c], hi[c] = min(lo[c], v), max(hi[c], v)
d = [hi[c] - lo[c] for c in range(3)]
box = [lo[0] + 0.1 * d[0], lo[1] + 0.1 * d[1], lo[2] - 0.01 * d[2],
       hi[0] - 0.1 * d[0], hi[1] - 0.1 * d[1], hi[2] - 0.1 * d[2]]
print(",".join("%.1f" % v for v in box))
EOF
)
fi
# The sheets' footprint is [0, 20000]^2; horizons lie in z [-3000, -500], faults in
# [-3300, -200]: the box is 500 m inside the footprint and cuts the faults at top and bottom.
sheets_box="500,500,-3150,19500,19500,-350"

if [[ -n $cfm_box ]]; then
  echo "CFM box (XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX): $cfm_box"
  echo "(the middle 80 % of the faults' x and y; z from 1 % of their depth range below their"
  echo "deepest point to 10 % of it below their top); box face spacing $cfm_spacing."
else
  echo "CFM data not found under $data/scec-cfm7-wtra/native: skipped."
fi
echo "Sheets box: $sheets_box"
echo "(500 m inside the footprint, cutting the faults' top and bottom); box face spacing"
echo "$sheets_spacing."
echo
header
gm_extra=()
if [[ -n $cfm_box ]]; then
  # Two CFM faults intersect themselves in the data, and the box leaves some faults outside.
  gm_extra=(--repair-self-intersections --allow-outside)
  bench_case cfm "CFM ${#cfm[@]} faults (native .ts)" "$cfm_box" "$cfm_spacing" "${cfm[@]}"
fi
gm_extra=()
# The scaling sizes, smallest first, then the main case (its rows are the last of the scaling).
sizes=$(printf '%s\n' $scaling "$sheets_triangles" | sort -n -u)
for tri in $sizes; do
  /usr/bin/python3 "$here/make_sheets.py" --surfaces "$sheets_surfaces" --triangles "$tri" \
    -o "$tmp/sheets_$tri.obj" 2> /dev/null
  label="sheets $sheets_surfaces x $((tri / 1000))k (make_sheets.py)"
  [[ $tri -ne $sheets_triangles ]] && label="$label, scaling"
  bench_case "sheets$tri" "$label" "$sheets_box" "$sheets_spacing" "$tmp/sheets_$tri.obj"
  rm -f "$tmp/sheets_$tri.obj" "$tmp/sheets$tri.gm.inp" "$tmp/sheets$tri.cgal.obj"
done
echo

# Growth of the time with the size: time ratios against the triangle ratio, smallest to largest.
/usr/bin/python3 - "$tmp" $sizes <<'EOF'
import json, sys
tmp, sizes = sys.argv[1], [int(s) for s in sys.argv[2:]]
if len(sizes) < 2:
    sys.exit(0)
a, b = sizes[0], sizes[-1]

def wall(n, suffix):
    return float(open("%s/sheets%d.%s.time" % (tmp, n, suffix)).read().split()[0])

def own(n, suffix):
    """The tool's own seconds: CGAL's stdout line, gm-intersect's report."""
    if suffix == "cgal":
        j = json.loads(open("%s/sheets%d.cgal.out" % (tmp, n)).read().strip().splitlines()[-1])
        return float(j["seconds"])
    return float(json.load(open("%s/sheets%d.gm.json" % (tmp, n)))["seconds_total"])

for tool, suffix in (("CGAL corefine", "cgal"), ("gm-intersect", "gm")):
    try:
        line = "Scaling, %s: %dk to %dk triangles per surface (x%.1f): wall time x%.2f" % (
            tool, a // 1000, b // 1000, b / a, wall(b, suffix) / wall(a, suffix))
    except (OSError, IndexError, ValueError, ZeroDivisionError):
        continue
    try:
        line += ", own time x%.2f" % (own(b, suffix) / own(a, suffix))
    except (OSError, IndexError, KeyError, ValueError, ZeroDivisionError):
        pass
    print(line + ".")
EOF
