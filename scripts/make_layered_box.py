#!/usr/bin/env python3
"""Writes examples/box/layers.inp: a closed, conforming surface model of three layers, as
gm-intersect makes them: a 4 km x 3 km box from the surface (z = 0) to 2 km depth (z = -2000),
cut by two folded horizons that span it. The box sides are triangulated so that the horizons'
boundary curves are their edges (shared nodes), each side face is split into one patch per layer,
and the regions layer_1..layer_3 (and the universe) are listed as sides of patches, in geomesh's
Abaqus .inp convention (*ELSET PATCH_<id>, *SURFACE REGION_<name> with SPOS/SNEG). The mesh is
coarse and stretched on purpose: gm-remesh makes it isotropic before gm-tet fills it.
Deterministic. Usage: make_layered_box.py [OUTFILE]"""
import math
import os
import sys

out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
    os.path.dirname(__file__), "..", "examples", "box", "layers.inp")
os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)

LX, LY, TOP, BOTTOM = 4000.0, 3000.0, 0.0, -2000.0
NX, NY = 16, 12  # grid of the horizons and of the top and bottom
NZ = 3           # rows per layer on the sides


def h1(x, y):
    return -700.0 + 120.0 * math.sin(2 * math.pi * x / LX) * math.cos(math.pi * y / LY)


def h2(x, y):
    return -1300.0 + 90.0 * math.cos(2 * math.pi * x / LX + 0.5) + 60.0 * math.sin(math.pi * y / LY)


LEVELS = [lambda x, y: TOP, h1, h2, lambda x, y: BOTTOM]  # top to bottom

nodes = {}   # key -> id
coords = []


def node(key, p):
    if key not in nodes:
        nodes[key] = len(coords) + 1
        coords.append(p)
    return nodes[key]


def xy(i, j):
    return LX * i / NX, LY * j / NY


def level_node(k, i, j):
    x, y = xy(i, j)
    return node(("L", k, i, j), (x, y, LEVELS[k](x, y)))


def side_node(k, t, i, j):
    """Node of the side faces between level k (t = 0) and k + 1 (t = NZ)."""
    if t == 0:
        return level_node(k, i, j)
    if t == NZ:
        return level_node(k + 1, i, j)
    x, y = xy(i, j)
    z = LEVELS[k](x, y) + (LEVELS[k + 1](x, y) - LEVELS[k](x, y)) * t / NZ
    return node(("S", k, t, i, j), (x, y, z))


surfaces = []  # (name, kind, [(patch, (a, b, c))])
# Levels: normals up (+z). Patch ids: 1 top, 2 h1, 3 h2, 4 bottom.
for k, (name, kind) in enumerate([("top", "boundary"), ("h1", "horizon"), ("h2", "horizon"),
                                  ("bottom", "boundary")]):
    tris = []
    for j in range(NY):
        for i in range(NX):
            a, b = level_node(k, i, j), level_node(k, i + 1, j)
            c, d = level_node(k, i + 1, j + 1), level_node(k, i, j + 1)
            tris += [(k + 1, (a, b, c)), (k + 1, (a, c, d))]
    surfaces.append((name, kind, tris))

# Sides: outward normals; one patch per (side, layer): ids 10 + 3 * side + layer.
SIDES = [  # name, the boundary line as (i, j) along a parameter s, outward when walked this way
    ("south", [(i, 0) for i in range(NX + 1)]),
    ("east", [(NX, j) for j in range(NY + 1)]),
    ("north", [(i, NY) for i in range(NX, -1, -1)]),
    ("west", [(0, j) for j in range(NY, -1, -1)]),
]
for si, (name, line) in enumerate(SIDES):
    tris = []
    for k in range(3):
        patch = 10 + 3 * si + k
        for t in range(NZ):
            for s in range(len(line) - 1):
                (i0, j0), (i1, j1) = line[s], line[s + 1]
                # walking along the line with the domain on the left, down is -z: the face
                # (p0 low, p1 low, p1 high) has its normal outward.
                lo0, lo1 = side_node(k, t + 1, i0, j0), side_node(k, t + 1, i1, j1)
                hi0, hi1 = side_node(k, t, i0, j0), side_node(k, t, i1, j1)
                tris += [(patch, (lo0, lo1, hi1)), (patch, (lo0, hi1, hi0))]
    surfaces.append((name, "boundary", tris))


def check_outward():
    """The side normals point away from the box centre (a guard on the construction)."""
    cx, cy = LX / 2, LY / 2
    for name, _, tris in surfaces[4:]:
        for _, (a, b, c) in tris[:1]:
            pa, pb, pc = coords[a - 1], coords[b - 1], coords[c - 1]
            u = [pb[m] - pa[m] for m in range(3)]
            v = [pc[m] - pa[m] for m in range(3)]
            n = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])
            g = ((pa[0] + pb[0] + pc[0]) / 3 - cx, (pa[1] + pb[1] + pc[1]) / 3 - cy)
            assert n[0] * g[0] + n[1] * g[1] > 0, name


check_outward()

# Regions (SPOS: the region is on the normal side).
regions = []
for k in range(3):
    sides = [(k + 1, "SNEG"), (k + 2, "SPOS")] + [(10 + 3 * si + k, "SNEG") for si in range(4)]
    regions.append((f"layer_{k + 1}", sides, 0))
regions.append(("universe", [(1, "SPOS"), (4, "SNEG")] + [(10 + 3 * si + k, "SPOS")
                                                          for si in range(4) for k in range(3)], 1))

lines = ["*HEADING", "geomesh example: three layers in a box",
         "** geomesh model units=m zpositive=elevation crs=- name=layered_box", "*NODE, NSET=NALL"]
for n, p in enumerate(coords, 1):
    lines.append(f"{n}, {p[0]:.17g}, {p[1]:.17g}, {p[2]:.17g}")
patch_elements = {}
eid = 0
for sid, (name, kind, tris) in enumerate(surfaces):
    lines.append(f"** geomesh surface id={sid} kind={kind} name={name}")
    lines.append(f"*ELEMENT, TYPE=S3, ELSET={name}")
    for patch, (a, b, c) in tris:
        eid += 1
        lines.append(f"{eid}, {a}, {b}, {c}")
        patch_elements.setdefault(patch, []).append(eid)
for patch in sorted(patch_elements):
    lines.append(f"*ELSET, ELSET=PATCH_{patch}")
    ids = patch_elements[patch]
    for s in range(0, len(ids), 16):
        lines.append(", ".join(map(str, ids[s:s + 16])))
for rid, (name, sides, universe) in enumerate(regions):
    lines.append(f"** geomesh region id={rid} universe={universe} set=REGION_{name} name={name}")
    lines.append(f"*SURFACE, NAME=REGION_{name}, TYPE=ELEMENT")
    lines += [f"PATCH_{p}, {side}" for p, side in sides]
with open(out, "w") as f:
    f.write("\n".join(lines) + "\n")
print(f"{out}: {len(coords)} nodes, {eid} triangles, {len(surfaces)} surfaces, {len(regions)} regions")
