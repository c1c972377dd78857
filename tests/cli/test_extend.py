#!/usr/bin/env python3
"""gm-extend tests (issue 14, paper sec. 3.4): generated faulted layer cakes whose horizons stop
short of a vertical fault. Checked through gm-intersect's own report (regions, open edges,
exact self-intersections) and on the written OBJ (the extension strips' normals against the
border strip's).

- gaps shorter than the tolerance are closed: without gm-extend gm-intersect finds 2 regions
  and open edges, with it the 4 the model has and none;
- a gap longer than the tolerance is left open and reported;
- dipping horizons: each strip follows the dip of its border (normals within 2 deg);
- a horizon stopping short of a face of the --box is extended to it;
- a fault curved in plan, horizons cut from grids along it (zigzag borders, spikes) 30 and 40 m
  short: with --overshoot and --trim, 4 regions, no open edge, no self-intersection;
- jagged borders cut from 25 m grids, 40 m past and 40 m short of the fault in turn: notches
  filled, the edges across the fault fanned, the flaps trimmed: 4 regions, no open edge;
- the issue's faulted layer cake (three horizons per block, coarse grids, borders between 40 m
  past and 115 m short of the fault) and a sweep around it (grids 25-75 m, 30-140 m short,
  wiggles every 250-700 m): 8 regions where gm-intersect alone finds 2, no open edge, no exact
  crossing; with the tolerance below the widest gaps, those stay open, each reaching farther
  than the tolerance from the fault;
- two faults meeting in a T with a horizon per fault block, each 30 m short of both: the gaps,
  the one at the faults' junction included (a point on both), are closed: 6 regions, no open
  edge, no exact self-intersection, where gm-intersect alone leaks;
- gm-intersect --trim: a 40 m overshoot past the fault is removed (not with --trim 20); gm-extend
  --overshoot then --trim closes the gaps through crossings;
- Drogon: no open horizon edge within 50 m of F5 after gm-extend;
- bad input: tolerance <= 0, an unknown --fixed name, nothing to extend: exit 2/3, nothing
  written.

Run by CTest with Debian's /usr/bin/python3 (numpy)."""
import json
import os

import numpy as np

from harness import Harness

H = Harness("extend")
run, check, path = H.run, H.check, H.path
DATA = H.data


def tsurf(name, pts, tris, kind="top"):
    with open(path(name + ".ts"), "w") as f:
        f.write(f"GOCAD TSurf 1\nHEADER {{\nname: {name}\n}}\nGEOLOGICAL_TYPE {kind}\nTFACE\n")
        for i, p in enumerate(pts):
            f.write("VRTX %d %.6f %.6f %.6f\n" % (i + 1, *p))
        for t in tris:
            f.write("TRGL %d %d %d\n" % tuple(np.asarray(t) + 1))
        f.write("END\n")
    return path(name + ".ts")


def grid(name, u0, u1, v0, v1, f, step=50.0, kind="top", vertical=False):
    us, vs = np.arange(u0, u1 + 1e-9, step), np.arange(v0, v1 + 1e-9, step)
    pts, tris = [], []
    for j, v in enumerate(vs):
        for i, u in enumerate(us):
            pts.append((f(u, v), u, v) if vertical else (u, v, f(u, v)))
    nu = len(us)
    for j in range(len(vs) - 1):
        for i in range(nu - 1):
            a, b, c, d = j * nu + i, j * nu + i + 1, (j + 1) * nu + i + 1, (j + 1) * nu + i
            tris += [(a, b, c), (a, c, d)]
    return tsurf(name, pts, tris, kind)


BOX = "0,0,-1400,1000,1000,-600"


def intersect(inputs, name, *extra, box=BOX, ext=".inp"):
    out, rep = path(name + ext), path(name + ".json")
    rc, _, err = run("gm-intersect", *inputs, "--box", box, "--spacing", "50", "-o", out,
                     "--report", rep, "-q", *extra)
    r = json.load(open(rep)) if rc == 0 else {}
    regions = [g for g in r.get("regions", []) if not g.get("universe")]
    return rc, err, r, regions


def read_obj(p):
    pts, faces, cur, patch = [], [], None, None
    for line in open(p):
        if line.startswith("v "):
            pts.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("# geomesh surface"):
            cur = dict(t.split("=", 1) for t in line.split()[3:] if "=" in t)["name"]
        elif line.startswith("# geomesh patch"):
            patch = "extension" if "name=extension" in line else "surface"
        elif line.startswith("f "):
            faces.append((cur, patch, [int(x) - 1 for x in line.split()[1:4]]))
    return np.array(pts), faces


def point_tri_dist(P, A, B, C):
    # distance from points P (n,3) to triangles (m,3) each: returns (n,) min over m, chunked
    best = np.full(len(P), np.inf)
    for s in range(0, len(A), 256):
        a, b, c = A[s:s+256], B[s:s+256], C[s:s+256]
        ab, ac = b - a, c - a
        p = P[:, None, :]
        ap = p - a
        d1 = (ab*ap).sum(-1); d2 = (ac*ap).sum(-1)
        bp = p - b; d3 = (ab*bp).sum(-1); d4 = (ac*bp).sum(-1)
        cp = p - c; d5 = (ab*cp).sum(-1); d6 = (ac*cp).sum(-1)
        va = d3*d6 - d5*d4; vb = d5*d2 - d1*d6; vc = d1*d4 - d3*d2
        # barycentric closest point (Ericson), simplified: clamp via projection then fallback to edges
        denom = va + vb + vc
        denom = np.where(denom == 0, 1e-300, denom)
        v = vb/denom; w = vc/denom
        inside = (va >= 0) & (vb >= 0) & (vc >= 0)
        q = a + ab*v[...,None] + ac*w[...,None]
        dist = np.where(inside, np.linalg.norm(p - q, axis=-1), np.inf)
        for e0, e1 in ((a, b), (b, c), (c, a)):
            e = e1 - e0; t = np.clip(((p - e0)*e).sum(-1) / np.maximum((e*e).sum(-1), 1e-300), 0, 1)
            dist = np.minimum(dist, np.linalg.norm(p - (e0 + e*t[...,None]), axis=-1))
        best = np.minimum(best, dist.min(axis=1))
    return best


def open_edge_samples(pts, tris):
    """The open edges of a triangle set, sampled at their ends and three points between."""
    import collections
    c = collections.Counter()
    for t in tris:
        for e in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0])):
            c[tuple(sorted(e))] += 1
    be = np.array([e for e, n in c.items() if n == 1])
    if len(be) == 0:
        return be, np.zeros((0, 3))
    return be, np.concatenate([pts[be[:, 0]] * (1 - f) + pts[be[:, 1]] * f for f in (0, .25, .5, .75, 1)])


def drogon():
    """Drogon's four horizons and F5 (SOURCE.md): after gm-extend --tolerance 50, no open edge
    of a horizon within 50 m of F5 (distances sampled densely along the edges, numpy)."""
    d = os.path.join(DATA, "equinor-drogon", "surfaces", "drogon")
    horizons = sorted(os.path.join(d, "1", f) for f in os.listdir(os.path.join(d, "1")) if f.endswith(".gri"))
    out = path("drogon.obj")
    rc, _, err = run("gm-extend", *horizons, os.path.join(d, "3", "F5.ts"), "--fixed", "F5", "--tolerance", "50",
                     "-o", out, "--report", path("drogon.json"))
    check("drogon: exit 0", rc == 0, err[-300:])
    if rc != 0:
        return
    pts, faces = read_obj(out)
    tri = lambda name: np.array([t for s, p, t in faces if s == name])
    F = tri("F5")
    A, B, C = pts[F[:, 0]], pts[F[:, 1]], pts[F[:, 2]]
    nearest = []
    for name in sorted({s for s, p, t in faces} - {"F5"}):
        be, S = open_edge_samples(pts, tri(name))
        dd = point_tri_dist(S, A, B, C).reshape(5, -1).min(axis=0) if len(be) else np.array([np.inf])
        nearest.append((name, float(dd.min()), int((dd <= 50).sum())))
    check("drogon: no open horizon edge within 50 m of F5", all(n == 0 for _, _, n in nearest), nearest)
    print("drogon: nearest open horizon edge to F5: " + ", ".join(f"{n} {m:.0f} m" for n, m, _ in nearest))


def closing():
    fault = grid("F", -100, 1100, -1500, -500, lambda u, v: 500.0, kind="fault", vertical=True)
    h1 = grid("h1", -100, 470, -100, 1100, lambda x, y: -1000 - 0.05 * x)  # 30 m short
    h2 = grid("h2", 540, 1100, -100, 1100, lambda x, y: -1100 - 0.05 * x)  # 40 m short
    rc, err, r0, regions0 = intersect([h1, h2, fault], "raw")
    check("closing: gm-intersect alone runs", rc == 0, err[-300:])
    check("closing: without gm-extend the gaps leak (2 regions, open edges)",
          len(regions0) == 2 and r0.get("open_edges", 0) > 0, (len(regions0), r0.get("open_edges")))
    out, rep = path("ext.obj"), path("ext.json")
    rc, _, err = run("gm-extend", h1, h2, fault, "--tolerance", "60", "-o", out, "--report", rep)
    check("closing: gm-extend exit 0", rc == 0, err[-300:])
    if rc != 0:
        return
    e = json.load(open(rep))
    check("closing: both horizons extended, the fault fixed",
          [s["name"] for s in e["surfaces"]] == ["h1", "h2"] and all(s["nodes_extended"] >= 21 for s in e["surfaces"]),
          [(s["name"], s["nodes_extended"]) for s in e["surfaces"]])
    rc, err, r1, regions1 = intersect([out], "closed")
    check("closing: after gm-extend, 4 regions, no open edge, no crossing",
          rc == 0 and len(regions1) == 4 and r1.get("open_edges", -1) == 0 and r1.get("self_intersecting_pairs", -1) == 0,
          (rc, err[-200:], len(regions1), r1.get("open_edges"), r1.get("self_intersecting_pairs")))
    # The strips follow the dip of the border strip they continue.
    pts, faces = read_obj(out)
    worst = 0.0
    for name in ("h1", "h2"):
        body = [t for s, p, t in faces if s == name and p == "surface"]
        strip = [t for s, p, t in faces if s == name and p == "extension"]
        nrm = lambda t: np.cross(pts[t[1]] - pts[t[0]], pts[t[2]] - pts[t[0]])
        ref = np.mean([nrm(t) / np.linalg.norm(nrm(t)) for t in body], axis=0)
        for t in strip:
            n = nrm(t) / np.linalg.norm(nrm(t))
            worst = max(worst, np.degrees(np.arccos(np.clip(n @ ref / np.linalg.norm(ref), -1, 1))))
    check("closing: every strip within 2 deg of its horizon's dip", worst <= 2.0, worst)
    print(f"closing: regions {len(regions0)} -> {len(regions1)}, open edges {r0.get('open_edges')} -> "
          f"{r1.get('open_edges')}, worst strip angle {worst:.3f} deg")


def too_far():
    fault = path("F.ts")
    h3 = grid("h3", -100, 400, -100, 1100, lambda x, y: -1000.0)  # 100 m short
    h2 = path("h2.ts")
    rc, _, err = run("gm-extend", h3, h2, fault, "--tolerance", "60", "-o", path("far.obj"), "--report", path("far.json"))
    check("too far: exit 0", rc == 0, err[-300:])
    if rc != 0:
        return
    e = json.load(open(path("far.json")))
    s3 = [s for s in e["surfaces"] if s["name"] == "h3"][0]
    check("too far: the gap longer than the tolerance is left open and reported",
          s3["nodes_extended"] == 0 and s3["left_open"] > 0 and any(o["surface"] == "h3" for o in e["left_open"]),
          (s3, e["left_open"][:2]))
    rc, err, r, regions = intersect([path("far.obj")], "far")
    check("too far: gm-intersect still finds the leak (3 regions)", rc == 0 and len(regions) == 3, (rc, len(regions)))


def box_face():
    h4 = grid("h4", -100, 970, -100, 1100, lambda x, y: -900.0)  # 30 m short of the box's xmax face
    rc, _, err = run("gm-extend", h4, "--tolerance", "60", "--box", "0,0,-1400,1000,1000,-600", "-o",
                     path("box.obj"), "--report", path("box.json"))
    check("box face: exit 0", rc == 0, err[-300:])
    if rc == 0:
        e = json.load(open(path("box.json")))
        check("box face: the horizon is extended to the box's face", e["surfaces"][0]["nodes_extended"] >= 21,
              e["surfaces"][0])
        rc, err, r, regions = intersect([path("box.obj")], "box")
        check("box face: 2 regions, no open edge", rc == 0 and len(regions) == 2 and r.get("open_edges", -1) == 0,
              (rc, len(regions), r.get("open_edges")))


def trimming():
    """gm-intersect --trim: a horizon overshooting the fault by 40 m leaves a flap with open
    edges, which --trim 60 removes; gm-extend --overshoot then --trim closes gaps through a
    crossing instead of a touch."""
    fault = path("F.ts")
    o1 = grid("o1", -100, 500, -100, 1100, lambda x, y: -1000 - 0.05 * x)  # ends on the fault
    o2 = grid("o2", 460, 1100, -100, 1100, lambda x, y: -1100 - 0.05 * x)  # 40 m past it
    rc, err, r0, reg0 = intersect([o1, o2, fault], "over0")
    rc1, err1, r1, reg1 = intersect([o1, o2, fault], "over1", "--trim", "60")
    check("trim: the overshoot leaves open edges without --trim", rc == 0 and r0.get("open_edges", 0) > 0,
          (rc, err[-200:], r0.get("open_edges")))
    check("trim: --trim 60 removes the flap: 4 regions, no open edge, no crossing",
          rc1 == 0 and len(reg1) == 4 and r1.get("open_edges", -1) == 0 and r1.get("self_intersecting_pairs", -1) == 0
          and r1.get("trimmed", {}).get("patches") == 1, (rc1, err1[-200:], len(reg1), r1.get("open_edges"), r1.get("trimmed")))
    rc2, err2, r2, reg2 = intersect([o1, o2, fault], "over2", "--trim", "20")
    check("trim: a flap farther than the trim distance stays (--trim 20)",
          rc2 == 0 and r2.get("trimmed", {}).get("patches") == 0 and r2.get("open_edges", 0) > 0, (rc2, r2.get("trimmed")))
    out = path("ext_over.obj")
    rc, _, err = run("gm-extend", path("h1.ts"), path("h2.ts"), fault, "--tolerance", "60", "--overshoot", "0.5", "-o", out)
    check("extend --overshoot: exit 0", rc == 0, err[-200:])
    rc, err, r, reg = intersect([out], "ext_over", "--trim", "60")
    check("extend --overshoot, then --trim: 4 regions, no open edge, the overshoots trimmed",
          rc == 0 and len(reg) == 4 and r.get("open_edges", -1) == 0 and r.get("trimmed", {}).get("patches", 0) >= 1,
          (rc, err[-200:], len(reg), r.get("open_edges"), r.get("trimmed")))


def masked_grid(name, u0, u1, v0, v1, f, keep, step=25.0, kind="top", vertical=False):
    """A grid surface keeping only the triangles whose centroid passes keep(u, v)."""
    us, vs = np.arange(u0, u1 + 1e-9, step), np.arange(v0, v1 + 1e-9, step)
    pts, tris = [], []
    for v in vs:
        for u in us:
            pts.append((f(u, v), u, v) if vertical else (u, v, f(u, v)))
    nu = len(us)
    for j in range(len(vs) - 1):
        for i in range(nu - 1):
            a, b, c, d = j * nu + i, j * nu + i + 1, (j + 1) * nu + i + 1, (j + 1) * nu + i
            for t in ((a, b, c), (a, c, d)):
                cu = np.mean([us[k % nu] for k in t])
                cv = np.mean([vs[k // nu] for k in t])
                if keep(cu, cv):
                    tris.append(t)
    used = sorted({k for t in tris for k in t})
    index = {k: n for n, k in enumerate(used)}
    return tsurf(name, [pts[k] for k in used], [[index[k] for k in t] for t in tris], kind)


def extend_and_intersect(name, inputs, *extend_args, trim="60", box=BOX, ext=".inp"):
    """gm-intersect alone, then gm-extend and gm-intersect --trim: (regions, report) of each."""
    rc, err, r0, reg0 = intersect(inputs, name + "_raw", box=box)
    check(f"{name}: gm-intersect alone runs", rc == 0, err[-300:])
    out, rep = path(name + "_ext.obj"), path(name + "_ext.json")
    rc, _, err = run("gm-extend", *inputs, *extend_args, "-o", out, "--report", rep)
    check(f"{name}: gm-extend exit 0", rc == 0, err[-300:])
    if rc != 0:
        return reg0, r0, [], {}, {}
    rc, err, r1, reg1 = intersect([out], name + "_closed", "--trim", trim, box=box, ext=ext)
    check(f"{name}: gm-intersect after gm-extend runs", rc == 0, err[-300:])
    return reg0, r0, reg1, r1, json.load(open(rep))


def jagged():
    """Borders cut from 25 m grids that wiggle across the fault: in places 40 m past it, in
    others up to 40 m short (staircases, sharp teeth)."""
    fault = grid("Fj", -100, 1100, -1500, -500, lambda u, v: 500.0, kind="fault", vertical=True)
    edge = lambda y: 40.0 * np.sin(2 * np.pi * y / 300.0)  # noqa: E731
    # (Grids offset so that no node lies exactly on the fault.)
    h1 = masked_grid("j1", -96.3, 600, -100, 1100, lambda x, y: -1000 - 0.05 * x, lambda x, y: x < 500 + edge(y))
    h2 = masked_grid("j2", 403.7, 1100, -100, 1100, lambda x, y: -1100 - 0.05 * x, lambda x, y: x > 500 + edge(y + 75))
    reg0, r0, reg1, r1, e = extend_and_intersect("jagged", [h1, h2, fault], "--tolerance", "60", "--overshoot", "0.5")
    check("jagged: without gm-extend the gaps leak (fewer than 4 regions, open edges)",
          len(reg0) < 4 and r0.get("open_edges", 0) > 0, (len(reg0), r0.get("open_edges")))
    check("jagged: after gm-extend and --trim, 4 regions, no open edge, no crossing",
          len(reg1) == 4 and r1.get("open_edges", -1) == 0 and r1.get("self_intersecting_pairs", -1) == 0,
          (len(reg1), r1.get("open_edges"), r1.get("self_intersecting_pairs")))
    check("jagged: the flaps past the fault trimmed", r1.get("trimmed", {}).get("patches", 0) > 0, r1.get("trimmed"))
    made = {k: sum(s.get(k, 0) for s in e.get("surfaces", [])) for k in ("notches_filled", "crossings_closed")}
    check("jagged: the steps' notches filled and the edges across the fault fanned (report)",
          made["notches_filled"] > 0 and made["crossings_closed"] > 0, made)
    print(f"jagged: regions {len(reg0)} -> {len(reg1)}, open edges {r0.get('open_edges')} -> {r1.get('open_edges')}, "
          f"trimmed {r1.get('trimmed', {}).get('patches')} flaps, {made}")


CAKE_BOX = "0,0,-1600,1000,1000,-600"


def cake(step, short, period, tol, over=40.0):
    """The faulted layer cake of the issue: three horizons in each block of a vertical fault
    (x = 500, 80 m throw), cut from coarse grids along borders that wiggle between `over` m past
    the fault and `short` m short of it (period `period` m along it, a different phase per
    horizon); gm-extend (with the box) and gm-intersect --trim. Returns the reports and the
    closed model as OBJ."""
    fault = grid("Fk", -100, 1100, -1700, -500, lambda u, v: 500.0, kind="fault", vertical=True)
    mid, amp = 0.5 * (over - short), 0.5 * (over + short)
    edge = lambda y, ph: mid + amp * np.sin(2 * np.pi * y / period + ph)  # noqa: E731
    tag = f"{int(step)}_{int(short)}_{int(period)}_{int(tol)}"
    hs = []
    # (Grids and elevations offset so that no node lies on the fault or a face of the box.)
    for k, z in enumerate((-803.3, -1003.3, -1203.3)):
        hs.append(masked_grid(f"L{k}_{tag}", -96.3, 700, -100.7, 1100, lambda x, y, z=z: z - 0.05 * x,
                              lambda x, y, k=k: x < 500 + edge(y, k), step=step))
        hs.append(masked_grid(f"R{k}_{tag}", 303.7, 1100, -100.7, 1100, lambda x, y, z=z: z - 80 - 0.05 * x,
                              lambda x, y, k=k: x > 500 - edge(y + 0.25 * period, k + 1), step=step))
    return extend_and_intersect(f"cake {tag}", hs + [fault], "--tolerance", str(tol), "--overshoot", "0.5",
                                "--box", CAKE_BOX, trim=str(tol), box=CAKE_BOX, ext=".obj")


def jagged_cake():
    """The issue's case and a sweep around it (grid 25-75 m, borders up to 30-140 m short and 40 m
    past, wiggling every 250-700 m, tolerance 130-160 m): 8 regions where gm-intersect alone finds
    fewer, no open edge, no exact crossing. With the tolerance (120 m) below the widest gaps,
    those stay open, and every open horizon edge left has an end out of reach (farther than
    the tolerance from the fault)."""
    for step, short, period, tol in ((50, 115, 400, 150), (25, 115, 400, 150), (75, 115, 400, 150),
                                     (25, 30, 400, 150), (50, 115, 250, 150), (50, 115, 700, 150),
                                     (50, 140, 400, 160), (37, 90, 330, 130)):
        reg0, r0, reg1, r1, e = cake(float(step), float(short), float(period), float(tol))
        tag = f"cake {step} m grid, {short} m short, period {period} m, tolerance {tol} m"
        check(f"{tag}: gm-intersect alone leaks", len(reg0) < 8 and r0.get("open_edges", 0) > 0,
              (len(reg0), r0.get("open_edges")))
        check(f"{tag}: after gm-extend, 8 regions, no open edge, no crossing",
              len(reg1) == 8 and r1.get("open_edges", -1) == 0 and r1.get("self_intersecting_pairs", -1) == 0,
              (len(reg1), r1.get("open_edges"), r1.get("self_intersecting_pairs"), r1.get("warnings")))
        print(f"{tag}: regions {len(reg0)} -> {len(reg1)}, open edges {r0.get('open_edges')} -> {r1.get('open_edges')}")
    tol = 120.0
    reg0, r0, reg1, r1, e = cake(50.0, 115.0, 400.0, tol)
    check("cake, tolerance 120 m: gaps wider than it left open and reported (gm-extend, gm-intersect)",
          r1.get("open_edges", 0) > 0 and any("within 120" in o.get("why", "") for o in e.get("left_open", [])),
          (r1.get("open_edges"), e.get("left_open", [])[:2]))
    pts, faces = read_obj(path("cake 50_115_400_120_closed.obj"))
    import collections
    c = collections.Counter()
    horizon = set()
    for name, _, t in faces:
        for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0])):
            c[tuple(sorted((a, b)))] += 1
            if name[0] in "LR":
                horizon.add(tuple(sorted((a, b))))
    x0, y0, z0, x1, y1, z1 = (float(v) for v in CAKE_BOX.split(","))
    inside = lambda p: x0 < p[0] < x1 and y0 < p[1] < y1  # noqa: E731
    left = [(a, b) for (a, b), n in c.items()
            if n == 1 and (a, b) in horizon and (inside(pts[a]) or inside(pts[b]))]
    # The open edges in connected runs (each a gap left open): every run reaches a node farther
    # than the tolerance from the fault (x = 500), the part of the gap out of reach.
    up = {}
    find = lambda v: v if up.setdefault(v, v) == v else find(up[v])  # noqa: E731
    for a, b in left:
        up[find(a)] = find(b)
    far = collections.defaultdict(float)
    for a, b in left:
        for v in (a, b):
            far[find(v)] = max(far[find(v)], abs(pts[v][0] - 500.0))
    check("cake, tolerance 120 m: every gap left open reaches farther than 120 m from the fault",
          far and min(far.values()) > tol, (len(left), sorted(far.values())))
    print(f"cake, tolerance 120 m: {len(left)} open horizon edges in {len(far)} gaps, each reaching "
          f"{min(far.values()) if far else 0:.1f} m or more from the fault")


def curved():
    """A fault curved in plan (x = 500 + 80 sin(pi y / 1000)), horizons 30 and 40 m short of it."""
    fx = lambda y: 500.0 + 80.0 * np.sin(np.pi * y / 1000.0)  # noqa: E731
    fault = grid("Fc", -100, 1100, -1500, -500, lambda u, v: fx(u), kind="fault", vertical=True)
    h1 = masked_grid("c1", -100, 700, -100, 1100, lambda x, y: -1000 - 0.05 * x, lambda x, y: x < fx(y) - 30)
    h2 = masked_grid("c2", 300, 1100, -100, 1100, lambda x, y: -1100 - 0.05 * x, lambda x, y: x > fx(y) + 40)
    reg0, r0, reg1, r1, e = extend_and_intersect("curved", [h1, h2, fault], "--tolerance", "70", "--overshoot", "0.5")
    check("curved: without gm-extend the gaps leak", len(reg0) < 4 and r0.get("open_edges", 0) > 0,
          (len(reg0), r0.get("open_edges")))
    check("curved: after gm-extend, 4 regions, no open edge, no crossing",
          len(reg1) == 4 and r1.get("open_edges", -1) == 0 and r1.get("self_intersecting_pairs", -1) == 0,
          (len(reg1), r1.get("open_edges"), r1.get("self_intersecting_pairs")))
    print(f"curved: regions {len(reg0)} -> {len(reg1)}, open edges {r0.get('open_edges')} -> {r1.get('open_edges')}")


def two_faults():
    """Two vertical faults meeting in a T (F1: x = 500 across the box; F2: y = 500 from F1 east),
    one horizon per fault block, each 30 m short of both faults: the gap at the corner where the
    faults meet is closed too (a point on both faults)."""
    f1 = grid("F1", -100, 1100, -1500, -500, lambda u, v: 500.0, kind="fault", vertical=True)
    f2 = tsurf("F2", [(500.0, 500.0, -1500.0), (1100.0, 500.0, -1500.0), (1100.0, 500.0, -500.0), (500.0, 500.0, -500.0)],
               [(0, 1, 2), (0, 2, 3)], kind="fault")
    ha = masked_grid("ta", -100, 600, -100, 1100, lambda x, y: -1000 - 0.02 * y, lambda x, y: x < 470)
    hb = masked_grid("tb", 400, 1100, -100, 600, lambda x, y: -1050 - 0.02 * y, lambda x, y: x > 530 and y < 470)
    hc = masked_grid("tc", 400, 1100, 400, 1100, lambda x, y: -1100 - 0.02 * y, lambda x, y: x > 530 and y > 530)
    reg0, r0, reg1, r1, e = extend_and_intersect("two faults", [ha, hb, hc, f1, f2], "--tolerance", "60")
    check("two faults: without gm-extend the gaps leak", len(reg0) < 6 and r0.get("open_edges", 0) > 0,
          (len(reg0), r0.get("open_edges")))
    check("two faults: after gm-extend, 6 regions (3 blocks, 2 layers each), no open edge, no crossing",
          len(reg1) == 6 and r1.get("open_edges", -1) == 0 and r1.get("self_intersecting_pairs", -1) == 0,
          (len(reg1), r1.get("open_edges"), r1.get("self_intersecting_pairs")))
    corners = {s["name"]: s["corner_points"] for s in e.get("surfaces", [])}
    check("two faults: the blocks east of F1 reach where the faults meet (corner points)",
          corners.get("tb", 0) > 0 and corners.get("tc", 0) > 0, corners)
    print(f"two faults: regions {len(reg0)} -> {len(reg1)}, open edges {r0.get('open_edges')} -> "
          f"{r1.get('open_edges')}, corner points {corners}")


def bad_input():
    h1, fault = path("h1.ts"), path("F.ts")
    for name, argv, code in (("tolerance 0", ["--tolerance", "0"], 2),
                             ("negative tolerance", ["--tolerance", "-5"], 2),
                             ("unknown fixed surface", ["--tolerance", "10", "--fixed", "nope"], 3)):
        out = path("bad.obj")
        rc, _, err = run("gm-extend", h1, fault, *argv, "-o", out)
        check(f"bad input ({name}): exit {code}, nothing written", rc == code and not os.path.exists(out), (rc, err[-200:]))
    rc, _, err = run("gm-extend", fault, "--tolerance", "10", "-o", path("bad.obj"))
    check("bad input (only a fault: nothing to extend): exit 3", rc == 3 and "nothing to extend" in err, (rc, err[-200:]))


closing()
too_far()
trimming()
if os.path.isdir(os.path.join(DATA, "equinor-drogon")):
    drogon()
else:
    H.skip("drogon", os.path.join(DATA, "equinor-drogon"))
box_face()
jagged()
jagged_cake()
curved()
two_faults()
bad_input()
H.finish()
