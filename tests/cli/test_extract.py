#!/usr/bin/env python3
"""gm-extract tests (issue 13): the SCEC GFM region-ID voxet with --labels, checked
independently of gm-extract's report (each label's cells counted by numpy from the raw
big-endian file; no crossing and no open edge by gm-quality on the written file; gm-tet fills
it, each region's tet volume equal to its cells x cell volume and the total to the cube's), a
small raw cube piped through gm-extract | gm-tet, and bad input (a sidecar that disagrees with
its file, truncated data, an unknown dtype, ranges that do not increase, nothing selected, a
size no memory can hold): a clear message naming the file, exit 3 (2 for bad options), nothing
written.

Run by CTest with Debian's /usr/bin/python3 (numpy)."""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

ap = argparse.ArgumentParser()
ap.add_argument("--bin", required=True)
ap.add_argument("--source", required=True)
ap.add_argument("--keep", action="store_true")
args = ap.parse_args()
BIN = args.bin
DATA = os.environ.get("GEOMESH_SHARED_DATA", os.path.join(args.source, "..", "shared", "data"))
tmp = tempfile.mkdtemp(prefix="geomesh_extract_")
passed = failed = skipped = 0
# Every cleanup rule off (the cells as classified).
RAW = ["--min-cells", "0", "--no-remove-warts", "--separate", "none"]


def run(tool, *argv, stdin=None, timeout=900):
    p = subprocess.run([os.path.join(BIN, tool), *argv], capture_output=True, timeout=timeout,
                       input=stdin)
    return p.returncode, p.stdout, p.stderr.decode(errors="replace")


def check(name, cond, detail=""):
    global passed, failed
    if cond:
        passed += 1
    else:
        failed += 1
        print(f"FAIL {name}: {detail}")


def path(name):
    return os.path.join(tmp, name)


def sidecar(stem, dims, dtype="float32", values=None, extra=None, size=None):
    """A raw cube and its sidecar; `size` truncates or pads the data file."""
    data = values if values is not None else np.zeros(dims[::-1], dtype=dtype)
    raw = np.ascontiguousarray(data).tobytes()
    if size is not None:
        raw = (raw + bytes(size))[:size]
    with open(path(stem + ".raw"), "wb") as f:
        f.write(raw)
    meta = {"dims": dims, "origin": [0, 0, 0], "spacing": [100, 100, 10], "dtype": dtype,
            "properties": {"vp": stem + ".raw"}}
    meta.update(extra or {})
    with open(path(stem + ".json"), "w") as f:
        json.dump(meta, f)
    return path(stem + ".json")


def tet_volumes(report):
    t = json.load(open(report))["tet"]
    return {r["name"]: r for r in t["quality"]["regions"]}


def gfm():
    d = os.path.join(DATA, "scec-gfm")
    vo = os.path.join(d, "model", "GFM", "GFM_box_10x10x1km_forPhil.vo")
    names = os.path.join(d, "web", "php", "gfm", "gfm_region.json")
    out, rep = path("gfm.inp"), path("gfm.json")
    # Every cleanup rule off: each label's cells as they are in the file.
    rc, _, err = run("gm-extract", vo, "--labels", "--property", "regionID", "--names", names,
                     *RAW, "-o", out, "--report", rep)
    check("gfm: exit 0", rc == 0, err[-500:])
    if rc != 0:
        return
    r = json.load(open(rep))
    # Independent count: the raw file as numpy reads it (big-endian float32, u fastest).
    ids = np.fromfile(os.path.join(d, "model", "GFM", "GFM_box_10x10x1km_forPhil_regionID@@"), dtype=">f4")
    labels, counts = np.unique(ids, return_counts=True)
    by_label = {int(g["label"]): g for g in r["regions"]}
    check("gfm: 41 regions, one per label", len(r["regions"]) == 41 and sorted(by_label) == sorted(int(x) for x in labels),
          len(r["regions"]))
    check("gfm: each label's cells as numpy counts them",
          all(by_label[int(l)]["cells"] == int(c) for l, c in zip(labels, counts)),
          [(int(l), int(c), by_label.get(int(l), {}).get("cells")) for l, c in zip(labels, counts)][:5])
    src = json.load(open(names))["GFM_tb"]["regions"]
    check("gfm: names from gfm_region.json",
          by_label[1]["name"] == "Asthenosphere" and by_label[41]["name"] == "Above Ground" and
          by_label[2]["name"] == [x["name"] for x in src if x["domain_id"] == 2][0], by_label[1]["name"])
    check("gfm: names unique", len({g["name"] for g in r["regions"]}) == 41)
    rc, _, err = run("gm-extract", vo, "--labels", "--property", "regionID", "--names", names,
                     *RAW, "-o", path("gfm_again.inp"), "-q")
    check("gfm: deterministic (byte-identical output)",
          rc == 0 and open(out, "rb").read() == open(path("gfm_again.inp"), "rb").read(), err[-300:])
    rc, q, err = run("gm-quality", out)
    q = json.loads(q) if rc == 0 else {}
    check("gfm: no crossing (exact, on the file)", q.get("self_intersecting_pairs", -1) == 0, q.get("self_intersecting_pairs"))
    check("gfm: no open edge", q.get("overall", {}).get("edges", {}).get("open", -1) == 0, q.get("overall", {}).get("edges"))
    check("gfm: the regions and the universe in the file", q.get("regions") == 42, q.get("regions"))
    gfm_min_cells(vo, ids)
    # gm-tet fills it as it is: each region's tets hold its cells.
    trep = path("gfm_tet.json")
    # The constrained Delaunay tets alone (no quality refinement): what is checked here is that
    # the stair case bounds every region exactly.
    rc, _, err = run("gm-tet", out, "-o", path("gfm_tet.inp"), "--report", trep, "--no-sizing",
                     "--no-optimise", "--radius-edge", "0")
    check("gfm: gm-tet exit 0", rc == 0, err[-800:])
    if rc == 0:
        vols = tet_volumes(trep)
        cell = 10000.0 * 10000.0 * 1000.0
        worst = max(abs(vols[g["name"]]["volume"] - g["cells"] * cell) / (g["cells"] * cell) for g in r["regions"])
        check("gfm: each region's tet volume = its cells x cell volume (1e-9)", worst <= 1e-9, worst)
        total = sum(v["volume"] for v in vols.values())
        check("gfm: the tets fill the cube", abs(total - ids.size * cell) <= 1e-9 * ids.size * cell, total)
        print(f"gfm: {len(r['regions'])} regions, {r['triangles']} triangles, {r['split_nodes']} split nodes, "
              f"extraction {sum(r['timings'].values()):.2f} s; "
              f"tets: worst region volume error {worst:.2e}")


def pieces(cls):
    """Face-connected pieces of equal values (labels by min-propagation, numpy only): an
    independent count for the min-cells rule."""
    lab = np.arange(cls.size, dtype=np.int64).reshape(cls.shape)
    while True:
        old = lab.copy()
        for ax in range(3):
            for sh in (1, -1):
                nb, nc = np.roll(lab, sh, axis=ax), np.roll(cls, sh, axis=ax)
                same = nc == cls
                edge = [slice(None)] * 3
                edge[ax] = 0 if sh == 1 else -1
                same[tuple(edge)] = False  # no wrap-around
                lab = np.where(same & (nb < lab), nb, lab)
        if np.array_equal(lab, old):
            return lab


def gfm_min_cells(vo, ids):
    """--min-cells 36 removes the GFM's slivers (2-35 cells): the pieces numpy finds."""
    rep = path("gfm36.json")
    rc, _, err = run("gm-extract", vo, "--labels", "--property", "regionID", "--min-cells", "36",
                     "--no-remove-warts", "--separate", "none", "-o", path("gfm36.inp"), "--report", rep)
    check("gfm --min-cells 36: exit 0", rc == 0, err[-500:])
    if rc != 0:
        return
    r = json.load(open(rep))
    cube = ids.reshape(105, 86, 96)
    roots, counts = np.unique(pieces(cube), return_counts=True)
    small = counts < 36
    kept = set(cube.reshape(-1)[roots[~small]].tolist())
    mc = r["cleanup"]["min_cells"]
    check("gfm --min-cells 36: the small pieces numpy finds",
          mc["applied"] == int(small.sum()) and mc["cells"] == int(counts[small].sum()),
          (mc["applied"], mc["cells"], int(small.sum()), int(counts[small].sum())))
    check("gfm --min-cells 36: one region per label with a piece kept", len(r["regions"]) == len(kept),
          (len(r["regions"]), len(kept)))
    check("gfm --min-cells 36: every cell stays in some region",
          sum(g["cells"] for g in r["regions"]) == ids.size and r["outside_cells"] == 0)
    rc, q, err = run("gm-quality", path("gfm36.inp"))
    q = json.loads(q) if rc == 0 else {}
    check("gfm --min-cells 36: no crossing, no open edge",
          q.get("self_intersecting_pairs", -1) == 0 and q.get("overall", {}).get("edges", {}).get("open", -1) == 0)
    print(f"gfm --min-cells 36: {mc['applied']} pieces ({mc['cells']} cells) given away, {len(r['regions'])} regions")


def pipe():
    """A dipping two-layer cube with a lens, classified by ranges, piped into gm-tet."""
    nx, ny, nz = 12, 8, 10
    k, j, i = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    v = (1500.0 + 100.0 * k + 20.0 * i).astype("float32")
    v[4, 3:5, 5:8] = 3500.0  # a lens
    side = sidecar("dip", [nx, ny, nz], values=v)
    p1 = subprocess.run([os.path.join(BIN, "gm-extract"), side, "--ranges", "1000,2000,2600,4000",
                         "-o", "-", "--format", "inp", "-q"], capture_output=True)
    check("pipe: gm-extract to stdout", p1.returncode == 0, p1.stderr.decode()[-300:])
    rc, _, err = run("gm-tet", "-", "--format", "inp", "-o", path("dip_tet.inp"), "--report",
                     path("dip_tet.json"), stdin=p1.stdout)
    check("pipe: gm-tet reads the stair case from stdin and fills it", rc == 0, err[-500:])
    if rc == 0:
        vols = tet_volumes(path("dip_tet.json"))
        cells = {"stratum_1": int(((v >= 1000) & (v < 2000)).sum()),
                 "stratum_2": int(((v >= 2000) & (v < 2600)).sum()),
                 "stratum_3": int(((v >= 2600) & (v < 4000)).sum())}
        check("pipe: the strata's tet volumes", all(abs(vols[n]["volume"] - c * 1e5) <= 1e-6 * c * 1e5
                                                   for n, c in cells.items()), (vols.keys(), cells))


def marmousi():
    """Marmousi (a 2-D section: a cube one cell thick), classified by velocity ranges [km/s]."""
    raw = os.path.abspath(os.path.join(DATA, "marmousi2d-devito", "Simple2D", "vp_marmousi_bi"))
    side = path("marmousi.json")
    with open(side, "w") as f:  # SOURCE.md: float32 little-endian, 1601 (x) x 401 (z), z fastest
        json.dump({"dims": [1601, 1, 401], "origin": [0, 0, 0], "spacing": [7.5, 7.5, 7.5],
                   "dtype": "float32", "order": "z-fastest", "z_positive": "down",
                   "properties": {"vp": raw}}, f)
    bounds = [1.0, 1.6, 2.2, 2.8, 3.4, 4.8]
    out, rep = path("marmousi.inp"), path("marmousi_report.json")
    rc, _, err = run("gm-extract", side, "--ranges", ",".join(map(str, bounds)), *RAW, "-o", out, "--report", rep)
    check("marmousi: exit 0", rc == 0, err[-500:])
    if rc != 0:
        return
    r = json.load(open(rep))
    vp = np.fromfile(raw, dtype="<f4")
    counts = [int(((vp >= np.float32(lo)) & (vp < np.float32(hi))).sum()) for lo, hi in zip(bounds, bounds[1:])]
    check("marmousi: each stratum's cells as numpy counts them", [g["cells"] for g in r["regions"]] == counts,
          ([g["cells"] for g in r["regions"]], counts))
    check("marmousi: the values as SOURCE.md gives them (1.028 to 4.70 km/s)",
          abs(r["values"]["min"] - 1.028) < 1e-3 and abs(r["values"]["max"] - 4.70) < 1e-3, r["values"])
    rc, q, err = run("gm-quality", out)
    q = json.loads(q) if rc == 0 else {}
    check("marmousi: no crossing, no open edge",
          q.get("self_intersecting_pairs", -1) == 0 and q.get("overall", {}).get("edges", {}).get("open", -1) == 0,
          (q.get("self_intersecting_pairs"), q.get("overall", {}).get("edges")))
    print(f"marmousi: {len(r['regions'])} strata, {r['triangles']} triangles, "
          f"stair case {r['timings']['staircase']:.1f} s")


def segy():
    """The small SEG-Y cube (segyio reads its headers): amplitudes split at 0, counted by numpy
    from the traces as SOURCE.md describes them (3600 header bytes, traces of 240 + 26 x 4
    bytes, IEEE float big-endian)."""
    f = os.path.join(DATA, "xtgeo-segy-small", "cubes", "etc", "ex2_complete_3d_75x71x26.segy")
    out, rep = path("segy.inp"), path("segy.json")
    rc, _, err = run("gm-extract", f, "--ranges", "-1e9,0,1e9", *RAW, "-o", out, "--report", rep)
    check("segy: exit 0", rc == 0, err[-500:])
    if rc != 0:
        return
    r = json.load(open(rep))
    raw = np.fromfile(f, dtype=np.uint8)[3600:].reshape(75 * 71, 240 + 26 * 4)
    amp = raw[:, 240:].copy().view(">f4")
    check("segy: 75 x 71 x 26 cells", r["dims"] == [75, 71, 26], r["dims"])
    check("segy: the strata's cells as numpy counts them",
          [g["cells"] for g in r["regions"]] == [int((amp < 0).sum()), int((amp >= 0).sum())],
          [g["cells"] for g in r["regions"]])
    rc, q, err = run("gm-quality", out)
    q = json.loads(q) if rc == 0 else {}
    check("segy: no crossing, no open edge",
          q.get("self_intersecting_pairs", -1) == 0 and q.get("overall", {}).get("edges", {}).get("open", -1) == 0,
          (q.get("self_intersecting_pairs"), q.get("overall", {}).get("edges")))


def read_classes(side):
    meta = json.load(open(side))
    nx, ny, nz = meta["dims"]
    raw = os.path.join(os.path.dirname(side), meta["properties"]["region"])
    return np.fromfile(raw, dtype="<u2").reshape(nz, ny, nx)


def components(cls, full=False):
    """scipy's connected components of every class: face-connected, or through edges and
    corners too (full)."""
    from scipy import ndimage
    st = ndimage.generate_binary_structure(3, 3 if full else 1)
    return sum(ndimage.label(cls == c, structure=st)[1] for c in np.unique(cls))


def planted():
    """A faulted cube of three dipping layers with planted features, each removed by its own
    rule: a single cell (min-cells), a one-face wart (warts), a lens one cell thick
    (min-thickness), two blobs touching only along an edge and two only at a corner
    (separation). The cells each rule changes are found by comparing the classes written with
    --classes-out to the input's, and the pieces are counted by scipy."""
    nx, ny, nz = 30, 24, 24
    k, j, i = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    depth = k + 0.15 * i - 3.0 * (i >= 18)  # dipping, a fault at i = 18 with a throw of 3
    layer = np.where(depth < 8, 1, np.where(depth < 16, 2, 3)).astype(np.int32)
    features = {}
    cls = layer.copy()
    cls[3, 12, 3] = 3  # a single cell of layer 3 in layer 1
    features["min_cells"] = [(3, 12, 3)]
    # A wart: a cell of layer 2 on top of layer 2 at (i, j) = (8, 5), in layer 1.
    top = int(np.argmax(layer[:, 5, 8] == 2))
    cls[top - 1, 5, 8] = 2
    features["warts"] = [(top - 1, 5, 8)]
    cls[12, 14:19, 3:8] = 3  # a lens of layer 3, one cell thick, in layer 2
    features["min_thickness"] = [(12, jj, ii) for jj in range(14, 19) for ii in range(3, 8)]
    # Blobs of layer 1 in layer 3: two touching along a z-edge, two at a corner.
    blobs = [(20, 2, 2), (20, 4, 4), (19, 15, 22), (21, 17, 24)]
    for (bk, bj, bi) in blobs:
        cls[bk:bk + 2, bj:bj + 2, bi:bi + 2] = 1
    v = (1000.0 * cls + 1000.0 + 3.0 * k).astype("float32")
    assert (layer[18:24, :, :] == 3).sum() > 0
    side = sidecar("planted", [nx, ny, nz], values=v, extra={"spacing": [100, 100, 25]})
    ranges = "1500,2500,3500,4500"
    none = ["--min-cells", "0", "--no-remove-warts", "--separate", "none"]
    runs = {"min_cells": ["--min-cells", "2", "--no-remove-warts", "--separate", "none"],
            "warts": ["--min-cells", "0", "--remove-warts", "--separate", "none"],
            # With the single cell given away first (it is one cell thick too).
            "min_thickness": ["--min-cells", "2", "--min-thickness", "1,1,2", "--no-remove-warts",
                              "--separate", "none"]}
    rc, _, err = run("gm-extract", side, "--ranges", ranges, *none, "-o", path("planted0.obj"),
                     "--classes-out", path("planted0_cls.json"))
    check("planted: exit 0", rc == 0, err[-400:])
    if rc != 0:
        return
    raw = read_classes(path("planted0_cls.json"))
    check("planted: the classes as numpy sets them", np.array_equal(raw, cls), int((raw != cls).sum()))
    for rule, flags in runs.items():
        rep = path(f"planted_{rule}.json")
        rc, _, err = run("gm-extract", side, "--ranges", ranges, *flags, "-o", path(f"planted_{rule}.obj"),
                         "--report", rep, "--classes-out", path(f"planted_{rule}_cls.json"))
        check(f"planted {rule}: exit 0", rc == 0, err[-400:])
        if rc != 0:
            continue
        out = read_classes(path(f"planted_{rule}_cls.json"))
        changed = sorted(map(tuple, np.argwhere(out != cls).tolist()))
        expect = features[rule] + (features["min_cells"] if rule == "min_thickness" else [])
        check(f"planted {rule}: exactly its feature's cells change", changed == sorted(expect),
              (changed[:6], expect[:6]))
        check(f"planted {rule}: they join the layer around them",
              all(out[c] == layer[c] for c in features[rule]))
        r = json.load(open(rep))["cleanup"]
        others = {x: (len(features[x]) if (rule, x) == ("min_thickness", "min_cells") else 0)
                  for x in runs if x != rule}
        check(f"planted {rule}: the report counts them", r[rule]["cells"] == len(features[rule]) and
              all(r[x]["cells"] == c for x, c in others.items()), r)
    # Separation alone: the contacts open, nothing else changes.
    for mode in ("discard", "duplicate"):
        rep = path(f"planted_sep_{mode}.json")
        out_model = path(f"planted_sep_{mode}.obj")
        rc, _, err = run("gm-extract", side, "--ranges", ranges, "--min-cells", "0", "--no-remove-warts",
                         "--separate", mode, "-o", out_model, "--report", rep,
                         "--classes-out", path(f"planted_sep_{mode}_cls.json"))
        check(f"planted separate {mode}: exit 0", rc == 0, err[-400:])
        if rc != 0:
            continue
        out = read_classes(path(f"planted_sep_{mode}_cls.json"))
        r = json.load(open(rep))
        rc, q, _ = run("gm-quality", out_model)
        q = json.loads(q) if rc == 0 else {}
        check(f"planted separate {mode}: no crossing, no open edge",
              q.get("self_intersecting_pairs", -1) == 0 and q.get("overall", {}).get("edges", {}).get("open", -1) == 0,
              (q.get("self_intersecting_pairs"), q.get("overall", {}).get("edges")))
        if mode == "discard":
            changed = np.argwhere(out != cls)
            in_blobs = all(any(bk <= c[0] < bk + 2 and bj <= c[1] < bj + 2 and bi <= c[2] < bi + 2
                               for (bk, bj, bi) in blobs) for c in changed.tolist())
            check("planted discard: only cells of the touching blobs change", len(changed) > 0 and in_blobs,
                  changed.tolist()[:5])
            check("planted discard: no piece touches another of its class along an edge or at a corner "
                  "(scipy: as many pieces through faces as through edges and corners)",
                  components(out) == components(out, full=True), (components(out), components(out, full=True)))
            check("planted discard: the report counts the cells", r["cleanup"]["separation"]["cells"] == len(changed))
        else:
            check("planted duplicate: no cell changes, points are duplicated",
                  np.array_equal(out, cls) and r["cleanup"]["separation"]["duplicated_points"] > 0 and
                  r["split_nodes"] == 0, (int((out != cls).sum()), r["cleanup"]["separation"], r["split_nodes"]))
    # Every rule: the regions and pieces scipy counts.
    rep = path("planted_all.json")
    rc, _, err = run("gm-extract", side, "--ranges", ranges, "--min-thickness", "1,1,2", "-o", path("planted_all.inp"),
                     "--report", rep, "--classes-out", path("planted_all_cls.json"))
    check("planted all rules: exit 0", rc == 0, err[-400:])
    if rc == 0:
        out = read_classes(path("planted_all_cls.json"))
        r = json.load(open(rep))
        check("planted all rules: 3 regions, 3 layers + 4 blobs as scipy counts the pieces",
              len(r["regions"]) == 3 and components(out) == 7 and components(out, full=True) == 7,
              (len(r["regions"]), components(out), components(out, full=True)))
        check("planted all rules: region cells as numpy counts the classes written",
              [g["cells"] for g in r["regions"]] == [int((out == c).sum()) for c in (1, 2, 3)])
        from scipy import ndimage
        scipy_pieces = [ndimage.label(out == c)[1] for c in (1, 2, 3)]
        check("planted all rules: each region's pieces as scipy counts them (stratum 1: its layer and "
              "the 4 blobs)", [g["pieces"] for g in r["regions"]] == scipy_pieces == [5, 1, 1],
              ([g["pieces"] for g in r["regions"]], scipy_pieces))
        rc, _, err = run("gm-tet", path("planted_all.inp"), "-o", path("planted_tet.inp"), "--report",
                         path("planted_tet.json"), "--no-sizing", "--no-optimise", "--radius-edge", "0")
        check("planted all rules: gm-tet fills it", rc == 0, err[-400:])
        if rc == 0:
            vols = tet_volumes(path("planted_tet.json"))
            worst = max(abs(vols[g["name"]]["volume"] - g["volume"]) / g["volume"] for g in r["regions"])
            check("planted all rules: each region's tet volume = its cells (1e-9)", worst <= 1e-9, worst)
        print(f"planted: {json.dumps({k: v['cells'] for k, v in r['cleanup'].items()})}")


def read_obj_surfaces(p):
    """Points and, per surface (kind, name), its triangles, from geomesh's OBJ comments."""
    pts, surfs, cur = [], {}, None
    for line in open(p):
        if line.startswith("v "):
            pts.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("# geomesh surface"):
            kv = dict(t.split("=", 1) for t in line.split()[3:] if "=" in t)
            cur = (kv["kind"], kv["name"])
            surfs[cur] = []
        elif line.startswith("f "):
            surfs[cur].append([int(x) - 1 for x in line.split()[1:4]])
    return np.array(pts), {k: np.array(v) for k, v in surfs.items()}


def misfit(pts, tris, normal):
    a, b, c = pts[tris[:, 0]], pts[tris[:, 1]], pts[tris[:, 2]]
    n = np.cross(b - a, c - a)
    area = np.linalg.norm(n, axis=1)
    ang = np.degrees(np.arccos(np.clip(np.abs(n @ normal) / area, 0, 1)))
    return float((ang * area).sum() / area.sum()), area


def smoothing():
    """Layers dipping 12 deg (to +x): the interior interfaces' area-weighted mean angle to the
    layer normal, measured here on the written OBJ, before and after dip/azimuth smoothing, with
    the dip estimated and with dip and azimuth given as properties."""
    nx, ny, nz = 36, 12, 30
    k, j, i = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    t = np.tan(np.radians(12.0))
    x, z = (i + 0.5) * 10.0, (k + 0.5) * 10.0
    v = (1500.0 + 1000.0 * np.floor((z + x * t) / 100.0)).astype("float32")
    dip = np.full(v.shape, 12.0, dtype="float32")
    azi = np.full(v.shape, 90.0, dtype="float32")  # z up: the layers go down towards +x (east)
    for name, arr in (("sm_dip", dip), ("sm_azi", azi)):
        arr.tofile(path(name + ".raw"))
    side = sidecar("smooth", [nx, ny, nz], values=v, extra={"spacing": [10, 10, 10]})
    meta = json.load(open(side))
    meta["properties"].update({"dip": "sm_dip.raw", "azimuth": "sm_azi.raw"})
    json.dump(meta, open(side, "w"))
    normal = np.array([np.sin(np.radians(12.0)), 0.0, np.cos(np.radians(12.0))])
    ranges = "1000,2000,3000,4000,5000,6000,7000"
    results = {}
    stair_pts = None
    for label, extra in (("stair", ["--smooth-iterations", "0"]),
                         ("estimated", ["--smooth-iterations", "40"]),
                         ("properties", ["--smooth-iterations", "40", "--dip", "dip", "--azimuth", "azimuth"])):
        out, rep = path(f"smooth_{label}.obj"), path(f"smooth_{label}.json")
        rc, _, err = run("gm-extract", side, "--property", "vp", "--ranges", ranges, *extra, "-o", out,
                         "--report", rep)
        check(f"smoothing {label}: exit 0", rc == 0, err[-400:])
        if rc != 0:
            continue
        pts, surfs = read_obj_surfaces(out)
        interior = np.concatenate([t for (kind, _), t in surfs.items() if kind == "extracted"])
        m, area = misfit(pts, interior, normal)
        results[label] = m
        rc, q, _ = run("gm-quality", out)
        q = json.loads(q) if rc == 0 else {}
        check(f"smoothing {label}: valid (no crossing, no open edge, no degenerate face)",
              q.get("self_intersecting_pairs", -1) == 0 and q.get("overall", {}).get("edges", {}).get("open", -1) == 0
              and q.get("overall", {}).get("degenerate", -1) == 0 and area.min() > 0,
              (q.get("self_intersecting_pairs"), q.get("overall", {}).get("edges"), q.get("overall", {}).get("degenerate")))
        if label != "stair":
            # Cube-face nodes stay on the cube's faces.
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            check(f"smoothing {label}: the cube's extent is kept",
                  np.allclose(lo, [-5, -5, -5]) and np.allclose(hi, [nx * 10 - 5, ny * 10 - 5, nz * 10 - 5]), (lo, hi))
            # Node by node (the same nodes, in the same order, as the stair case's): every
            # coordinate on a face of the cube stays exactly on it.
            if stair_pts is not None and len(stair_pts) == len(pts):
                on = (stair_pts == lo) | (stair_pts == hi)
                check(f"smoothing {label}: every node on a face of the cube stays on it",
                      on.any() and np.array_equal(pts[on], stair_pts[on]), int((pts[on] != stair_pts[on]).sum()))
            else:
                check(f"smoothing {label}: the same nodes as the stair case", False,
                      (None if stair_pts is None else len(stair_pts), len(pts)))
        else:
            stair_pts = pts
    if "stair" in results:
        check("smoothing: the stair case is far from the layers (> 10 deg)", results["stair"] > 10.0, results)
    for label in ("estimated", "properties"):
        if label in results:
            check(f"smoothing {label}: mean angle to the layer normal <= 3 deg", results[label] <= 3.0, results)
    print("smoothing (area-weighted mean angle to the layer normal, deg): " +
          ", ".join(f"{k} {v:.2f}" for k, v in results.items()))


def gfm_separation():
    """The GFM voxet with the default cleanup (single cells, warts, contacts discarded): no
    region touches itself along an edge or at a corner any more (scipy), so no split node."""
    d = os.path.join(DATA, "scec-gfm")
    vo = os.path.join(d, "model", "GFM", "GFM_box_10x10x1km_forPhil.vo")
    rep, cls = path("gfm_default.json"), path("gfm_default_cls.json")
    rc, _, err = run("gm-extract", vo, "--labels", "--property", "regionID", "-o", path("gfm_default.inp"),
                     "--report", rep, "--classes-out", cls)
    check("gfm default cleanup: exit 0", rc == 0, err[-400:])
    if rc != 0:
        return
    r = json.load(open(rep))
    out = read_classes(cls)
    check("gfm default cleanup: no split node", r["split_nodes"] == 0, r["split_nodes"])
    check("gfm default cleanup: scipy finds no edge or corner contact of a region with itself",
          components(out) == components(out, full=True), (components(out), components(out, full=True)))
    check("gfm default cleanup: region cells as the classes written", all(
        g["cells"] == int((out == g["id"]).sum()) for g in r["regions"]))
    from scipy import ndimage
    check("gfm default cleanup: each region's pieces as scipy counts them",
          all(g["pieces"] == ndimage.label(out == g["id"])[1] for g in r["regions"]),
          [(g["id"], g["pieces"], ndimage.label(out == g["id"])[1]) for g in r["regions"]][:5])
    print("gfm default cleanup: " + json.dumps({k: v["cells"] for k, v in r["cleanup"].items()}))


def overthrust():
    """The Overthrust 2-D slice, read as it is: an ASCII matrix (501 rows along x by 151
    columns along z, 20 m; a sidecar with "dtype": "text"), classified by velocity ranges [m/s]
    and checked against numpy's loadtxt; then merged 2 x 2."""
    f = os.path.abspath(os.path.join(DATA, "overthrust2d-swit", "examples", "case-06-overthrust-onshore",
                                     "model", "Overthrust_501_151_20m.dat"))
    vp = np.loadtxt(f)  # [x][z]: z fastest
    check("overthrust: 501 x 151 values", vp.shape == (501, 151), vp.shape)
    side = path("overthrust.json")
    json.dump({"dims": [501, 1, 151], "origin": [0, 0, 0], "spacing": [20, 20, 20], "dtype": "text",
               "order": "z-fastest", "z_positive": "down", "properties": {"vp": f}}, open(side, "w"))
    bounds = [2000, 3000, 4000, 5000, 6001]
    out, rep = path("overthrust.inp"), path("overthrust_report.json")
    rc, _, err = run("gm-extract", side, "--ranges", ",".join(map(str, bounds)), *RAW, "-o", out, "--report", rep)
    check("overthrust: exit 0", rc == 0, err[-400:])
    if rc != 0:
        return
    r = json.load(open(rep))
    counts = [int(((vp >= lo) & (vp < hi)).sum()) for lo, hi in zip(bounds, bounds[1:])]
    check("overthrust: each stratum's cells as numpy counts them", [g["cells"] for g in r["regions"]] == counts,
          ([g["cells"] for g in r["regions"]], counts))
    rc, q, _ = run("gm-quality", out)
    q = json.loads(q) if rc == 0 else {}
    check("overthrust: no crossing, no open edge",
          q.get("self_intersecting_pairs", -1) == 0 and q.get("overall", {}).get("edges", {}).get("open", -1) == 0)
    # Default cleanup and 2 x 2 merging: still valid, fewer triangles.
    rc, _, err = run("gm-extract", side, "--ranges", ",".join(map(str, bounds)), "--merge", "2,1,2", "-o",
                     path("overthrust_m.inp"), "--report", path("overthrust_m.json"))
    check("overthrust --merge 2,1,2: exit 0", rc == 0, err[-400:])
    if rc == 0:
        m = json.load(open(path("overthrust_m.json")))
        avg = vp[:500, :150].reshape(250, 2, 75, 2).mean(axis=(1, 3))
        check("overthrust --merge: 251 x 1 x 76 merged cells", m["dims"] == [251, 1, 76], m["dims"])
        rc, q, _ = run("gm-quality", path("overthrust_m.inp"))
        q = json.loads(q) if rc == 0 else {}
        check("overthrust --merge: no crossing, no open edge, fewer triangles",
              q.get("self_intersecting_pairs", -1) == 0 and q.get("overall", {}).get("edges", {}).get("open", -1) == 0
              and m["triangles"] < r["triangles"])
        print(f"overthrust: {r['triangles']} triangles; merged 2x2: {m['triangles']} triangles "
              f"(averaged block 0: {avg[0, 0]:.1f} m/s)")


def text_cube_errors():
    """Text cubes: a token that is not a number (its line named), too few numbers."""
    with open(path("bad_text.txt"), "w") as f:
        f.write("1 2 3\n4 x5 6\n")
    side = path("bad_text.json")
    json.dump({"dims": [3, 1, 2], "origin": [0, 0, 0], "spacing": [1, 1, 1], "dtype": "text",
               "properties": {"vp": "bad_text.txt"}}, open(side, "w"))
    rc, _, err = run("gm-extract", side, "--ranges", "0,10", "-o", path("bad_text.inp"))
    check("text cube: a bad token is named with its line, exit 3",
          rc == 3 and "bad_text.txt:2" in err and "x5" in err and no_output(path("bad_text.inp")), (rc, err[-300:]))
    with open(path("bad_text.txt"), "w") as f:
        f.write("1 2 3\n4 5\n")
    rc, _, err = run("gm-extract", side, "--ranges", "0,10", "-o", path("bad_text.inp"))
    check("text cube: too few numbers, exit 3", rc == 3 and "holds 5 numbers" in err, (rc, err[-300:]))


def huge_pages():
    """From 4M cells gm-extract restarts itself with glibc's huge-page tunables: the output is
    byte-identical to a run without them (GEOMESH_NO_HUGE_PAGES)."""
    nx, ny, nz = 200, 160, 130  # 4.16M cells
    k, j, i = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    v = (1000.0 * ((k + 0.1 * i + 0.05 * j) // 30) + 1500.0).astype("float32")
    side = sidecar("big", [nx, ny, nz], values=v)
    outs = []
    for env in ({}, {"GEOMESH_NO_HUGE_PAGES": "1"}):
        out = path("big%d.ply" % len(outs))
        p = subprocess.run([os.path.join(BIN, "gm-extract"), side, "--ranges", "1000,2000,3000,4000,5000,6000,7000,8000",
                            "--binary", "-o", out, "-q"], capture_output=True, env={**os.environ, **env})
        check(f"huge pages {env or 'on'}: exit 0", p.returncode == 0, p.stderr.decode()[-300:])
        outs.append(open(out, "rb").read() if p.returncode == 0 else b"")
    check("huge pages: the same bytes with and without", outs[0] == outs[1] and len(outs[0]) > 0)


def no_output(p):
    return not os.path.exists(p) and not any(f.startswith(os.path.basename(p) + ".") for f in os.listdir(tmp))


def bad_input():
    out = path("bad.inp")
    good = np.arange(24, dtype="float32").reshape(2, 3, 4)
    cases = [
        ("sidecar disagrees with the file size", [sidecar("big", [4, 3, 2], values=good, size=24 * 4 + 8), "--ranges", "0,30"], 3, "disagree"),
        ("truncated data", [sidecar("short", [4, 3, 2], values=good, size=50), "--ranges", "0,30"], 3, "truncated"),
        ("unknown dtype", [sidecar("f16", [4, 3, 2], values=good, extra={"dtype": "float16"}), "--ranges", "0,30"], 3, "unknown dtype"),
        ("ranges not increasing", [sidecar("ok", [4, 3, 2], values=good), "--ranges", "0,30,20"], 2, "must increase"),
        ("no selection given", [path("ok.json")], 2, "nothing to select"),
        ("nothing selected", [path("ok.json"), "--ranges", "100,200"], 3, "nothing selected"),
        ("a size no memory holds", [sidecar("huge", [100000, 100000, 50], values=good), "--ranges", "0,30"], 3, "truncated"),
        ("a missing cube", [path("none.json"), "--ranges", "0,1"], 3, "none.json"),
        ("not a cube", [path("ok.raw"), "--ranges", "0,1"], 3, "not a cube (a SEG-Y"),
    ]
    for name, argv, code, text in cases:
        rc, _, err = run("gm-extract", *argv, "-o", out)
        check(f"bad input, {name}: exit {code} and a clear message", rc == code and text in err, f"rc={rc} {err}")
        check(f"bad input, {name}: nothing written", no_output(out))
    # NaN cells are no data, with a warning (exit 5 under --strict).
    nan = good.copy()
    nan[0, 0, 0] = np.nan
    rc, _, err = run("gm-extract", sidecar("nan", [4, 3, 2], values=nan), "--ranges", "0,30", "-o", out, "--strict")
    check("NaN cells: a warning, exit 5 under --strict", rc == 5 and "NaN" in err, f"rc={rc} {err}")


bad_input()
pipe()
if os.path.isdir(os.path.join(DATA, "scec-gfm")):
    gfm()
else:
    skipped += 1
    print(f"SKIP gfm: {os.path.join(DATA, 'scec-gfm')} is absent")

planted()
smoothing()
text_cube_errors()
huge_pages()
if os.path.isdir(os.path.join(DATA, "scec-gfm")):
    gfm_separation()
else:
    skipped += 1
if os.path.isdir(os.path.join(DATA, "overthrust2d-swit")):
    overthrust()
else:
    skipped += 1
    print(f"SKIP overthrust: {os.path.join(DATA, 'overthrust2d-swit')} is absent")

if os.path.isdir(os.path.join(DATA, "xtgeo-segy-small")):
    segy()
else:
    skipped += 1
    print(f"SKIP segy: {os.path.join(DATA, 'xtgeo-segy-small')} is absent")
if os.path.isdir(os.path.join(DATA, "marmousi2d-devito")):
    marmousi()
else:
    skipped += 1
    print(f"SKIP marmousi: {os.path.join(DATA, 'marmousi2d-devito')} is absent")

print(f"test_extract: {passed} passed, {failed} failed, {skipped} skipped")
if not args.keep:
    shutil.rmtree(tmp, ignore_errors=True)
sys.exit(1 if failed else 0)
