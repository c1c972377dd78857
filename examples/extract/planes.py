#!/usr/bin/env python3
"""Three planes to insert into the extracted model (paper sec. 6.1, Fig. 9): one across the
whole domain, two smaller ones through parts of it. Written as OBJ grids of triangles.

usage: planes.py CUBE.json OUT_PREFIX [--step H]
The planes are placed from the cube's sidecar (its extent), so any cube size works; the
domain box for gm-intersect (the cube, half a cell in) goes to OUT_PREFIX_box.txt."""
import argparse
import json

ap = argparse.ArgumentParser()
ap.add_argument("cube")
ap.add_argument("prefix")
ap.add_argument("--step", type=float, default=50.0)
a = ap.parse_args()
m = json.load(open(a.cube))
(nx, ny, nz), o, d = m["dims"], m["origin"], m["spacing"]
lo = [o[i] - d[i] / 2 for i in range(3)]
hi = [lo[i] + m["dims"][i] * d[i] for i in range(3)]
ext = [hi[i] - lo[i] for i in range(3)]


def plane(name, corner, u, v):
    """A parallelogram corner + s u + t v (s, t in [0, 1]) as a grid of triangles."""
    nu = max(2, int(round((sum(x * x for x in u) ** 0.5) / a.step)))
    nv = max(2, int(round((sum(x * x for x in v) ** 0.5) / a.step)))
    with open(f"{a.prefix}_{name}.obj", "w") as f:
        f.write(f"# geomesh example plane {name}\n")
        for j in range(nv + 1):
            for i in range(nu + 1):
                s, t = i / nu, j / nv
                p = [corner[k] + s * u[k] + t * v[k] for k in range(3)]
                f.write("v %.6f %.6f %.6f\n" % tuple(p))
        for j in range(nv):
            for i in range(nu):
                q = j * (nu + 1) + i + 1
                f.write(f"f {q} {q + 1} {q + nu + 2}\nf {q} {q + nu + 2} {q + nu + 1}\n")


# Across the whole domain: a vertical plane at 40% of x, beyond the cube on every side.
plane("across", [lo[0] + 0.4 * ext[0], lo[1] - 0.05 * ext[1], lo[2] - 0.05 * ext[2]],
      [0, 1.1 * ext[1], 0], [0.05 * ext[0], 0, 1.1 * ext[2]])
# Two smaller ones: a dipping plane in the deep part, a vertical one near a corner.
plane("deep", [lo[0] + 0.6 * ext[0], lo[1] + 0.2 * ext[1], lo[2] + 0.55 * ext[2]],
      [0.3 * ext[0], 0, 0.1 * ext[2]], [0, 0.5 * ext[1], 0])
plane("corner", [lo[0] + 0.1 * ext[0], lo[1] + 0.75 * ext[1], lo[2] + 0.2 * ext[2]],
      [0.25 * ext[0], 0.05 * ext[1], 0], [0, 0, 0.5 * ext[2]])

with open(f"{a.prefix}_box.txt", "w") as f:
    box = [lo[i] + d[i] / 2 for i in range(3)] + [hi[i] - d[i] / 2 for i in range(3)]
    f.write(",".join("%g" % x for x in box) + "\n")
