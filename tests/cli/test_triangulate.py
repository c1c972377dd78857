#!/usr/bin/env python3
"""gm-triangulate tests (issue 14): horizons from picks.

- Claudius (shared/data/implicit-benchmark): the four horizons from their picks, with Fault.ts
  as a barrier: every pick used once, no horizon triangle meets the fault (gm-quality's exact
  count on the horizons and the fault together is the fault's own), no crossing, the border
  inside the picks' hull, deterministic.
- Generated: a faulted dipping horizon sampled on both sides of a vertical fault (the fault cuts
  it into two pieces, each with a border along the fault), a hole in the data kept or bridged by
  --keep-holes, duplicate picks merged, a VSet and an Irap file.
- Bad input: fewer than 3 picks, collinear picks, NaN, a CSV without X/Y/Z: exit 3, nothing
  written.

Run by CTest with Debian's /usr/bin/python3 (numpy, scipy)."""
import json
import os

import numpy as np

from harness import Harness

H = Harness("triangulate")
run, check, path = H.run, H.check, H.path
DATA = H.data


def quality(p):
    rc, q, err = run("gm-quality", p)
    return json.loads(q) if rc == 0 else {"error": err}


def read_obj(p):
    pts, faces, names, cur = [], {}, {}, None
    for line in open(p):
        if line.startswith("v "):
            pts.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("# geomesh surface"):
            kv = dict(t.split("=", 1) for t in line.split()[3:] if "=" in t)
            cur = kv["name"]
            faces[cur] = []
        elif line.startswith("f "):
            faces[cur].append([int(x) - 1 for x in line.split()[1:4]])
    return np.array(pts), {k: np.array(v) for k, v in faces.items()}


def pieces(tris):
    """Edge-connected pieces of a triangle set (numpy/scipy, independent of geomesh)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    edges = {}
    rows, cols = [], []
    for f, t in enumerate(tris):
        for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0])):
            k = (min(a, b), max(a, b))
            if k in edges:
                rows.append(f)
                cols.append(edges[k])
            edges[k] = f
    n = len(tris)
    m = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    return connected_components(m, directed=False)[0]


def claudius():
    d = os.path.join(DATA, "implicit-benchmark", "Claudius")
    picks = [os.path.join(d, f"{h}Points.csv") for h in "ABCD"]
    fault = os.path.join(d, "Fault.ts")
    out, rep = path("claudius.obj"), path("claudius.json")
    rc, _, err = run("gm-triangulate", *picks, "--faults", fault, "-o", out, "--report", rep)
    check("claudius: exit 0", rc == 0, err[-500:])
    if rc != 0:
        return
    r = json.load(open(rep))
    names = [s["name"] for s in r["surfaces"]]
    check("claudius: four horizons named from the files", names == ["APoints", "BPoints", "CPoints", "DPoints"], names)
    counts = [sum(1 for _ in open(p)) - 1 for p in picks]
    check("claudius: every pick read", [s["picks"] for s in r["surfaces"]] == counts, ([s["picks"] for s in r["surfaces"]], counts))
    pts, faces = read_obj(out)
    # Every (merged) pick is a vertex of its horizon, at its position.
    for h, p in zip("ABCD", picks):
        a = np.loadtxt(p, delimiter=";", skiprows=1, usecols=(0, 1, 2))
        used = np.unique(faces[f"{h}Points"])
        check(f"claudius {h}: the vertices are picks", len(used) <= len(a) and
              np.isin(np.round(pts[used], 3).view([('', float)] * 3), np.round(a, 3).view([('', float)] * 3)).all())
    q = quality(out)
    check("claudius: no crossing, no degenerate face", q.get("self_intersecting_pairs", -1) == 0 and
          q.get("overall", {}).get("degenerate", -1) == 0, (q.get("self_intersecting_pairs"), q.get("overall", {}).get("degenerate")))
    # The horizons and the fault together: no horizon face meets the fault.
    rc, _, err = run("gm-convert", out, fault, "-o", path("claudius_fault.obj"))
    check("claudius: horizons + fault convert", rc == 0, err[-300:])
    qf, q0 = quality(path("claudius_fault.obj")), quality(fault)
    check("claudius: no horizon triangle meets the fault (exact)",
          qf.get("self_intersecting_pairs", -1) == q0.get("self_intersecting_pairs", -2),
          (qf.get("self_intersecting_pairs"), q0.get("self_intersecting_pairs")))
    cut = {s["name"]: s["removed"]["fault"] for s in r["surfaces"]}
    check("claudius: the fault cuts D (and C)", cut["DPoints"] > 0, cut)
    rc, _, _ = run("gm-triangulate", *picks, "--faults", fault, "-o", path("claudius2.obj"), "-q")
    check("claudius: deterministic", rc == 0 and open(out, "rb").read() == open(path("claudius2.obj"), "rb").read())
    print("claudius: " + ", ".join(f"{s['name']} {s['picks']} picks -> {s['triangles']} triangles "
                                  f"(max edge {s['max_edge']:.0f} m, {s['removed']['border']} border, "
                                  f"{s['removed']['fault']} fault)" for s in r["surfaces"]))


def write_csv(name, xyz, extra=None, header="X;Y;Z"):
    with open(path(name), "w") as f:
        f.write(header + "\n")
        for i, p in enumerate(xyz):
            f.write(";".join("%.6f" % v for v in p) + ("" if extra is None else ";%s" % extra[i]) + "\n")
    return path(name)


def generated():
    rng = np.random.default_rng(7)
    # A dipping horizon, picks on a jittered grid, offset by a vertical fault at x = 500.
    x, y = np.meshgrid(np.arange(0, 1001, 25.0), np.arange(0, 801, 25.0))
    x = x.ravel() + rng.uniform(-5, 5, x.size)
    y = y.ravel() + rng.uniform(-5, 5, y.size)
    z = -1000.0 - 0.1 * x - 50.0 * (x > 500)
    keep = np.abs(x - 500) > 30  # no picks near the fault
    h = write_csv("dip.csv", np.c_[x, y, z][keep])
    with open(path("fault.obj"), "w") as f:
        for p in [(500, -100, -600), (500, 900, -600), (500, 900, -1400), (500, -100, -1400)]:
            f.write("v %g %g %g\n" % p)
        f.write("f 1 2 3\nf 1 3 4\n")
    rc, _, err = run("gm-triangulate", h, "--faults", path("fault.obj"), "-o", path("dip.obj"), "--report", path("dip.json"))
    check("generated: exit 0", rc == 0, err[-400:])
    if rc == 0:
        pts, faces = read_obj(path("dip.obj"))
        t = faces["dip"]
        check("generated: the fault cuts the horizon in two pieces (scipy)", pieces(t) == 2, pieces(t))
        side = np.sign(pts[t][:, :, 0] - 500)
        check("generated: no triangle has corners on both sides of the fault", (np.abs(side.sum(axis=1)) == 3).all())
        r = json.load(open(path("dip.json")))["surfaces"][0]
        check("generated: the border follows the data (no hull sliver: every edge <= max edge)",
              max(np.linalg.norm(pts[t[:, a]] - pts[t[:, b]], axis=1).max() for a, b in ((0, 1), (1, 2), (2, 0))) <= r["max_edge"] + 1e-9)
    # A hole in the data: kept when larger than --keep-holes, else bridged.
    hole = (x - 250) ** 2 + (y - 400) ** 2 > 120 ** 2
    hh = write_csv("hole.csv", np.c_[x, y, z][hole & (x < 480)])
    for keep_holes, expect in (("-1", 1), ("10000", 2)):
        rc, _, err = run("gm-triangulate", hh, "--keep-holes", keep_holes, "-o", path("hole.obj"), "--report", path("hole.json"))
        r = json.load(open(path("hole.json")))["surfaces"][0] if rc == 0 else {}
        pts, faces = read_obj(path("hole.obj")) if rc == 0 else (None, {})
        q = quality(path("hole.obj")) if rc == 0 else {}
        loops = q.get("overall", {}).get("boundary_loops", q.get("overall", {}).get("edges", {}).get("boundary_loops"))
        check(f"generated: --keep-holes {keep_holes}: {'kept' if expect == 2 else 'bridged'}",
              rc == 0 and r["holes"]["kept"] == (1 if expect == 2 else 0), (rc, err[-200:], r.get("holes")))
    # Duplicate picks merged.
    pd = np.c_[x, y, z][:200]
    dd = write_csv("dup.csv", np.r_[pd, pd[:50]])
    rc, _, err = run("gm-triangulate", dd, "-o", path("dup.obj"), "--report", path("dup.json"))
    r = json.load(open(path("dup.json")))["surfaces"][0] if rc == 0 else {}
    check("generated: 50 duplicate picks merged", rc == 0 and r["duplicates_merged"] == 50, (rc, r))
    # --split-by: one surface per value; VSet and Irap readers.
    sp = write_csv("split.csv", np.r_[pd, pd + [0, 0, -100]], extra=["top"] * 200 + ["base"] * 200, header="X;Y;Z;Unit")
    rc, _, err = run("gm-triangulate", sp, "--split-by", "Unit", "-o", path("split.obj"), "--report", path("split.json"))
    names = [s["name"] for s in json.load(open(path("split.json")))["surfaces"]] if rc == 0 else []
    check("generated: --split-by Unit makes two surfaces", sorted(names) == ["split_base", "split_top"], (rc, err[-200:], names))
    with open(path("p.vs"), "w") as f:
        f.write("GOCAD VSet 1\nHEADER {\nname: picks_vs\n}\n")
        for i, p in enumerate(pd):
            f.write("VRTX %d %.6f %.6f %.6f\n" % (i + 1, *p))
        f.write("END\n")
    with open(path("p.irap"), "w") as f:
        for p in pd:
            f.write("%.6f %.6f %.6f\n" % tuple(p))
        f.write("999.000000 999.000000 999.000000\n")
    for name, src in (("picks_vs", path("p.vs")), ("p", path("p.irap"))):
        rc, _, err = run("gm-triangulate", src, "-o", path(name + ".obj"), "--report", path(name + ".json"))
        r = json.load(open(path(name + ".json")))["surfaces"][0] if rc == 0 else {}
        check(f"generated: {os.path.basename(src)} read ({name}, 200 picks)", rc == 0 and r["name"] == name and r["picks"] == 200,
              (rc, err[-200:], r.get("name"), r.get("picks")))


def bad_input():
    cases = {
        "two picks": ("X;Y;Z\n0;0;0\n1;0;0\n", "needs 3"),
        "collinear": ("X;Y;Z\n0;0;0\n1;1;1\n2;2;2\n3;3;3\n", "one line"),
        "NaN": ("X;Y;Z\n0;0;0\n1;0;0\n0;1;nan\n", "not finite"),
        "no XYZ": ("A;B;C\n0;0;0\n1;0;0\n0;1;0\n", "no X, Y and Z"),
        "not a number": ("X;Y;Z\n0;0;0\n1;zero;0\n0;1;0\n", "not numbers"),
    }
    for name, (text, msg) in cases.items():
        with open(path("bad.csv"), "w") as f:
            f.write(text)
        out = path("bad_out.obj")
        rc, _, err = run("gm-triangulate", path("bad.csv"), "-o", out)
        check(f"bad input ({name}): exit 3, the file named, nothing written",
              rc == 3 and msg in err and "bad.csv" in err and not os.path.exists(out), (rc, err[-300:]))
    rc, _, err = run("gm-triangulate", path("bad.csv"), "-o", path("x.obj"), "--max-edge", "abc")
    check("bad option: exit 2", rc == 2, rc)


if os.path.isdir(os.path.join(DATA, "implicit-benchmark")):
    claudius()
else:
    H.skip("claudius", os.path.join(DATA, "implicit-benchmark"))
generated()
bad_input()
H.finish()
