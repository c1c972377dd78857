#!/usr/bin/env python3
"""The paper's sec. 6.3 workflow on Claudius (issue 14; shared/data/implicit-benchmark): horizons
picked on seismic, as point sets, and an interpreted fault that stops inside the box, closed into
a watertight model and meshed:

  gm-triangulate [ABCD]Points.csv --faults Fault.ts -> gm-extend --tolerance 400 --overshoot 0.5
  -> gm-intersect --trim 400 -> gm-remesh --spacing 100 -> gm-tet

in the box the data's README gives. Checked on the written files and by independent measures:
- gm-intersect: the 5 regions above A, A-B, B-C, C-D, below D; 0 exact self-intersections; no
  open edge of a horizon inside the box (read from the OBJ: edges with one face in the whole
  model), the fault's free tip open;
- gm-remesh: 0 self-intersections (gm-quality on the written file), the same regions;
- gm-tet: 5 regions, the tetrahedra's volume (numpy, from the .inp) is the box's;
- the picks' distance to their final horizon (numpy: point to triangle, nearest triangles),
  median and 95th percentile, printed with the chain's time (not asserted: bench/RESULTS.md).

Run by CTest with Debian's /usr/bin/python3 (numpy, scipy)."""
import json
import os
import time

import numpy as np
from scipy.spatial import cKDTree

from harness import Harness

H = Harness("claudius")
run, check, path = H.run, H.check, H.path
DIR = os.path.join(H.data, "implicit-benchmark", "Claudius")
BOX = "548800,7816600,-11010,552500,7822000,-8400"
LO, HI = np.array([548800, 7816600, -11010.0]), np.array([552500, 7822000, -8400.0])


def read_inp(fn):
    """Nodes, triangles per ELSET (S3) and tetrahedra (C3D4) of an Abaqus .inp."""
    nodes, tris, tets, mode, cur = {}, {}, [], None, None
    for line in open(fn):
        if line.startswith("**"):
            continue
        if line.startswith("*"):
            u = line.upper()
            mode = None
            if u.startswith("*NODE"):
                mode = "n"
            elif u.startswith("*ELEMENT"):
                kw = {k.strip().upper(): v.strip() for k, v in (x.split("=") for x in line.split(",")[1:] if "=" in x)}
                if kw.get("TYPE") == "S3":
                    mode, cur = "s", kw.get("ELSET")
                    tris.setdefault(cur, [])
                elif kw.get("TYPE", "").startswith("C3D4"):
                    mode = "t"
            continue
        p = [t for t in line.replace(",", " ").split()]
        if mode == "n":
            nodes[int(p[0])] = [float(x) for x in p[1:4]]
        elif mode == "s":
            tris[cur].append([int(x) for x in p[1:4]])
        elif mode == "t":
            tets.append([int(x) for x in p[1:5]])
    return nodes, tris, tets


def point_triangle_distance(p, a, b, c):
    """Distance from points p (n x 3) to triangles (a, b, c) (n x 3 each), Ericson 5.1.5."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = (ab * ap).sum(1), (ac * ap).sum(1)
    bp = p - b
    d3, d4 = (ab * bp).sum(1), (ac * bp).sum(1)
    cp = p - c
    d5, d6 = (ab * cp).sum(1), (ac * cp).sum(1)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    denom = np.where(va + vb + vc == 0, 1, va + vb + vc)
    q = a + ab * (vb / denom)[:, None] + ac * (vc / denom)[:, None]
    cases = [
        (d1 <= 0) & (d2 <= 0), (d3 >= 0) & (d4 <= d3), (d6 >= 0) & (d5 <= d6),
        (vc <= 0) & (d1 >= 0) & (d3 <= 0), (vb <= 0) & (d2 >= 0) & (d6 <= 0),
        (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0)]
    with np.errstate(divide="ignore", invalid="ignore"):
        vals = [a, b, c, a + ab * (d1 / (d1 - d3))[:, None], a + ac * (d2 / (d2 - d6))[:, None],
                b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))[:, None]]
    done = np.zeros(len(p), bool)
    for m, v in zip(cases, vals):
        m = m & ~done
        q[m] = v[m]
        done |= m
    return np.linalg.norm(p - q, axis=1)


def distances(points, X, T):
    """Distance of every point to the triangle mesh (X, T): the 24 triangles nearest by centroid
    (more than enough at these spacings), exactly."""
    cen = X[T].mean(axis=1)
    _, idx = cKDTree(cen).query(points, k=24)
    best = np.full(len(points), np.inf)
    for j in range(idx.shape[1]):
        t = T[idx[:, j]]
        best = np.minimum(best, point_triangle_distance(points, X[t[:, 0]], X[t[:, 1]], X[t[:, 2]]))
    return best


def open_edges_obj(fn):
    """Edges with exactly one face in the whole model, by surface name, from a geomesh OBJ."""
    cur, faces = None, []
    for line in open(fn):
        if line.startswith("# geomesh surface"):
            cur = dict(kv.split("=", 1) for kv in line.split()[3:])["name"]
        elif line.startswith("f "):
            faces.append((cur, [int(t.split("/")[0]) for t in line.split()[1:4]]))
    count, owner = {}, {}
    for name, f in faces:
        for k in range(3):
            e = tuple(sorted((f[k], f[(k + 1) % 3])))
            count[e] = count.get(e, 0) + 1
            owner[e] = name
    by = {}
    for e, c in count.items():
        if c == 1:
            by[owner[e]] = by.get(owner[e], 0) + 1
    return by


def main():
    picks = [os.path.join(DIR, f"{h}Points.csv") for h in "ABCD"]
    tri, ext, model, rem, tet = (path(n) for n in ("tri.obj", "ext.obj", "model.obj", "rem.inp", "tet.inp"))
    steps = [
        ("gm-triangulate", *picks, "--faults", os.path.join(DIR, "Fault.ts"), "--max-edge", "8000", "-o", tri),
        ("gm-extend", tri, os.path.join(DIR, "Fault.ts"), "--tolerance", "400", "--overshoot", "0.5", "--box", BOX,
         "-o", ext, "--report", path("extend.json")),
        ("gm-intersect", ext, "--box", BOX, "--spacing", "100", "--trim", "400", "-o", model, "--report",
         path("intersect.json")),
        ("gm-remesh", model, "--spacing", "100", "-o", rem, "--report", path("remesh.json")),
        ("gm-tet", rem, "-o", tet, "--report", path("tet.json")),
    ]
    times = []
    for tool, *argv in steps:
        t0 = time.time()
        rc, _, err = run(tool, *argv, "-q")
        times.append(time.time() - t0)
        check(f"{tool}: exit 0", rc == 0, err[-500:])
        if rc != 0:
            return
    want = ["above_APoints", "between_APoints_and_BPoints", "between_BPoints_and_CPoints",
            "between_CPoints_and_DPoints", "below_DPoints"]
    r = json.load(open(path("intersect.json")))
    names = sorted(x["name"] for x in r["regions"] if not x["universe"])
    check("gm-intersect: the 5 regions above A, A-B, B-C, C-D, below D", names == sorted(want), names)
    check("gm-intersect: 0 self-intersections", r["self_intersecting_pairs"] == 0, r["self_intersecting_pairs"])
    by = open_edges_obj(model)
    check("gm-intersect: no open horizon edge inside the box (the fault's tip only)",
          set(by) <= {"SmallFault"} and by.get("SmallFault", 0) > 0, by)
    q = json.loads(run("gm-quality", rem)[1])
    check("gm-remesh: 0 self-intersections (gm-quality)", q["self_intersecting_pairs"] == 0, q["self_intersecting_pairs"])
    t = json.load(open(path("tet.json")))
    regions = t["tet"]["quality"]["regions"]
    check("gm-tet: 5 regions", len(regions) == 5, len(regions))
    nodes, tris, tets = read_inp(tet)
    ids = np.array(sorted(nodes))
    X = np.array([nodes[i] for i in ids])
    index = {n: k for k, n in enumerate(ids)}
    Tt = np.vectorize(index.get)(np.array(tets))
    a, b, c, d = (X[Tt[:, k]] for k in range(4))
    vol = np.abs(np.einsum("ij,ij->i", b - a, np.cross(c - a, d - a))).sum() / 6.0
    box = float(np.prod(HI - LO))
    check("gm-tet: the tetrahedra fill the box (1e-9)", abs(vol - box) / box < 1e-9, (vol, box))
    # The picks against their final (remeshed) horizon.
    rn, rt, _ = read_inp(rem)
    rid = np.array(sorted(rn))
    RX = np.array([rn[i] for i in rid])
    rindex = {n: k for k, n in enumerate(rid)}
    figures = []
    for h, fn in zip("ABCD", picks):
        P = np.genfromtxt(fn, delimiter=";", skip_header=1)[:, :3]
        P = P[np.all((P >= LO) & (P <= HI), axis=1)]
        T = np.vectorize(rindex.get)(np.array(rt[h + "Points"]))
        dist = distances(P, RX, T)
        figures.append((h, np.median(dist), np.percentile(dist, 95), dist.max()))
        check(f"picks of {h}: 95% within 25 m of the final horizon", np.percentile(dist, 95) < 25.0,
              np.percentile(dist, 95))
    print("claudius: picks to their horizon after the chain (median / 95th / max, m): " +
          ", ".join(f"{h} {m:.2f} / {p:.2f} / {x:.1f}" for h, m, p, x in figures))
    print("claudius: " + ", ".join(f"{s[0]} {dt:.2f} s" for s, dt in zip(steps, times)) +
          f"; chain {sum(times):.1f} s; {len(tets)} tets")


if os.path.isdir(DIR):
    main()
else:
    H.skip("claudius", DIR)
H.finish()
