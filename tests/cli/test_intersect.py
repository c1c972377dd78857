#!/usr/bin/env python3
"""gm-intersect tests (issue: gm-intersect): the RING models A2 and A4 taken apart into separate,
re-triangulated surfaces (tests/cli/make_apart.py) and put back together with their bounding box;
the result is checked from the written .inp independently of gm-intersect's report (no open
edge inside the domain except A4's fault tip, no node outside the box, region count of the
model's REGION list, every region closed), and by gm-quality (no self-intersection); a horizon whose
trace on a face of the box runs through the face's nodes (no crossing after snapping). Then bad
input: a self-intersecting surface, inconsistent orientation, an empty intersection with the
domain, a polygon that is not simple, a malformed box: a clear message naming the surface or file,
a non-zero exit code, no output file.

Run by CTest with Debian's /usr/bin/python3 (numpy)."""
import argparse
import collections
import json
import os
import shutil
import subprocess
import sys
import tempfile

ap = argparse.ArgumentParser()
ap.add_argument("--bin", required=True)
ap.add_argument("--source", required=True)
ap.add_argument("--keep", action="store_true")
args = ap.parse_args()
BIN = args.bin
DATA = os.environ.get("GEOMESH_SHARED_DATA", os.path.join(args.source, "..", "shared", "data"))
RING = os.path.join(DATA, "ringmesh-models")
tmp = tempfile.mkdtemp(prefix="geomesh_intersect_")
passed = failed = skipped = 0


def run(tool, *argv, timeout=900):
    p = subprocess.run([os.path.join(BIN, tool), *argv], capture_output=True, timeout=timeout)
    return p.returncode, p.stdout.decode(errors="replace"), p.stderr.decode(errors="replace")


def check(name, cond, detail=""):
    global passed, failed
    if cond:
        passed += 1
    else:
        failed += 1
        print(f"FAIL {name}: {detail}")


def path(name):
    return os.path.join(tmp, name)


def read_inp_surface(p):
    """Nodes and S3 triangles (by surface ELSET) of a geomesh surface .inp."""
    nodes, tris, mode, surf = {}, collections.defaultdict(list), None, None
    for line in open(p):
        line = line.strip()
        if not line or line.startswith("**"):
            continue
        if line.startswith("*"):
            kw = line.upper()
            if kw.startswith("*NODE"):
                mode = "node"
            elif kw.startswith("*ELEMENT"):
                mode = "elem"
                surf = [t.split("=")[1] for t in line.split(",") if "ELSET=" in t.upper()][0]
            else:
                mode = None
            continue
        v = [t.strip() for t in line.split(",")]
        if mode == "node":
            nodes[int(v[0])] = tuple(float(x) for x in v[1:4])
        elif mode == "elem":
            tris[surf].append(tuple(int(x) for x in v[1:4]))
    return nodes, tris


def edge_fans(tris):
    """Faces around each edge of the model (by node ids), and the surfaces holding it."""
    fan = collections.Counter()
    owner = collections.defaultdict(set)
    for s, ts in tris.items():
        for t in ts:
            for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0])):
                e = (min(a, b), max(a, b))
                fan[e] += 1
                owner[e].add(s)
    return fan, owner


def open_edges(fan, owner):
    """Edges with one face in the whole model, and the surfaces holding them."""
    edges = [e for e, n in fan.items() if n == 1]
    return edges, set().union(*[owner[e] for e in edges]) if edges else set()


def open_edges_of(inp):
    return open_edges(*edge_fans(read_inp_surface(inp)[1]))


def reassemble(model, expected_open_surfaces):
    name = os.path.basename(model).split(".")[0]
    out = path(name + "_apart")
    rc = subprocess.run(["/usr/bin/python3", os.path.join(args.source, "tests", "cli", "make_apart.py"),
                         model, out, "--gm-convert", os.path.join(BIN, "gm-convert")],
                        capture_output=True).returncode
    check(f"{name} taken apart", rc == 0)
    if rc != 0:
        return
    expected = json.load(open(os.path.join(out, "expected.json")))
    box = open(os.path.join(out, "box.txt")).read().strip()
    inputs = sorted(os.path.join(out, f) for f in os.listdir(out) if f.endswith(".obj"))
    res = path(name + "_together.inp")
    rep = path(name + "_together.json")
    rc, _, err = run("gm-intersect", *inputs, "--box", box, "--spacing", "400", "-o", res,
                     "--report", rep)
    check(f"{name} gm-intersect exit 0", rc == 0, err[-800:])
    if rc != 0:
        return
    r = json.load(open(rep))
    check(f"{name} regions as in the REGION list", len(r["regions"]) == expected["regions"],
          f'{len(r["regions"])} != {expected["regions"]}')
    check(f"{name} reported: no self-intersection", r["self_intersecting_pairs"] == 0,
          r["self_intersecting_pairs"])
    check(f"{name} curves found", r["curves"] > 0)
    # Independent checks on the file.
    nodes, tris = read_inp_surface(res)
    lo = [float(x) for x in box.split(",")[:3]]
    hi = [float(x) for x in box.split(",")[3:]]
    outside = [p for p in nodes.values() if any(p[k] < lo[k] or p[k] > hi[k] for k in range(3))]
    check(f"{name} no node outside the box", not outside, outside[:3])
    fan, owner = edge_fans(tris)
    open_list, open_surfaces = open_edges(fan, owner)
    check(f"{name} open edges only at the fault tips {expected_open_surfaces}",
          open_surfaces <= set(expected_open_surfaces), sorted(open_surfaces))
    if not expected_open_surfaces:
        check(f"{name} no open edge", not open_list, len(open_list))
    check(f"{name} curves shared by three or more faces",
          sum(1 for n in fan.values() if n > 2) > 100)
    rc, qout, err = run("gm-quality", res)
    check(f"{name} gm-quality reads it", rc == 0, err[-300:])
    if rc == 0:
        q = json.loads(qout)
        check(f"{name} gm-quality: no self-intersection", q["self_intersecting_pairs"] == 0,
              q["self_intersecting_pairs"])
        check(f"{name} gm-quality: regions read back", q["regions"] == expected["regions"],
              q["regions"])
    # Deterministic.
    res2 = path(name + "_together2.inp")
    rc, _, _ = run("gm-intersect", *inputs, "--box", box, "--spacing", "400", "-o", res2, "-q")
    check(f"{name} deterministic", rc == 0 and open(res).read() == open(res2).read())
    print(f"{name}: {len(r['regions'])} regions, {r['curves']} curves, {len(open_list)} open edges, "
          f"{r['output_triangles']} triangles, {r['seconds_total']:.1f} s")


def write(name, text):
    with open(path(name), "w") as f:
        f.write(text)
    return path(name)


def expect_refused(label, argv, words, code=3):
    out = path(label + ".inp")
    rc, _, err = run("gm-intersect", *argv, "-o", out)
    check(f"{label}: exit {code}", rc == code, f"rc={rc} {err[-300:]}")
    for w in words:
        check(f"{label}: message names '{w}'", w in err, err[-300:])
    check(f"{label}: no output", not os.path.exists(out))
    check(f"{label}: no temp file", not [f for f in os.listdir(tmp) if f.startswith(label + ".inp")])


def bad_input():
    sheet = "v 0 0 0.5\nv 1 0 0.5\nv 1 1 0.5\nv 0 1 0.5\nf 1 2 3\nf 1 3 4\n"
    good = write("good.obj", "# geomesh surface id=0 kind=horizon name=good\ng good\n" + sheet)
    # Two triangles of one surface crossing each other.
    crossing = write("crossing.obj", "# geomesh surface id=0 kind=horizon name=crossing\ng crossing\n"
                     "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0.2 0.2 -1\nv 0.3 0.2 1\nv 0.2 0.3 1\n"
                     "f 1 2 3\nf 4 5 6\n")
    expect_refused("selfint", [crossing, "--box", "-1,-1,-1,2,2,2"], ["'crossing' intersects itself"])
    flipped = write("flipped.obj", "# geomesh surface id=0 kind=horizon name=flipped\ng flipped\n"
                    "v 0 0 0.5\nv 1 0 0.5\nv 1 1 0.5\nv 0 1 0.5\nf 1 2 3\nf 1 4 3\n")
    expect_refused("orientation", [flipped, "--box", "0,0,0,1,1,1"], ["inconsistent orientation", "flipped"])
    expect_refused("empty", [good, "--box", "5,5,5,6,6,6"], ["no input surface reaches into the domain"])
    bowtie = write("bowtie.pol", "0 0\n1 1\n1 0\n0 1\n")
    expect_refused("bowtie", [good, "--polygon", bowtie, "--top", "1", "--bottom", "0"],
                   ["not simple", "bowtie.pol"], code=2)
    expect_refused("badbox", [good, "--box", "0,0,0,1,1"], ["six numbers"], code=2)
    expect_refused("flatbox", [good, "--box", "0,0,1,1,1,1"], ["below maximum Z"], code=2)
    expect_refused("nopoly", [good, "--polygon", path("missing.pol"), "--top", "1", "--bottom", "0"],
                   ["missing.pol"], code=2)
    expect_refused("badorder", [good, "--box", "0,0,0,1,1,1", "--order", "nosuch"], ["nosuch"])
    expect_refused("badsnap", [good, "--box", "0,0,0,1,1,1", "--snap-tolerance", "-1"], ["snap_tolerance"],
                   code=2)
    # A good run for contrast: two regions in the unit box.
    out = path("good_out.inp")
    rc, _, err = run("gm-intersect", good, "--box", "0,0,0,1,1,1", "--spacing", "0.25", "-o", out,
                     "--report", path("good.json"))
    check("good: exit 0", rc == 0, err[-300:])
    if rc == 0:
        r = json.load(open(path("good.json")))
        check("good: universe + 2 regions", len(r["regions"]) == 3, len(r["regions"]))
        check("good: regions named after the horizon",
              sorted(x["name"] for x in r["regions"]) == ["above_good", "below_good", "universe"],
              [x["name"] for x in r["regions"]])


def cfm():
    """The 77 crossing SCEC CFM faults bounded by a box that cuts most of them."""
    native = os.path.join(DATA, "scec-cfm7-wtra", "native")
    files = sorted(os.path.join(native, f) for f in os.listdir(native) if f.endswith(".ts"))
    rep = path("cfm.json")
    rc, _, err = run("gm-intersect", *files, "--box", "166000,3744000,-20000,456500,3850000,0",
                     "--spacing", "2000", "--repair-self-intersections", "-o", path("cfm.inp"),
                     "--report", rep)
    check("cfm: exit 0", rc == 0, err[-500:])
    if rc != 0:
        return
    r = json.load(open(rep))
    check("cfm: all 77 faults kept", sum(1 for s in r["surfaces"] if s["kind"] != "boundary") == 77,
          [s["kind"] for s in r["surfaces"]][:5])
    check("cfm: no self-intersection", r["self_intersecting_pairs"] == 0, r["self_intersecting_pairs"])
    check("cfm: curves found", r["curves"] > 500, r["curves"])
    check("cfm: parts outside the box removed", r["removed_outside_triangles"] > 0)
    rc, qout, _ = run("gm-quality", path("cfm.inp"))
    check("cfm: gm-quality finds no self-intersection",
          rc == 0 and json.loads(qout)["self_intersecting_pairs"] == 0)
    print(f"cfm: {r['curves']} curves, {r['non_manifold_edges']} non-manifold edges, "
          f"{r['output_triangles']} triangles, {r['seconds_total']:.1f} s")


def drogon():
    """Drogon's four horizon grids and fault F5 in the field outline, extruded vertically."""
    d = os.path.join(DATA, "equinor-drogon")
    grids = sorted(os.path.join(d, "surfaces", "drogon", "1", f)
                   for f in os.listdir(os.path.join(d, "surfaces", "drogon", "1")) if f.endswith(".gri"))
    rep = path("drogon.json")
    rc, _, err = run("gm-intersect", *grids, os.path.join(d, "surfaces", "drogon", "3", "F5.ts"),
                     "--polygon", os.path.join(d, "polygons", "drogon", "1", "outline.pol"),
                     "--top", "1500", "--bottom", "2100", "--spacing", "200", "-o", path("drogon.inp"),
                     "--report", rep)
    check("drogon: exit 0", rc == 0, err[-500:])
    if rc != 0:
        return
    r = json.load(open(rep))
    names = [x["name"] for x in r["regions"]]
    # Depth positive down: the layers from the top of the box to its bottom.
    for layer in ["above_01_topvolantis", "between_01_topvolantis_and_02_toptherys",
                  "between_02_toptherys_and_03_topvolon", "between_03_topvolon_and_04_basevolantis",
                  "below_04_basevolantis"]:
        check(f"drogon: layer region {layer}", layer in names, names[:8])
    check("drogon: no self-intersection", r["self_intersecting_pairs"] == 0, r["self_intersecting_pairs"])
    # Nothing outside the extruded outline (nodes on the walls count as inside).
    import numpy as np
    poly = []
    for line in open(os.path.join(d, "polygons", "drogon", "1", "outline.pol")):
        v = [float(t) for t in line.split()]
        if len(v) >= 2 and not (v[0] == 999 and v[1] == 999):
            poly.append(v[:2])
    if poly[0] == poly[-1]:
        poly.pop()
    P = np.array(poly)
    nodes, _ = read_inp_surface(path("drogon.inp"))
    X = np.array(list(nodes.values()))
    inside = np.zeros(len(X), bool)
    near = np.zeros(len(X), bool)
    for a, b in zip(P, np.roll(P, -1, axis=0)):
        crosses = (a[1] > X[:, 1]) != (b[1] > X[:, 1])
        xint = (b[0] - a[0]) * (X[:, 1] - a[1]) / np.where(b[1] != a[1], b[1] - a[1], 1) + a[0]
        inside ^= crosses & (X[:, 0] < xint)
        ab = b - a
        t = np.clip(((X[:, :2] - a) @ ab) / (ab @ ab), 0, 1)
        near |= np.linalg.norm(X[:, :2] - (a + t[:, None] * ab), axis=1) < 1e-3
    z_ok = (X[:, 2] >= 1500 - 1e-6) & (X[:, 2] <= 2100 + 1e-6)
    bad = ~((inside | near) & z_ok)
    check("drogon: no node outside the extruded outline", not bad.any(), X[bad][:3])
    _, open_surfaces = open_edges_of(path("drogon.inp"))
    check("drogon: open edges only at the tips of F5", open_surfaces <= {"F5"}, sorted(open_surfaces))
    print(f"drogon: {len(names)} regions (the five layers and pinch-out lenses where horizons touch), "
          f"{r['open_edges']} open edges (F5's tips), {r['seconds_total']:.1f} s")
    drogon_remesh(path("drogon.inp"))


def tetgen_finds_no_crossing(inp):
    """TetGen's own exact self-intersection check (-d) on the surface of a .inp, written as OFF:
    a client independent of geomesh. -T1e-15: merge only points that are the same."""
    nodes, tris = read_inp_surface(inp)
    ids = sorted(nodes)
    index = {n: i for i, n in enumerate(ids)}
    off = inp[:-4] + ".off"
    with open(off, "w") as f:
        f.write(f"OFF\n{len(ids)} {sum(len(t) for t in tris.values())} 0\n")
        for n in ids:
            f.write("%r %r %r\n" % tuple(nodes[n]))
        for surface in tris.values():
            for a, b, c in surface:
                f.write(f"3 {index[a]} {index[b]} {index[c]}\n")
    p = subprocess.run(["tetgen", "-dT1e-15", off], capture_output=True, timeout=600, cwd=tmp)
    out = p.stdout.decode(errors="replace")
    return "No faces are intersecting" in out, out[-300:]


def horizon_inversions(inp, upper, lower, step=25.0):
    """Where horizon `lower` lies above `upper` (z positive down: a smaller z): sampled on a
    vertical grid `step` apart, each horizon's z by its triangles (numpy), independent of
    geomesh. Returns (samples where both are, inverted samples, largest inversion m)."""
    import numpy as np
    nodes, tris = read_inp_surface(inp)
    ids = sorted(nodes)
    index = {n: i for i, n in enumerate(ids)}
    P = np.array([nodes[n] for n in ids])
    lo, hi = P[:, :2].min(0), P[:, :2].max(0)
    X, Y = np.meshgrid(np.arange(lo[0] + 0.37, hi[0], step), np.arange(lo[1] + 0.41, hi[1], step))
    X, Y = X.ravel(), Y.ravel()

    def depth(name):
        Z = np.full(X.shape, np.nan)
        T = np.array([[index[a] for a in t] for t in tris[name]])
        A, B, C = P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]
        for a, b, c in zip(A, B, C):
            sel = np.nonzero((X >= min(a[0], b[0], c[0])) & (X <= max(a[0], b[0], c[0])) &
                             (Y >= min(a[1], b[1], c[1])) & (Y <= max(a[1], b[1], c[1])))[0]
            if not len(sel):
                continue
            d = (b[1] - c[1]) * (a[0] - c[0]) + (c[0] - b[0]) * (a[1] - c[1])
            if d == 0:
                continue
            x, y = X[sel], Y[sel]
            l1 = ((b[1] - c[1]) * (x - c[0]) + (c[0] - b[0]) * (y - c[1])) / d
            l2 = ((c[1] - a[1]) * (x - c[0]) + (a[0] - c[0]) * (y - c[1])) / d
            inside = (l1 >= 0) & (l2 >= 0) & (1 - l1 - l2 >= 0)
            Z[sel[inside]] = (l1 * a[2] + l2 * b[2] + (1 - l1 - l2) * c[2])[inside]
        return Z

    zu, zl = depth(upper), depth(lower)
    both = ~np.isnan(zu) & ~np.isnan(zl)
    inverted = both & (zl < zu - 1e-6)
    return int(both.sum()), int(inverted.sum()), float((zu - zl)[inverted].max()) if inverted.any() else 0.0


def drogon_remesh(model):
    """Issue: gm-remesh made Drogon's horizons cross where they pinch out and run a few metres
    apart. gm-intersect's conforming model remeshed at 200, 100 and 50 m must have no crossing,
    counted exactly on each written file (gm-quality) and by TetGen's own check, and gm-tet must
    fill the 100 m model."""
    for h in ("200", "100", "50"):
        out, rep = path(f"drogon_{h}.inp"), path(f"drogon_{h}.json")
        # The diagnosis at 200 m: every operation's faces checked against all faces near them.
        diag = ["--check-every-operation"] if h == "200" else []
        rc, _, err = run("gm-remesh", model, "--spacing", h, "-o", out, "--report", rep, "--strict", *diag)
        # --strict: no warning but the one that says where the last pass left places beyond the
        # deviation tolerance (exit 5, the result written).
        r = json.load(open(rep)) if os.path.exists(rep) else {}
        warnings = r.get("remesh", {}).get("warnings", [])
        others = [w for w in warnings if "deviation tolerance" not in w]
        left = r.get("remesh", {}).get("deviation", {}).get("left", 0)
        check(f"drogon {h} m: gm-remesh exit 0, or 5 for the deviation warning alone (--strict)",
              (rc == 0 and not warnings) or (rc == 5 and not others and left > 0 and len(warnings) == 1),
              (rc, warnings, err[-500:]))
        if rc not in (0, 5) or others:
            continue
        rc, qout, err = run("gm-quality", out, "--spacing", h)
        q = json.loads(qout) if rc == 0 else {}
        pairs = q.get("self_intersecting_pairs", -1)
        check(f"drogon {h} m: no crossing (exact, gm-quality on the file)", pairs == 0, pairs)
        ok, detail = tetgen_finds_no_crossing(out)
        check(f"drogon {h} m: no crossing (TetGen -d)", ok, detail)
        # Where two horizons touch and part again (the Therys layer pinching out), the thin
        # lens between them must not turn inside out: with the remeshed faces crossing nowhere,
        # a lens whose faces turned past each other at its rim puts the lower horizon above the
        # upper one (gm-remesh did, on 02 and 03 at 100 m, up to 0.96 m; the regions' sides
        # then disagreed and gm-tet labelled the tets by a guess).
        horizons = ["01_topvolantis", "02_toptherys", "03_topvolon", "04_basevolantis"]
        for upper, lower in zip(horizons, horizons[1:]):
            both, inverted, worst = horizon_inversions(out, upper, lower)
            check(f"drogon {h} m: {lower} nowhere above {upper} (numpy, {both} verticals)",
                  both > 1000 and inverted == 0, f"{inverted} verticals, up to {worst:.3f} m")
        rm = r["remesh"]
        check(f"drogon {h} m: every wedge around a shared curve faces one region (report)",
              rm.get("new_side_conflicts", -1) == 0, rm.get("new_side_conflict_examples"))
        check(f"drogon {h} m: the report agrees with itself",
              rm["self_intersecting_pairs"] == 0 and r["quality"]["self_intersecting_pairs"] == 0 and
              r["quality"]["overall"]["self_intersecting_pairs"] == 0, rm["self_intersecting_pairs"])
        if diag:
            check(f"drogon {h} m: no operator made a crossing at any step",
                  not rm["crossings_after_operation"], rm["first_crossings"][:3])
            by_op = rm["refused_by_intersection_by_operator"]
            check(f"drogon {h} m: each operator's check had crossings to refuse",
                  all(by_op.get(op, 0) > 0 for op in ("collapse", "flip", "move")), by_op)
        print(f"drogon {h} m: {rm['output_triangles']} triangles, 0 crossings, refused by the "
              f"intersection checks: {rm['refused_by_intersection_by_operator']}, "
              f"{q['overall']['edge_length']['share_in_band']:.3f} of edges in band, "
              f"{rm['timings']['total']:.1f} s")
    # gm-tet fills the 100 m model: every layer gets tets, and the tets fill the domain.
    rep = path("drogon_tet.json")
    rc, _, err = run("gm-tet", path("drogon_100.inp"), "-o", path("drogon_tet.inp"), "--report", rep)
    check("drogon 100 m: gm-tet exit 0", rc == 0, err[-800:])
    if rc == 0:
        t = json.load(open(rep))["tet"]
        regions = {x["name"]: x for x in t["quality"]["regions"]}
        for layer in ["above_01_topvolantis", "between_01_topvolantis_and_02_toptherys",
                      "between_02_toptherys_and_03_topvolon",
                      "between_03_topvolon_and_04_basevolantis", "below_04_basevolantis"]:
            check(f"drogon tets: layer {layer} filled", regions.get(layer, {}).get("tets", 0) > 0, layer)
        # The regions' sides agree with the geometry: no volume claimed by two regions, and
        # TetGen meshed the regions one by one (their meshes did not overlap).
        mixed = [w for w in t["warnings"] if "bounded by the sides of several regions" in w or
                 "could not mesh the regions one by one" in w]
        check("drogon tets: every volume is one region's", not mixed, mixed[:2])
        # The walls keep triangles below 1 deg where the thin layers meet them: only the regions
        # beside those go unrefined; the layer below the last horizon has none and is refined.
        below = regions.get("below_04_basevolantis", {})
        check("drogon tets: the region with no triangle below 1 deg is refined (< 1% below 30 deg)",
              below.get("tets", 0) > 0 and below.get("below_30_deg", 1) < 0.01 * below.get("tets", 0),
              (below.get("tets"), below.get("below_30_deg")))
        tets = sum(x["volume"] for x in t["quality"]["regions"])
        enclosed = sum(x.get("surface_volume", 0.0) for x in t["quality"]["regions"])
        check("drogon tets: the tets fill the domain", abs(tets - enclosed) <= 1e-6 * enclosed, (tets, enclosed))
        print(f"drogon 100 m: {t['tets']} tets in {len(regions)} regions, "
              f"volume {tets:.6g} m3 (surfaces enclose {enclosed:.6g})")
    # The last line of defence: with the operators' checks off, the crossings they make are
    # counted on the result and the result is refused, the report saying where.
    out, rep = path("drogon_unchecked.inp"), path("drogon_unchecked.json")
    rc, _, err = run("gm-remesh", model, "--spacing", "200", "--no-check-intersections",
                     "-o", out, "--report", rep)
    r = json.load(open(rep)) if os.path.exists(rep) else {}
    check("drogon unchecked: exit 4, nothing written, the crossing named",
          rc == 4 and not os.path.exists(out) and "intersects surface" in err, f"rc={rc} {err[-300:]}")
    check("drogon unchecked: the report counts the new crossings",
          r.get("remesh", {}).get("new_crossing_pairs", 0) > 0 and "error" in r, r.get("remesh", {}).get("warnings"))


def trace_on_face_nodes():
    """A dipping grid horizon (z = -800 - 0.05 x) whose trace on the box's face x = 0 runs at
    z = -800, through the face's own nodes (a row of its 50 m grid). Snapping those nodes onto
    the horizon moved them off the face's plane by a rounding error, and the curves on the
    face, rounded back to doubles, crossed it (10 pairs). The face's nodes stay; the horizon
    takes them."""
    step, xs, ys = 25.0, [-21.3 + 25.0 * i for i in range(3)], [899.3 + 25.0 * j for j in range(9)]
    lines = ["GOCAD TSurf 1", "HEADER {", "name: flat", "}", "TFACE"]
    for j, y in enumerate(ys):
        for i, x in enumerate(xs):
            lines.append("VRTX %d %.6f %.6f %.6f" % (j * len(xs) + i + 1, x, y, -800 - 0.05 * x))
    for j in range(len(ys) - 1):
        for i in range(len(xs) - 1):
            a, b = j * len(xs) + i + 1, j * len(xs) + i + 2
            c, d = b + len(xs), a + len(xs)
            lines += ["TRGL %d %d %d" % (a, b, c), "TRGL %d %d %d" % (a, c, d)]
    src = write("flat.ts", "\n".join(lines + ["END"]) + "\n")
    out, rep = path("flat.inp"), path("flat.json")
    rc, _, err = run("gm-intersect", src, "--box", "0,0,-1600,1000,1000,-600", "--spacing", "50",
                     "-o", out, "--report", rep, "-q")
    check("trace on the face's nodes: exit 0", rc == 0, err[-300:])
    if rc != 0:
        return
    r = json.load(open(rep))
    rc, q, err = run("gm-quality", out)
    pairs = json.loads(q).get("self_intersecting_pairs", -1) if rc == 0 else -1
    check("trace on the face's nodes: no crossing (gm-intersect's check and gm-quality's)",
          r.get("self_intersecting_pairs", -1) == 0 and pairs == 0,
          (r.get("self_intersecting_pairs"), pairs, r.get("warnings")))
    print(f"trace on the face's nodes: {r.get('snapped_vertices')} snapped, {pairs} crossing pairs")


bad_input()
trace_on_face_nodes()
if os.path.isdir(RING):
    reassemble(os.path.join(RING, "modelA2.ml"), [])
    reassemble(os.path.join(RING, "modelA4.ml"), ["F1fault"])
else:
    skipped += 1
    print(f"SKIP RING reassembly: {RING} is absent")

for name, fn, folder in [("cfm", cfm, "scec-cfm7-wtra"), ("drogon", drogon, "equinor-drogon")]:
    if os.path.isdir(os.path.join(DATA, folder)):
        fn()
    else:
        skipped += 1
        print(f"SKIP {name}: {os.path.join(DATA, folder)} is absent")

print(f"test_intersect: {passed} passed, {failed} failed, {skipped} skipped")
if not args.keep:
    shutil.rmtree(tmp, ignore_errors=True)
sys.exit(1 if failed else 0)
