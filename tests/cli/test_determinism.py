#!/usr/bin/env python3
"""Determinism (issue 20): every tool, run twice on the same input with the same options, writes
identical bytes. Generated inputs (a two-block cube, picks on both sides of a fault, a faulted
layer cake short of its fault), run as a chain: gm-extract, gm-triangulate, gm-extend,
gm-intersect, gm-remesh, gm-tet (TetGen; HXT in test_volume.py, on RING A4),
gm-convert to each written format, gm-quality's JSON and gm-view's PNG and SVG.

Run by CTest with Debian's /usr/bin/python3 (numpy)."""
import json
import os

import numpy as np

from harness import Harness

H = Harness("determinism")
run, check, path = H.run, H.check, H.path


def twice(tool, argv, out):
    """Runs tool twice, writing `out` under two names; checks the two files' bytes are the
    same, and keeps the first as `out`."""
    got = []
    for k in (1, 2):
        stem, ext = os.path.splitext(out)
        o = f"{stem}_{k}{ext}"
        rc, stdout, err = run(tool, *[o if a == out else a for a in argv])
        if not check(f"{tool} run {k}: exit 0", rc == 0, err[-300:]):
            return None
        got.append(open(o, "rb").read() if os.path.exists(o) else b"")
    check(f"{tool}: the two runs write identical bytes ({len(got[0])} bytes)", got[0] == got[1] and len(got[0]) > 0)
    stem, ext = os.path.splitext(out)
    os.replace(f"{stem}_1{ext}", out)
    return out


def tsurf(name, pts, tris, kind="top"):
    with open(path(name + ".ts"), "w") as f:
        f.write(f"GOCAD TSurf 1\nHEADER {{\nname: {name}\n}}\nGEOLOGICAL_TYPE {kind}\nTFACE\n")
        for i, p in enumerate(pts):
            f.write("VRTX %d %.6f %.6f %.6f\n" % (i + 1, *p))
        for t in tris:
            f.write("TRGL %d %d %d\n" % tuple(np.asarray(t) + 1))
        f.write("END\n")
    return path(name + ".ts")


def grid(name, x0, x1, y0, y1, f, step, kind="top", vertical=False):
    xs, ys = np.arange(x0, x1 + 1e-9, step), np.arange(y0, y1 + 1e-9, step)
    pts = [(f(u, v), u, v) if vertical else (u, v, f(u, v)) for v in ys for u in xs]
    n = len(xs)
    tris = []
    for j in range(len(ys) - 1):
        for i in range(n - 1):
            a, b, c, d = j * n + i, j * n + i + 1, (j + 1) * n + i + 1, (j + 1) * n + i
            tris += [(a, b, c), (a, c, d)]
    return tsurf(name, pts, tris, kind)


def main():
    # gm-extract on a two-layer raw cube.
    dims = [12, 10, 8]
    vp = np.where(np.arange(dims[2])[:, None, None] < 4, 2000.0, 3000.0) * np.ones(dims[::-1])
    vp = vp.astype("float32")
    open(path("cube.raw"), "wb").write(np.ascontiguousarray(vp).tobytes())
    json.dump({"dims": dims, "origin": [0, 0, 0], "spacing": [100, 100, 10], "dtype": "float32",
               "properties": {"vp": "cube.raw"}}, open(path("cube.json"), "w"))
    twice("gm-extract", [path("cube.json"), "--ranges", "0,2500,4000", "-o", path("cube.inp"), "-q"], path("cube.inp"))
    # gm-triangulate on picks either side of a fault.
    rng = np.random.RandomState(5)
    xy = rng.uniform(0, 1000, size=(400, 2))
    with open(path("picks.csv"), "w") as f:
        f.write("X;Y;Z\n")
        for x, y in xy:
            if abs(x - 500) > 30:
                f.write(f"{x:.3f};{y:.3f};{-1000 - 0.05 * x - (60 if x > 500 else 0):.3f}\n")
    fault = grid("F", -100, 1100, -1500, -500, lambda u, v: 500.0, 100.0, kind="fault", vertical=True)
    twice("gm-triangulate", [path("picks.csv"), "--faults", fault, "-o", path("picks.obj"), "-q"], path("picks.obj"))
    # The chain on a layer cake 30 m short of the fault.
    h1 = grid("h1", -100, 470, -100, 1100, lambda x, y: -1000 - 0.05 * x, 50.0)
    h2 = grid("h2", 530, 1100, -100, 1100, lambda x, y: -1080 - 0.05 * x, 50.0)
    box = "0,0,-1400,1000,1000,-600"
    ext = twice("gm-extend", [h1, h2, fault, "--tolerance", "60", "--box", box, "-o", path("ext.obj"), "-q"],
                path("ext.obj"))
    if not ext:
        return
    model = twice("gm-intersect", [ext, "--box", box, "--spacing", "100", "-o", path("model.inp"), "-q"],
                  path("model.inp"))
    if not model:
        return
    rem = twice("gm-remesh", [model, "--spacing", "100", "-o", path("rem.inp"), "-q"], path("rem.inp"))
    if not rem:
        return
    tet = twice("gm-tet", [rem, "-o", path("tet.inp"), "-q"], path("tet.inp"))
    if not tet:
        return
    for ext_ in ("vtu", "msh", "obj", "ts", "off", "ply", "stl"):
        src = tet if ext_ in ("vtu", "msh") else rem
        twice("gm-convert", [src, "-o", path(f"conv.{ext_}"), "-q"], path(f"conv.{ext_}"))
    twice("gm-quality", [tet, "-o", path("q.json")], path("q.json"))
    twice("gm-view", [rem, "--edges", "--size", "400,300", "-o", path("rem.png"), "-q"], path("rem.png"))
    twice("gm-view", [tet, "--cut", "X=50%", "--size", "400,300", "-o", path("cut.png"), "-q"], path("cut.png"))
    twice("gm-view", [rem, "--color", "quality", "--size", "400,300", "-o", path("rem.svg"), "-q"], path("rem.svg"))


main()
H.finish()
