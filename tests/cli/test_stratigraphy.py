#!/usr/bin/env python3
"""gm-intersect's stratigraphic rules and sliver regions (issue 15), on generated layer cakes in a
1 km box (elevation, z up) and on Drogon. Checked through gm-intersect's report (regions, their
names and volumes, the pieces cut) and on the written model (where every horizon's nodes lie
against the surface that cut it), with the volumes against an independent integral.

- erosion: a dipping erosional surface E (youngest) truncates three older flat horizons: without
  rules 9 regions, with `E:erode` the 5 layers, named upper first, and no node of an older horizon
  above E;
- onlap: a flat young horizon across an older mound: with `Y:onlap` 3 regions and no node of Y
  inside the mound; without rules the mound's top is a 4th region (a lens);
- pinch-out: two horizons touching over half the box with crossings of +-0.5 m: without rules and
  without sliver merging many lenses; by default (conformable, order from elevation) the 3 layers,
  the lenses merged and reported;
- region volumes in the report equal the analytic ones (erosion case) to 1e-6;
- Drogon (shared/data/equinor-drogon): with F5 given as a fault (`--kind fault:F5`) exactly the five
  layers named in order, 0 self-intersections, each layer's volume against numpy's integral of the
  grids' thickness over the outline, thickness statistics per layer printed;
- CFM: a fault whose file says no kind and whose name has no "fault" in it is read as a fault with
  `--kind`, and inserted first;
- bad input: an unknown rule, a name twice, a stratigraphy name that is no horizon: exit 2/3.

Run by CTest with Debian's /usr/bin/python3 (numpy)."""
import json
import os

import numpy as np

from harness import Harness

H = Harness("stratigraphy")
run, check, path = H.run, H.check, H.path
DATA = H.data
BOX = "0,0,-1000,1000,1000,0"


def tsurf(name, pts, tris, kind="top"):
    with open(path(name + ".ts"), "w") as f:
        f.write(f"GOCAD TSurf 1\nHEADER {{\nname: {name}\n}}\n")
        if kind:
            f.write(f"GEOLOGICAL_TYPE {kind}\n")
        f.write("TFACE\n")
        for i, p in enumerate(pts):
            f.write("VRTX %d %.9f %.9f %.9f\n" % (i + 1, *p))
        for t in tris:
            f.write("TRGL %d %d %d\n" % tuple(np.asarray(t) + 1))
        f.write("END\n")
    return path(name + ".ts")


def grid(name, f, step=25.0, lo=-50.0, hi=1050.0):
    """A horizon z = f(x, y) over a square a little larger than the box."""
    us = np.arange(lo, hi + 1e-9, step)
    pts = [(u, v, f(u, v)) for v in us for u in us]
    n, tris = len(us), []
    for j in range(n - 1):
        for i in range(n - 1):
            a, b, c, d = j * n + i, j * n + i + 1, (j + 1) * n + i + 1, (j + 1) * n + i
            tris += [(a, b, c), (a, c, d)]
    return tsurf(name, pts, tris)


def intersect(inputs, name, *extra, box=BOX):
    out, rep = path(name + ".obj"), path(name + ".json")
    rc, _, err = run("gm-intersect", *inputs, "--box", box, "--spacing", "50", "-o", out, "--report", rep, "-q",
                     *extra)
    r = json.load(open(rep)) if rc == 0 else {}
    return rc, r, err, out


def layers(r):
    return [x for x in r.get("regions", []) if not x["universe"]]


def obj_nodes(fn):
    """Nodes of each surface of a geomesh OBJ: name -> array of points."""
    pts, cur, by = [], None, {}
    for line in open(fn):
        if line.startswith("v "):
            pts.append([float(t) for t in line.split()[1:4]])
        elif line.startswith("# geomesh surface"):
            cur = dict(kv.split("=", 1) for kv in line.split()[3:])["name"]
            by.setdefault(cur, set())
        elif line.startswith("f ") and cur is not None:
            by[cur].update(int(t.split("/")[0]) - 1 for t in line.split()[1:4])
    P = np.array(pts)
    return {n: P[sorted(ix)] for n, ix in by.items()}


def erosion():
    e = lambda x, y: -250.0 - 0.5 * x  # noqa: E731
    files = [grid("E", e), grid("H1", lambda x, y: -300.0), grid("H2", lambda x, y: -500.0),
             grid("H3", lambda x, y: -700.0)]
    rc, r0, err, _ = intersect(files, "erosion_none", "--stratigraphy", "none", "--min-region-volume-rel", "0",
                               "--min-piece-thickness-rel", "0")
    check("erosion, no rules: exit 0", rc == 0, err[-300:])
    check("erosion, no rules: more regions than layers", len(layers(r0)) > 5, len(layers(r0)))
    rc, r, err, out = intersect(files, "erosion", "--stratigraphy", "E:erode,H1,H2,H3")
    check("erosion: exit 0", rc == 0, err[-300:])
    names = [x["name"] for x in layers(r)]
    want = ["above_E", "between_E_and_H1", "between_H1_and_H2", "between_H2_and_H3", "below_H3"]
    check("erosion: the 5 layers, named upper first", sorted(names) == sorted(want), names)
    check("erosion: no self-intersection", r.get("self_intersecting_pairs") == 0, r.get("self_intersecting_pairs"))
    check("erosion: no open edge", r.get("open_edges") == 0, r.get("open_edges"))
    cut = {(c["surface"], c["by"]) for c in r["stratigraphy"]["cuts"]}
    check("erosion: E cut H1, H2 and H3", cut == {("H1", "E"), ("H2", "E"), ("H3", "E")}, cut)
    nodes = obj_nodes(out)
    worst = max(float(np.max(nodes[h][:, 2] - e(nodes[h][:, 0], 0))) for h in ("H1", "H2", "H3"))
    check("erosion: no node of an older horizon above E", worst <= 1e-6, worst)
    # Analytic volumes (1 km x 1 km, z from -1000 to 0): E runs from -250 at x = 0 to -750.
    vol = {x["name"]: x["volume"] for x in layers(r)}
    expect = {"above_E": 1000.0 * (250.0 * 1000.0 + 0.25 * 1000.0 ** 2)}
    # between E and H1: x in [0, 100], thickness -250 - x/2 - (-300) = 50 - x/2
    expect["between_E_and_H1"] = 1000.0 * (50.0 * 100.0 - 0.25 * 100.0 ** 2)
    # between H1 and H2 below E: x < 100: 200 thick; 100..500: -250 - x/2 + 500
    # between H2 and H3: x < 500: 200; 500..900: -250 - x/2 + 700
    expect["between_H1_and_H2"] = 1000.0 * (200.0 * 100.0 + (250.0 * 400.0 - 0.25 * (500.0 ** 2 - 100.0 ** 2)))
    expect["between_H2_and_H3"] = 1000.0 * (200.0 * 500.0 + (450.0 * 400.0 - 0.25 * (900.0 ** 2 - 500.0 ** 2)))
    expect["below_H3"] = 1e9 - sum(expect.values())
    err_rel = max(abs(vol.get(k, 0.0) - v) / v for k, v in expect.items())
    check("erosion: region volumes equal the analytic ones (1e-6)", err_rel < 1e-6,
          {k: (vol.get(k), v) for k, v in expect.items()})
    print(f"erosion: {len(layers(r0))} regions without rules, 5 with E:erode; volumes to {err_rel:.1e}")
    # The same order as a config list of objects; the E-H1 wedge (2.5e6 m3, about 12 m thick on
    # average) merged by --min-region-thickness 20 and by --min-region-volume 5e6, not by 5.
    cfg = path("strat.json")
    json.dump({"stratigraphy": [{"name": "E", "rule": "erode"}, "H1", {"name": "H2"}, "H3"]}, open(cfg, "w"))
    rc, rc_, err, _ = intersect(files, "erosion_cfg", "--config", cfg)
    check("erosion, config list: the same 5 layers", rc == 0 and sorted(x["name"] for x in layers(rc_)) == sorted(want),
          (rc, err[-200:]))
    for what, extra, n in (("--min-region-thickness 20", ["--min-region-thickness", "20"], 4),
                           ("--min-region-volume 5e6", ["--min-region-volume", "5e6"], 4),
                           ("--min-region-volume 5", ["--min-region-volume", "5"], 5)):
        rc, rm, err, _ = intersect(files, "erosion_merge", "--stratigraphy", "E:erode,H1,H2,H3", *extra)
        merged = [m["region"] for m in rm.get("merged_regions", [])]
        check(f"erosion, {what}: {n} regions", rc == 0 and len(layers(rm)) == n, (rc, len(layers(rm)), err[-200:]))
        check(f"erosion, {what}: the merge reported by name", merged == (["between_E_and_H1"] if n == 4 else []), merged)


def onlap():
    mound = lambda x, y: -600.0 + 350.0 * np.exp(-((x - 500.0) ** 2 + (y - 500.0) ** 2) / 200.0 ** 2)  # noqa: E731
    files = [grid("Y", lambda x, y: -450.0), grid("O", mound)]
    rc, r0, err, _ = intersect(files, "onlap_none", "--stratigraphy", "none", "--min-region-volume-rel", "0",
                               "--min-piece-thickness-rel", "0")
    check("onlap, no rules: exit 0", rc == 0, err[-300:])
    check("onlap, no rules: 4 regions (a lens inside the mound)", len(layers(r0)) == 4, len(layers(r0)))
    rc, r, err, out = intersect(files, "onlap", "--stratigraphy", "Y:onlap,O")
    check("onlap: exit 0", rc == 0, err[-300:])
    names = sorted(x["name"] for x in layers(r))
    check("onlap: 3 regions", names == sorted(["above_Y", "between_Y_and_O", "below_O"]), names)
    check("onlap: no self-intersection, no open edge",
          r.get("self_intersecting_pairs") == 0 and r.get("open_edges") == 0, (r.get("self_intersecting_pairs"), r.get("open_edges")))
    y = obj_nodes(out)["Y"]
    # (The mound is a 25 m grid: its triangles lie within 1.5 m of the formula.)
    inside = y[:, 2] < mound(y[:, 0], y[:, 1]) - 2.0
    check("onlap: no node of Y inside the mound", not inside.any(), y[inside][:3])
    print(f"onlap: {len(layers(r0))} regions without rules, {len(layers(r))} with Y:onlap")
    # The order from the files' STRATIGRAPHIC_POSITION (the last number: the age), against
    # elevation (the mound's top is higher than Y, its mean lower: the same order here), and
    # from the file order.
    for name, age in (("Y", 10), ("O", 20)):
        src = open(path(name + ".ts")).read().replace("TFACE\n", f"STRATIGRAPHIC_POSITION {name}_top {age}\nTFACE\n", 1)
        open(path(name + "_pos.ts"), "w").write(src)
    rc, r, err, _ = intersect([path("O_pos.ts"), path("Y_pos.ts")], "onlap_pos")
    check("onlap, STRATIGRAPHIC_POSITION: exit 0", rc == 0, err[-300:])
    if rc == 0:
        st = r["stratigraphy"]
        check("onlap, STRATIGRAPHIC_POSITION: the order from it",
              st["source"] == "STRATIGRAPHIC_POSITION" and [u["name"] for u in st["order"]] == ["Y", "O"], st)
        check("onlap, STRATIGRAPHIC_POSITION: 3 regions", len(layers(r)) == 3, [x["name"] for x in layers(r)])
    rc, r, err, _ = intersect([path("O.ts"), path("Y.ts")], "onlap_files", "--stratigraphy", "files")
    check("onlap, files: the order of the files", rc == 0 and [u["name"] for u in r["stratigraphy"]["order"]] ==
          ["O", "Y"], r.get("stratigraphy"))


def pinch_out():
    def lower(x, y):
        wiggle = 0.5 * np.sin(2 * np.pi * x / 200.0) * np.sin(2 * np.pi * y / 200.0)
        return np.where(x < 500.0, -400.0 + wiggle, -400.0 - 0.4 * (x - 500.0))
    files = [grid("T", lambda x, y: -400.0), grid("B", lower)]
    rc, r0, err, _ = intersect(files, "pinch_none", "--stratigraphy", "none", "--min-region-volume-rel", "0",
                               "--min-piece-thickness-rel", "0")
    check("pinch-out, no rules: exit 0", rc == 0, err[-300:])
    check("pinch-out, no rules: lenses", len(layers(r0)) > 5, len(layers(r0)))
    rc, r, err, out = intersect(files, "pinch")
    check("pinch-out: exit 0", rc == 0, err[-300:])
    names = sorted(x["name"] for x in layers(r))
    check("pinch-out: the 3 layers by default", names == sorted(["above_T", "between_T_and_B", "below_B"]), names)
    check("pinch-out: order from elevation", r["stratigraphy"]["source"] == "elevation" and
          [u["name"] for u in r["stratigraphy"]["order"]] == ["T", "B"], r["stratigraphy"])
    check("pinch-out: the lenses merged, reported, each under 1 m thick (mean)", len(r["merged_regions"]) > 0 and
          all(m["mean_thickness"] < 1.0 for m in r["merged_regions"]), r["merged_regions"][:3])
    check("pinch-out: no self-intersection", r.get("self_intersecting_pairs") == 0, r.get("self_intersecting_pairs"))
    thin = [x for x in layers(r) if x["name"] == "between_T_and_B"]
    # The wedge x in [500, 1000], thickness 0.4 (x - 500): 0.2 * 500^2 * 1000 m^3.
    if thin:
        check("pinch-out: the wedge's volume (1e-3)", abs(thin[0]["volume"] - 5e7) / 5e7 < 1e-3, thin[0]["volume"])
    print(f"pinch-out: {len(layers(r0))} regions without rules, {len(names)} by default, "
          f"{len(r['merged_regions'])} lenses merged")


def drogon():
    d = os.path.join(DATA, "equinor-drogon")
    gdir = os.path.join(d, "surfaces", "drogon", "1")
    grids = sorted(os.path.join(gdir, f) for f in os.listdir(gdir) if f.endswith(".gri"))
    pol = os.path.join(d, "polygons", "drogon", "1", "outline.pol")
    rep, out = path("drogon.json"), path("drogon.obj")
    rc, _, err = run("gm-intersect", *grids, os.path.join(d, "surfaces", "drogon", "3", "F5.ts"), "--kind", "fault:F5",
                     "--polygon", pol, "--top", "1500", "--bottom", "2100", "--spacing", "200", "-o", out,
                     "--report", rep, "-q")
    check("drogon: exit 0", rc == 0, err[-500:])
    if rc != 0:
        return
    r = json.load(open(rep))
    names = [x["name"] for x in layers(r)]
    want = ["above_01_topvolantis", "between_01_topvolantis_and_02_toptherys",
            "between_02_toptherys_and_03_topvolon", "between_03_topvolon_and_04_basevolantis",
            "below_04_basevolantis"]
    check("drogon: exactly the five layers, named in order", sorted(names) == sorted(want), names)
    check("drogon: no self-intersection", r["self_intersecting_pairs"] == 0, r["self_intersecting_pairs"])
    check("drogon: F5 is a fault, inserted first", r["insertion_order"][0] == "F5" and
          any(s["name"] == "F5" and s["kind"] == "fault" for s in r["surfaces"]), r["insertion_order"])
    check("drogon: order from elevation, F5 not in it",
          [u["name"] for u in r["stratigraphy"]["order"]] == [os.path.basename(g)[:-4] for g in grids],
          r["stratigraphy"]["order"])
    # Independent: the grids' thickness integrated over the outline (numpy), against the layer
    # volumes of the report (the region's patch sides).
    import struct
    def read_gri(fn):
        b = open(fn, "rb").read()
        recs, o = [], 0
        while o < len(b):
            n = struct.unpack(">i", b[o:o + 4])[0]
            recs.append(b[o + 4:o + 4 + n])
            o += n + 8
        h1 = struct.unpack(">ii4f", recs[0][:24])
        ny, xori, xmax, yori, ymax = h1[1], *h1[2:]
        xinc, yinc = struct.unpack(">2f", recs[0][24:32])
        nx, rot, xr, yr = struct.unpack(">if2f", recs[1])
        vals = np.frombuffer(b"".join(recs[3:]), dtype=">f4").astype(float)
        return nx, ny, xori, yori, xinc, yinc, rot, vals.reshape(ny, nx)
    gs = [read_gri(g) for g in grids]
    nx, ny, xori, yori, xinc, yinc, rot, _ = gs[0]
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    c, s = np.cos(np.radians(rot)), np.sin(np.radians(rot))
    X = xori + i * xinc * c - j * yinc * s
    Y = yori + i * xinc * s + j * yinc * c
    P = []
    for line in open(pol):
        v = [float(t) for t in line.split()]
        if len(v) >= 2 and not (v[0] == 999 and v[1] == 999):
            P.append(v[:2])
    P = np.array(P)
    inside = np.zeros(X.shape, bool)
    for a, b in zip(P, np.roll(P, -1, axis=0)):
        cr = (a[1] > Y) != (b[1] > Y)
        xint = (b[0] - a[0]) * (Y - a[1]) / np.where(b[1] != a[1], b[1] - a[1], 1) + a[0]
        inside ^= cr & (X < xint)
    Z = [np.clip(g[7], 1500.0, 2100.0) for g in gs]
    for k in range(1, 4):  # depth down: each horizon no shallower than the one above it
        Z[k] = np.maximum(Z[k], Z[k - 1])
    cell = xinc * yinc
    vol = {x["name"]: x["volume"] for x in layers(r)}
    worst = 0.0
    for k, name in enumerate(want[1:4]):
        t = (Z[k + 1] - Z[k])[inside]
        v = float(t.sum() * cell)
        e = abs(vol[name] - v) / v
        worst = max(worst, e)
        print(f"drogon: {name}: volume {vol[name]:.4g} m3 (grids {v:.4g}, {100 * e:.2f} %), thickness "
              f"min {t.min():.1f} median {np.median(t):.1f} p95 {np.percentile(t, 95):.1f} max {t.max():.1f} m, "
              f"mean from the report {[x['mean_thickness'] for x in layers(r) if x['name'] == name][0]:.1f} m")
    check("drogon: layer volumes within 2 % of the grids' integral", worst < 0.02, worst)
    print(f"drogon: {len(names)} layers, {len(r['stratigraphy']['cuts'])} pieces cut, "
          f"{len(r['merged_regions'])} lenses merged, {r['seconds_total']:.1f} s")


def cfm_kind():
    d = os.path.join(DATA, "scec-cfm7-wtra", "1000m")
    f = os.path.join(d, "WTRA-SBCF-WEST-Hondo_detachment-CFM5_1000m.ts")
    name = "WTRA-SBCF-WEST-Hondo_detachment-CFM5_1000m"
    rep = path("cfm.json")
    rc, _, err = run("gm-intersect", f, "--kind", "fault:" + name, "-o", path("cfm.obj"), "--report", rep, "-q")
    check("cfm --kind: exit 0", rc == 0, err[-300:])
    if rc == 0:
        r = json.load(open(rep))
        kinds = {s["name"]: s["kind"] for s in r["surfaces"]}
        check("cfm --kind: read as a fault", kinds.get(name) == "fault", kinds)
        check("cfm without a domain: a warning says nothing is closed and what to add",
              any("no domain" in w and "--box" in w for w in r["warnings"]), r["warnings"])
    rc, _, err = run("gm-intersect", f, "-o", path("cfm2.obj"), "--report", path("cfm2.json"), "-q")
    if rc == 0:
        kinds = {s["name"]: s["kind"] for s in json.load(open(path("cfm2.json")))["surfaces"]}
        check("cfm without --kind: unknown (no type, no 'fault' in the name)", kinds.get(name) == "unknown", kinds)
    g = os.path.join(d, "WTRA-NCVS-VNTB-Ventura_fault-CFM6_1000m.ts")
    rc, _, err = run("gm-intersect", g, "-o", path("cfm3.obj"), "--report", path("cfm3.json"), "-q")
    if rc == 0:
        kinds = {s["name"]: s["kind"] for s in json.load(open(path("cfm3.json")))["surfaces"]}
        check("cfm: 'fault' in the name makes a fault", list(kinds.values()) == ["fault"], kinds)


def bad_input():
    files = [grid("T2", lambda x, y: -300.0), grid("B2", lambda x, y: -600.0)]
    for what, extra, codes in [("an unknown rule", ["--stratigraphy", "T2:slump,B2"], (2, 3)),
                               ("a name twice", ["--stratigraphy", "T2,T2"], (2, 3)),
                               ("a name that is no surface", ["--stratigraphy", "T2,Nope"], (2, 3)),
                               ("an unknown kind", ["--kind", "volcano:T2"], (2, 3)),
                               ("a kind for no surface", ["--kind", "fault:Nope"], (2, 3)),
                               ("a negative min-region-volume", ["--min-region-volume", "-1"], (2,))]:
        out = path("bad.obj")
        if os.path.exists(out):
            os.remove(out)
        rc, _, err = run("gm-intersect", *files, "--box", BOX, "-o", out, "-q", *extra)
        check(f"bad input, {what}: exit {codes}", rc in codes, (rc, err[-200:]))
        check(f"bad input, {what}: a message", len(err.strip()) > 0, err)
        check(f"bad input, {what}: nothing written", not os.path.exists(out), out)


erosion()
onlap()
pinch_out()
if os.path.isdir(os.path.join(DATA, "equinor-drogon")):
    drogon()
else:
    H.skip("drogon", os.path.join(DATA, "equinor-drogon"))
if os.path.isdir(os.path.join(DATA, "scec-cfm7-wtra")):
    cfm_kind()
else:
    H.skip("cfm --kind", os.path.join(DATA, "scec-cfm7-wtra"))
bad_input()
H.finish()
