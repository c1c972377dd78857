#!/usr/bin/env bash
# Volume meshes that follow the spacing (issue 18): gm-tet --spacing H on surfaces remeshed at H,
# with its size adaptation (the default) and without it (--no-adapt-sizes), on the layered
# example intersected in a box at 60 m (the issue's faulted layer cake), the demo box at 150 m
# and RING A1, A2, A4 at 300 m; and the other candidate the issue names, CGAL 5.5's
# tetrahedral_isotropic_remeshing (bench_cgal_tet_remesh, 3 iterations, boundaries not
# remeshed: every surface triangle kept), run on the engine's own tets (gm-tet --no-optimise).
# Every figure but the seconds is measured here from the written mesh by numpy (meshio reads
# it): edge lengths against the uniform H, dihedral angles, the volume against the engine's.
# The seconds are gm-tet's own report (engine: TetGen; optimise: sliver removal and size
# adaptation) and, for CGAL, its own timing of the remeshing call alone.
# Usage: bench/tet_band.sh BUILD_DIR   (Markdown on stdout)
# Environment: GEOMESH_SHARED_DATA (default ../shared/data), CASES (default "cake box A1 A2 A4"),
# CGAL=0 to leave CGAL's runs out. gm-tet runs its optimiser on one thread per core (a region
# each; the default) and on one (--optimise-threads 1): the same mesh, in less or more time.
set -euo pipefail
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
bin=$(cd "$build/bin" && pwd)
data=${GEOMESH_SHARED_DATA:-$here/../../shared/data}
cases=${CASES:-cake box A1 A2 A4}
cgal_runs=${CGAL:-1}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
[[ -x $bin/bench_cgal_tet_remesh ]] || echo "tet_band.sh: building bench_cgal_tet_remesh" >&2
cmake --build "$build" --target bench_cgal_tet_remesh -j1 >&2

measure() {  # measure MESH H ENGINE_S OPTIMISE_S REFERENCE_VOLUME: one Markdown row's figures
  /usr/bin/python3 - "$@" << 'EOF'
import sys
import meshio, numpy as np
m = meshio.read(sys.argv[1]); h = float(sys.argv[2])
engine, optimise, ref = float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5])
P = m.points
T = np.vstack([c.data for c in m.cells if c.type == "tetra"])
E = np.sort(np.vstack([T[:, [i, j]] for i in range(4) for j in range(i + 1, 4)]), axis=1)
E = np.unique(E, axis=0)
L = np.linalg.norm(P[E[:, 0]] - P[E[:, 1]], axis=1) / h
band = ((L >= 2 ** -0.5) & (L <= 2 ** 0.5)).mean()
X = [P[T[:, i]] for i in range(4)]
N = []
for k, (a, b, c) in enumerate([(1, 2, 3), (0, 2, 3), (0, 1, 3), (0, 1, 2)]):
    v = np.cross(X[b] - X[a], X[c] - X[a]); v /= np.linalg.norm(v, axis=1)[:, None]
    N.append(v * np.sign(np.einsum("ij,ij->i", v, X[a] - X[k]))[:, None])
ang = np.array([np.degrees(np.arccos(np.clip(-np.einsum("ij,ij->i", N[i], N[j]), -1, 1)))
                for i in range(4) for j in range(i + 1, 4)]).min(0)
vol = np.abs(np.einsum("ij,ij->i", X[1] - X[0], np.cross(X[2] - X[0], X[3] - X[0]))).sum() / 6
print("| %d | %.1f%% | %.2f | %.2f | %.2f | %.2f | %d | %.2f%% | %+.1e | %.1f | %.1f | %.2f |" % (
    len(T), 100 * band, L.mean(), L.min(), L.max(), ang.min(), (ang < 10).sum(),
    100 * (ang < 30).mean(), vol / ref - 1, engine, optimise, (engine + optimise) / engine))
EOF
}

volume() {  # volume MESH: the tets' total volume
  /usr/bin/python3 -c "
import sys, meshio, numpy as np
m = meshio.read(sys.argv[1]); P = m.points
T = np.vstack([c.data for c in m.cells if c.type == 'tetra']); X = [P[T[:, i]] for i in range(4)]
print(np.abs(np.einsum('ij,ij->i', X[1] - X[0], np.cross(X[2] - X[0], X[3] - X[0]))).sum() / 6)" "$1"
}

to_medit() {  # to_medit VTU MESH: gm-tet's tets (region + 1) and surface triangles (surface + 1)
  /usr/bin/python3 - "$@" << 'EOF'
import sys
import meshio, numpy as np
m = meshio.read(sys.argv[1])
tets, tris = [], []
for block, sid, reg in zip(m.cells, m.cell_data["surface_id"], m.cell_data["region"]):
    if block.type == "tetra":
        tets.append(np.column_stack([block.data + 1, reg + 1]))
    elif block.type == "triangle":
        tris.append(np.column_stack([block.data + 1, sid + 1]))
tets, tris = np.vstack(tets), np.vstack(tris)
with open(sys.argv[2], "w") as f:
    f.write("MeshVersionFormatted 1\nDimension 3\nVertices\n%d\n" % len(m.points))
    np.savetxt(f, np.column_stack([m.points, np.zeros(len(m.points))]), fmt="%.17g %.17g %.17g %d")
    f.write("Triangles\n%d\n" % len(tris))
    np.savetxt(f, tris, fmt="%d")
    f.write("Tetrahedra\n%d\n" % len(tets))
    np.savetxt(f, tets, fmt="%d")
    f.write("End\n")
EOF
}

seconds() {  # seconds REPORT KEY: gm-tet's report, tet.seconds.KEY
  /usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['tet']['seconds'][sys.argv[2]])" "$1" "$2"
}

# shellcheck source=bench/issue18_surfaces.sh
source "$here/issue18_surfaces.sh"

echo "Machine: $(nproc) cores, $(uname -m). Edge lengths over H from the written .vtu (numpy)."
echo
echo "| surface | run | tets | edges in band | mean | min | max | min dihedral | below 10 | below 30 | volume change | engine s | optimise s | (engine + optimise) / engine |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for c in $cases; do
  read -r inp h <<< "$(surface "$c")"
  tris=$(/usr/bin/python3 -c "import meshio,sys; m=meshio.read(sys.argv[1],file_format='abaqus'); print(sum(len(b.data) for b in m.cells if b.type=='triangle'))" "$inp" 2> /dev/null || echo "?")
  # The engine alone: the reference volume, and CGAL's input.
  "$bin/gm-tet" "$inp" --spacing "$h" --no-optimise -o "$tmp/raw.vtu" --report "$tmp/raw.json" -q
  ref=$(volume "$tmp/raw.vtu")
  for mode in "" "--optimise-threads 1" "--no-adapt-sizes"; do
    # shellcheck disable=SC2086
    "$bin/gm-tet" "$inp" --spacing "$h" $mode -o "$tmp/out.vtu" --report "$tmp/rep.json" -q
    echo "| $c @ $h m ($tris tri) | gm-tet \`--spacing $h ${mode}\` $(measure "$tmp/out.vtu" "$h" \
      "$(seconds "$tmp/rep.json" engine)" "$(seconds "$tmp/rep.json" optimise)" "$ref")"
  done
  [[ $cgal_runs == 1 ]] || continue
  to_medit "$tmp/raw.vtu" "$tmp/raw.mesh"
  if "$bin/bench_cgal_tet_remesh" "$tmp/raw.mesh" --spacing "$h" -o "$tmp/cgal.mesh" \
    > "$tmp/cgal.json" 2> "$tmp/cgal.err"; then
    cgal=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['seconds'])" "$tmp/cgal.json")
    echo "| $c @ $h m ($tris tri) | CGAL on \`--no-optimise\` $(measure "$tmp/cgal.mesh" "$h" \
      "$(seconds "$tmp/raw.json" engine)" "$cgal" "$ref")"
  else
    echo "| $c @ $h m ($tris tri) | CGAL on \`--no-optimise\`: failed, $(tail -c 200 "$tmp/cgal.err" | tr '\n|' '  ') |"
  fi
done
