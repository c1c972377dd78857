#!/usr/bin/env bash
# Volume meshing speed: gm-tet (TetGen 1.5 library in a child process, plus region labelling,
# checks and the .inp writer) against the `tetgen` 1.5 binary on the same surface and the same
# switches, in the same run. Inputs: RING model A1 remeshed by gm-remesh at two spacings (about
# 100k and 2M tets). gm-tet runs with --no-sizing --no-optimise so that both run the
# identical -pYq<r>/<d>O<l>/7 refinement; the binary gets the surface as .off (-F: no .face
# file). Then gm-tet as it runs by default (sizing, own sliver removal) with each engine.
# The volume quality of both is measured by the same numpy code (dihedral angles).
# Usage: bench/tet.sh BUILD_DIR   (Markdown on stdout)
# Environment: GEOMESH_SHARED_DATA (default ../shared/data), SPACINGS ("300 100").
set -euo pipefail
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
bin=$(cd "$build/bin" && pwd)
data=${GEOMESH_SHARED_DATA:-$here/../../shared/data}
spacings=${SPACINGS:-300 100}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
model=$data/ringmesh-models/modelA1.ml
if [[ ! -f $model ]]; then
  echo "tet.sh: $model is absent" >&2
  exit 2
fi
if ! command -v tetgen > /dev/null; then
  echo "tet.sh: the tetgen binary is missing (Debian package tetgen)" >&2
  exit 2
fi
switches=$("$bin/gm-tet" in.inp -o out.inp --no-sizing --print-config 2> /dev/null | /usr/bin/python3 -c '
import json, sys
p = json.load(sys.stdin)
print("pYq%g/%gO%d/7" % (p["radius_edge"], p["min_dihedral_deg"], p["optimise_level"]))')

quality() {  # quality NODEFILE ELEFILE | INP: "tets min_dihedral share_below_30"
  /usr/bin/python3 - "$@" << 'EOF'
import sys, numpy as np
if len(sys.argv) == 2:
    import meshio
    m = meshio.read(sys.argv[1]); P = m.points
    T = np.vstack([c.data for c in m.cells if c.type == "tetra"])
else:
    rows = lambda f: [l.split() for l in open(f) if l.strip() and not l.startswith("#")]
    n = rows(sys.argv[1]); e = rows(sys.argv[2]); first = int(n[1][0])
    P = np.array([[float(x) for x in r[1:4]] for r in n[1:int(n[0][0]) + 1]])
    T = np.array([[int(x) - first for x in r[1:5]] for r in e[1:int(e[0][0]) + 1]])
X = [P[T[:, i]] for i in range(4)]
N = []
for k, (a, b, c) in enumerate([(1, 2, 3), (0, 2, 3), (0, 1, 3), (0, 1, 2)]):
    v = np.cross(X[b] - X[a], X[c] - X[a]); v /= np.linalg.norm(v, axis=1)[:, None]
    N.append(v * np.sign(np.einsum("ij,ij->i", v, X[a] - X[k]))[:, None])
ang = np.array([np.degrees(np.arccos(np.clip(-np.einsum("ij,ij->i", N[i], N[j]), -1, 1)))
                for i in range(4) for j in range(i + 1, 4)]).min(0)
print(len(T), "%.2f" % ang.min(), "%.2f" % (100 * (ang < 30).mean()))
EOF
}

echo "Switches: \`-$switches\` (both). Machine: $(nproc) cores, $(uname -m)."
echo
echo "| surface | tool | tets | wall s | tets/s | peak MB | min dihedral | % below 30 deg |"
echo "|---|---|---|---|---|---|---|---|"
for h in $spacings; do
  surf=$tmp/a1_$h.inp
  "$bin/gm-remesh" "$model" --spacing "$h" -o "$surf" -q
  "$bin/gm-convert" "$surf" -o "$tmp/a1_$h.off" -q
  tris=$(head -2 "$tmp/a1_$h.off" | tail -1 | awk '{print $2}')
  /usr/bin/time -f "%e %M" -o "$tmp/t_gm" "$bin/gm-tet" "$surf" --no-sizing --no-optimise \
    -o "$tmp/gm_$h.inp" -q
  (cd "$tmp" && /usr/bin/time -f "%e %M" -o "$tmp/t_tg" tetgen "-${switches}QF" "a1_$h.off" > /dev/null)
  read -r gm_s gm_kb < "$tmp/t_gm"
  read -r tg_s tg_kb < "$tmp/t_tg"
  read -r gm_n gm_min gm_30 <<< "$(quality "$tmp/gm_$h.inp")"
  read -r tg_n tg_min tg_30 <<< "$(quality "$tmp/a1_$h.1.node" "$tmp/a1_$h.1.ele")"
  line() {  # line NAME SECONDS KB TETS MIN BELOW30
    echo "| A1 @ $h m ($tris tri) | $1 | $4 | $2 | $(awk -v n="$4" -v s="$2" 'BEGIN{printf "%.0f", n/s}') | $(awk -v k="$3" 'BEGIN{printf "%.0f", k/1024}') | $5 | $6 |"
  }
  line "gm-tet --no-sizing --no-optimise" "$gm_s" "$gm_kb" "$gm_n" "$gm_min" "$gm_30"
  line "tetgen binary" "$tg_s" "$tg_kb" "$tg_n" "$tg_min" "$tg_30"
  echo "| | **ratio gm-tet / tetgen** | | **$(awk -v a="$gm_s" -v b="$tg_s" 'BEGIN{printf "%.2f", a/b}')** | | **$(awk -v a="$gm_kb" -v b="$tg_kb" 'BEGIN{printf "%.2f", a/b}')** | | |"
  # The engines as gm-tet runs them by default (sizing on, own sliver removal on).
  for engine in "tetgen" "hxt" "hxt --threads 2"; do
    # shellcheck disable=SC2086
    /usr/bin/time -f "%e %M" -o "$tmp/t_e" "$bin/gm-tet" "$surf" --engine $engine -o "$tmp/e_$h.inp" -q
    read -r e_s e_kb < "$tmp/t_e"
    read -r e_n e_min e_30 <<< "$(quality "$tmp/e_$h.inp")"
    line "gm-tet --engine $engine (sizing, own sliver removal)" "$e_s" "$e_kb" "$e_n" "$e_min" "$e_30"
  done
done
