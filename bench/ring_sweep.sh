#!/usr/bin/env bash
# RING A1, A2 and A4 across spacings (issue 17, part 3): each model remeshed by gm-remesh at H,
# then filled by gm-tet, with its graded default and with --spacing H. Per run, measured here
# from the written files (numpy; meshio reads the .vtu):
# - surface triangles below 10 deg, and how many of them gm-remesh's report explains by a check
#   (close_curves, short_curve: forced while the curve edges stay in the band; sharp_corner:
#   the sector where two curves meet) or not (not_forced);
# - tets below 10 deg, and how many of them are forced by the surface: the tet's smallest
#   dihedral angle is at an edge on its region's boundary (the region's tets around that edge
#   add up to less than 360 deg) where the region's wedge, the sum of those angles, is itself
#   below 10 deg (no tet there can do better);
# - the minimum dihedral angle and the share of tets below 30 deg.
# Usage: bench/ring_sweep.sh BUILD_DIR   (Markdown on stdout)
# Environment: GEOMESH_SHARED_DATA (default ../shared/data), MODELS (default "A1 A2 A4"),
# SPACINGS (default "150 200 300 400 600"), REMESH_ARGS (more gm-remesh options, e.g.
# "--thickness 1").
set -euo pipefail
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
bin=$(cd "$build/bin" && pwd)
data=${GEOMESH_SHARED_DATA:-$here/../../shared/data}
models=${MODELS:-A1 A2 A4}
spacings=${SPACINGS:-150 200 300 400 600}
read -r -a remesh_args <<< "${REMESH_ARGS:-}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
ring=$data/ringmesh-models
if [[ ! -d $ring ]]; then
  echo "ring_sweep.sh: $ring not found (GEOMESH_SHARED_DATA)" >&2
  exit 1
fi

measure() {  # measure SURFACE.inp REMESH_REPORT TETS.vtu H: one row's figures after the H column
  /usr/bin/python3 - "$@" << 'EOF'
import json, sys
import meshio, numpy as np
surf, rep, vtu, h = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4])
# Surface triangles below 10 deg, from the file.
nodes, tris, mode = {}, [], None
for line in open(surf):
    if line.startswith("**"):
        continue
    if line.startswith("*"):
        u = line.upper()
        mode = "n" if u.startswith("*NODE") else ("e" if "TYPE=S3" in u else None)
        continue
    if mode == "n":
        a = line.split(","); nodes[int(a[0])] = [float(x) for x in a[1:4]]
    elif mode == "e":
        a = [int(x) for x in line.split(",")]; tris.append(a[1:4])
ids = {k: i for i, k in enumerate(sorted(nodes))}
P = np.array([nodes[k] for k in sorted(nodes)])
T = np.array([[ids[k] for k in t] for t in tris])
def angles(A, B, C):
    def at(p, q, r):
        u, v = q - p, r - p
        return np.degrees(np.arctan2(np.linalg.norm(np.cross(u, v), axis=1), (u * v).sum(1)))
    return np.minimum(np.minimum(at(A, B, C), at(B, C, A)), at(C, A, B))
ta = angles(P[T[:, 0]], P[T[:, 1]], P[T[:, 2]])
r = json.load(open(rep))["remesh"]
why = r.get("below_10_deg_by_reason", {})
# Tets: dihedral angles at their six edges, the region's wedge at each edge.
m = meshio.read(vtu)
Q = m.points
ci = [i for i, c in enumerate(m.cells) if c.type == "tetra"][0]
X = m.cells[ci].data
reg = np.asarray(m.cell_data["region"][ci]).ravel()
pairs = [(0, 1, 2, 3), (0, 2, 1, 3), (0, 3, 1, 2), (1, 2, 0, 3), (1, 3, 0, 2), (2, 3, 0, 1)]
D = np.empty((len(X), 6))
for k, (i, j, a, b) in enumerate(pairs):
    p, q, s, t = Q[X[:, i]], Q[X[:, j]], Q[X[:, a]], Q[X[:, b]]
    e = (q - p) / np.linalg.norm(q - p, axis=1)[:, None]
    u = s - p; u -= (u * e).sum(1)[:, None] * e
    v = t - p; v -= (v * e).sum(1)[:, None] * e
    D[:, k] = np.degrees(np.arctan2(np.linalg.norm(np.cross(u, v), axis=1), (u * v).sum(1)))
md = D.min(1)
# Wedge per (region, edge): sum of the dihedral angles of the region's tets at it.
E = np.sort(np.stack([X[:, [i, j]] for (i, j, _, _) in pairs], 1), axis=2)  # tets x 6 x 2
key = (reg[:, None].astype(np.int64) * (len(Q) + 1) + E[:, :, 0]) * (len(Q) + 1) + E[:, :, 1]
uk, inv = np.unique(key.ravel(), return_inverse=True)
wedge = np.bincount(inv, weights=D.ravel())
bad = np.where(md < 10)[0]
forced = 0
for t in bad:
    k = int(np.argmin(D[t]))
    w = wedge[inv[t * 6 + k]]
    forced += w < 359.0 and w < 10.0
print(f"{len(T)} | {int((ta < 10).sum())} | {why.get('close_curves', 0)} / {why.get('short_curve', 0)} / "
      f"{why.get('sharp_corner', 0)} / {why.get('not_forced', 0)} | {ta.min():.2f}#{len(X)} | {len(bad)} | {forced} | {md.min():.2f} | "
      f"{100 * (md < 30).mean():.2f}%")
EOF
}

echo "| model | H m | gm-remesh s | triangles | below 10 deg | close curves / short curve / sharp corner / not forced | min angle | gm-tet | tets | below 10 deg | forced | min dihedral | below 30 deg |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for model in $models; do
  for h in $spacings; do
    surf=$tmp/${model}_$h.inp
    t0=$(date +%s.%N)
    "$bin/gm-remesh" "$ring/model$model.ml" --spacing "$h" "${remesh_args[@]}" -o "$surf" \
      --report "$tmp/r.json" -q
    s=$(echo "$(date +%s.%N) - $t0" | bc)
    for mode in default spacing; do
      args=()
      [[ $mode == spacing ]] && args=(--spacing "$h")
      "$bin/gm-tet" "$surf" "${args[@]}" -o "$tmp/t.vtu" -q 2> /dev/null
      row=$(measure "$surf" "$tmp/r.json" "$tmp/t.vtu" "$h")
      label=$([[ $mode == spacing ]] && echo "\`--spacing $h\`" || echo "default")
      printf '| %s | %s | %.1f | %s | %s | %s |\n' "$model" "$h" "$s" "${row%%#*}" "$label" "${row#*#}"
    done
  done
done
