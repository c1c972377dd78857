#!/usr/bin/env python3
"""Writes the bundled example of geomesh: examples/layered/, two gently folded horizons and one
dipping normal fault, triangulated separately at different resolutions (as different teams
would), in GOCAD TSurf. Nothing is shared between the surfaces: gm-intersect makes them
conform. Deterministic: same output every run. Usage: make_example.py [OUTDIR]"""
import math
import os
import sys

out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "examples", "layered")
os.makedirs(out, exist_ok=True)

X0, X1, Y0, Y1 = 0.0, 4000.0, 0.0, 3000.0


def grid(nx, ny, z, x0=X0, x1=X1, y0=Y0, y1=Y1):
    pts, tris = [], []
    for j in range(ny + 1):
        for i in range(nx + 1):
            x = x0 + (x1 - x0) * i / nx
            y = y0 + (y1 - y0) * j / ny
            pts.append((x, y, z(x, y)))
    for j in range(ny):
        for i in range(nx):
            a = j * (nx + 1) + i
            b, c, d = a + 1, a + nx + 2, a + nx + 1
            if (i + j) % 2 == 0:
                tris += [(a, b, c), (a, c, d)]
            else:
                tris += [(a, b, d), (b, c, d)]
    return pts, tris


def write_tsurf(f, name, kind, pts, tris):
    f.write("GOCAD TSurf 1\nHEADER {\nname:%s\n}\n" % name)
    f.write("GOCAD_ORIGINAL_COORDINATE_SYSTEM\nNAME Default\nAXIS_NAME \"X\" \"Y\" \"Z\"\n"
            "AXIS_UNIT \"m\" \"m\" \"m\"\nZPOSITIVE Elevation\nEND_ORIGINAL_COORDINATE_SYSTEM\n")
    f.write("GEOLOGICAL_TYPE %s\nTFACE\n" % kind)
    for k, p in enumerate(pts):
        f.write("VRTX %d %.6f %.6f %.6f\n" % (k + 1, p[0], p[1], p[2]))
    for t in tris:
        f.write("TRGL %d %d %d\n" % (t[0] + 1, t[1] + 1, t[2] + 1))
    f.write("END\n")


def fold(depth, amp):
    return lambda x, y: -depth + amp * math.sin(2 * math.pi * x / 4000.0) * math.cos(math.pi * y / 3000.0)


with open(os.path.join(out, "horizons.ts"), "w") as f:
    p, t = grid(24, 18, fold(1000.0, 120.0))
    write_tsurf(f, "top_reservoir", "top", p, t)
    p, t = grid(40, 30, fold(1600.0, 80.0))  # a finer team
    write_tsurf(f, "base_reservoir", "top", p, t)

# A plane dipping 60 degrees, striking along y, from above the top to below the base.
def fault(nx, ny):
    pts, tris = [], []
    dip = math.radians(60.0)
    for j in range(ny + 1):
        for i in range(nx + 1):
            y = Y0 - 100 + (Y1 - Y0 + 200) * i / nx
            z = -400.0 - 1600.0 * j / ny
            x = 1800.0 + (-z - 400.0) / math.tan(dip)
            pts.append((x, y, z))
    for j in range(ny):
        for i in range(nx):
            a = j * (nx + 1) + i
            tris += [(a, a + 1, a + nx + 2), (a, a + nx + 2, a + nx + 1)]
    return pts, tris


with open(os.path.join(out, "fault.ts"), "w") as f:
    p, t = fault(16, 10)
    write_tsurf(f, "F1", "normal_fault", p, t)
print("wrote", out)
