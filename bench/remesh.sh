#!/usr/bin/env bash
# Surface remeshing speed and quality: gm-remesh against CGAL 5.5's isotropic_remeshing
# (bench_cgal_remesh: uniform target, same input, same target length, borders protected), in the
# same run, on the 77 SCEC CFM faults (spacing 1000 m) and on a synthetic 1M-triangle horizon
# (bench/make_big_surface.py). Both outputs are measured by the same gm-quality.
# Usage: bench/remesh.sh BUILD_DIR   (prints Markdown tables on stdout)
# Environment: GEOMESH_SHARED_DATA (default ../shared/data), CFM_SPACING (1000),
#   BIG_SPACING (60: about 310k output triangles), CGAL_ITERATIONS (3), RUNS (1: median of RUNS).
set -euo pipefail
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
bin=$(cd "$build/bin" && pwd)
data=${GEOMESH_SHARED_DATA:-$here/../../shared/data}
cfm_spacing=${CFM_SPACING:-1000}
big_spacing=${BIG_SPACING:-60}
iterations=${CGAL_ITERATIONS:-3}
runs=${RUNS:-1}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

if [[ ! -x $bin/gm-quality ]]; then
  echo "remesh.sh: $bin/gm-quality is missing (build the gm-quality target)" >&2
  exit 2
fi
# EXCLUDE_FROM_ALL (CGAL's remeshing is long to compile): built here, on demand, and rebuilt when
# its sources or geomesh changed (a no-op otherwise).
[[ -x $bin/bench_cgal_remesh ]] || echo "remesh.sh: building bench_cgal_remesh (about a minute)" >&2
cmake --build "$build" --target bench_cgal_remesh -j1 >&2
have_gm=0
[[ -x $bin/gm-remesh ]] && have_gm=1

median() { sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }

# timed NAME CMD...: runs CMD $runs times; keeps the last stdout in $tmp/NAME.out, the median
# wall seconds and peak RSS (KB) in $tmp/NAME.time. Returns CMD's exit code.
timed() {
  local name=$1; shift
  local rc=0
  : > "$tmp/$name.all"
  for _ in $(seq "$runs"); do
    rc=0
    /usr/bin/time -f "%e %M" -o "$tmp/t" "$@" > "$tmp/$name.out" 2> "$tmp/$name.err" || rc=$?
    [[ $rc -ne 0 ]] && break
    tail -n 1 "$tmp/t" >> "$tmp/$name.all"
  done
  if [[ $rc -ne 0 ]]; then
    echo "remesh.sh: $name failed (exit $rc):" >&2
    tail -n 5 "$tmp/$name.err" >&2
    return $rc
  fi
  echo "$(awk '{print $1}' "$tmp/$name.all" | median) $(awk '{print $2}' "$tmp/$name.all" | median)" \
    > "$tmp/$name.time"
}

# row LABEL NAME TOOL_JSON MESH...: one table row from the time file, the tool's own JSON (its
# "seconds"; "" = none) and gm-quality of MESH...
row() {
  local label=$1 name=$2 internal=$3
  shift 3
  if ! "$bin/gm-quality" "$@" --spacing "$spacing" -q > "$tmp/$name.quality.json" \
      2> "$tmp/$name.quality.err"; then
    echo "| $label | gm-quality failed: $(tail -n 1 "$tmp/$name.quality.err") | | | | | | | |"
    return 0
  fi
  /usr/bin/python3 - "$label" "$tmp/$name.time" "$tmp/$name.quality.json" "$internal" <<'EOF'
import json, sys
label, time_file, quality_file, internal = sys.argv[1:5]
wall, rss = ("-", "-")
try:
    t = open(time_file).read().split()
    wall, rss = t[0], "%.0f" % (float(t[1]) / 1024)
except OSError:
    pass
q = json.load(open(quality_file))
o = q["overall"]
def seconds(path):
    """'seconds' of a tool's JSON, or timings.total, or the sum of numeric timings."""
    if not path:
        return "-"
    try:
        j = json.loads(open(path).read().strip().splitlines()[-1]) if path.endswith(".out") \
            else json.load(open(path))
    except (OSError, ValueError, IndexError):
        return "-"
    for d in [j] + [j[k] for k in ("report", "remesh") if isinstance(j.get(k), dict)]:
        if isinstance(d.get("seconds"), (int, float)):
            return "%.2f" % d["seconds"]
        t = d.get("timings")
        if isinstance(t, dict):
            if isinstance(t.get("total"), (int, float)):
                return "%.2f" % t["total"]
            vals = [v for v in t.values() if isinstance(v, (int, float))]
            if vals:
                return "%.2f" % sum(vals)
    return "-"
print("| %s | %s | %s | %s | %d | %.3f | %.3f | %.2f | %d (%d) |" % (
    label, wall, seconds(internal), rss, o["triangles"], o["edge_length"]["share_in_band"],
    o["min_angle_deg"]["share_in_band"], o["min_angle_deg"]["min"],
    q["self_intersecting_pairs"], q.get("self_intersecting_pairs_within_surfaces", 0)))
EOF
}

ratio() {
  [[ -f $tmp/$1.time && -f $tmp/$2.time ]] || return 0
  awk -v a="$(awk '{print $1}' "$tmp/$1.time")" -v b="$(awk '{print $1}' "$tmp/$2.time")" \
    'BEGIN { if (b > 0) printf "Time ratio gm-remesh / CGAL (wall): %.2f\n\n", a / b }'
}

# bench_case TITLE SPACING INPUT...
bench_case() {
  local title=$1; spacing=$2; shift 2
  local case_id=${title%% *}
  echo "### $title, spacing $spacing"
  echo
  echo "| tool | wall s | remesh s (tool's own) | peak RSS MB | output triangles | edges in [1/√2, √2] | min angle in [30°, 60°] | min angle min ° | self-intersecting pairs (within one surface) |"
  echo "|---|---|---|---|---|---|---|---|---|"
  row "input (not remeshed)" "$case_id.none" "" "$@"
  local gm_ok=0
  if [[ $have_gm -eq 1 ]]; then
    if timed "$case_id.gm" "$bin/gm-remesh" "$@" --spacing "$spacing" -o "$tmp/$case_id.gm.inp" \
        --report "$tmp/$case_id.gm.json" -q; then
      row "gm-remesh" "$case_id.gm" "$tmp/$case_id.gm.json" "$tmp/$case_id.gm.inp"
      gm_ok=1
    else
      echo "| gm-remesh | failed | | | | | | | |"
    fi
    # Without the last pass that proves the deviation at every point (issue 17): its cost.
    if timed "$case_id.gmn" "$bin/gm-remesh" "$@" --spacing "$spacing" --no-certify \
        -o "$tmp/$case_id.gmn.inp" --report "$tmp/$case_id.gmn.json" -q; then
      row "gm-remesh \`--no-certify\`" "$case_id.gmn" "$tmp/$case_id.gmn.json" "$tmp/$case_id.gmn.inp"
    else
      echo "| gm-remesh \`--no-certify\` | failed | | | | | | | |"
    fi
  fi
  if timed "$case_id.cgal" "$bin/bench_cgal_remesh" "$@" --spacing "$spacing" \
      --iterations "$iterations" -o "$tmp/$case_id.cgal.inp"; then
    row "CGAL isotropic_remeshing ($iterations it.)" "$case_id.cgal" "$tmp/$case_id.cgal.out" \
      "$tmp/$case_id.cgal.inp"
  else
    echo "| CGAL isotropic_remeshing | failed | | | | | | | |"
  fi
  # For reference: the same constraints, but CGAL may split and collapse them (the input's short
  # border edges then no longer leave slivers), i.e. borders kept in place but resampled.
  if timed "$case_id.cgalr" "$bin/bench_cgal_remesh" "$@" --spacing "$spacing" \
      --iterations "$iterations" --resample-borders -o "$tmp/$case_id.cgalr.inp"; then
    row "CGAL, borders resampled (ref.)" "$case_id.cgalr" "$tmp/$case_id.cgalr.out" \
      "$tmp/$case_id.cgalr.inp"
  else
    echo "| CGAL, borders resampled (ref.) | failed | | | | | | | |"
  fi
  echo
  if [[ $gm_ok -eq 1 ]]; then
    ratio "$case_id.gm" "$case_id.cgal"
  fi
}

echo "## Surface remeshing (bench/remesh.sh)"
echo
echo "Wall time and peak RSS from /usr/bin/time (median of $runs run(s)), including I/O; the"
echo "tool's own remesh time excludes reading and writing. Quality by gm-quality --spacing H."
echo "CGAL: CGAL::Polygon_mesh_processing::isotropic_remeshing, $iterations iterations, borders,"
echo "ridges (60°, as gm-remesh), shared curves and patch borders protected after split_long_edges (the"
echo "issue's setting); the reference row lets CGAL split and collapse those constrained edges."
echo "The ratio compares gm-remesh with the protected-borders CGAL row."
echo
if [[ $have_gm -eq 0 ]]; then
  echo "**gm-remesh is not built** ($bin/gm-remesh missing): CGAL rows only."
  echo
fi
shopt -s nullglob
cfm=("$data"/scec-cfm7-wtra/native/*.ts)
if [[ ${#cfm[@]} -eq 0 ]]; then
  echo "CFM data not found under $data/scec-cfm7-wtra/native: skipped."
  echo
else
  bench_case "CFM ${#cfm[@]} faults (native .ts)" "$cfm_spacing" "${cfm[@]}"
fi
/usr/bin/python3 "$here/make_big_surface.py" "$tmp/big.obj"
bench_case "Synthetic horizon 1M triangles (make_big_surface.py)" "$big_spacing" "$tmp/big.obj"
