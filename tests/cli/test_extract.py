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
    rc, _, err = run("gm-extract", vo, "--labels", "--property", "regionID", "--names", names,
                     "-o", out, "--report", rep)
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
                     "-o", path("gfm_again.inp"), "-q")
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
    rc, _, err = run("gm-tet", out, "-o", path("gfm_tet.inp"), "--report", trep, "--sizing", "false",
                     "--optimise", "false", "--radius-edge", "0")
    check("gfm: gm-tet exit 0", rc == 0, err[-800:])
    if rc == 0:
        vols = tet_volumes(trep)
        cell = 10000.0 * 10000.0 * 1000.0
        worst = max(abs(vols[g["name"]]["volume"] - g["cells"] * cell) / (g["cells"] * cell) for g in r["regions"])
        check("gfm: each region's tet volume = its cells x cell volume (1e-9)", worst <= 1e-9, worst)
        total = sum(v["volume"] for v in vols.values())
        check("gfm: the tets fill the cube", abs(total - ids.size * cell) <= 1e-9 * ids.size * cell, total)
        print(f"gfm: {len(r['regions'])} regions, {r['triangles']} triangles, {r['split_nodes']} split nodes, "
              f"extraction {r['timings']['read_classify'] + r['timings']['staircase']:.2f} s; "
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
                     "-o", path("gfm36.inp"), "--report", rep)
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
          mc["pieces"] == int(small.sum()) and mc["cells"] == int(counts[small].sum()),
          (mc["pieces"], mc["cells"], int(small.sum()), int(counts[small].sum())))
    check("gfm --min-cells 36: one region per label with a piece kept", len(r["regions"]) == len(kept),
          (len(r["regions"]), len(kept)))
    check("gfm --min-cells 36: every cell stays in some region",
          sum(g["cells"] for g in r["regions"]) == ids.size and r["outside_cells"] == 0)
    rc, q, err = run("gm-quality", path("gfm36.inp"))
    q = json.loads(q) if rc == 0 else {}
    check("gfm --min-cells 36: no crossing, no open edge",
          q.get("self_intersecting_pairs", -1) == 0 and q.get("overall", {}).get("edges", {}).get("open", -1) == 0)
    print(f"gfm --min-cells 36: {mc['pieces']} pieces ({mc['cells']} cells) given away, {len(r['regions'])} regions")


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
    rc, _, err = run("gm-extract", side, "--ranges", ",".join(map(str, bounds)), "-o", out, "--report", rep)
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
    rc, _, err = run("gm-extract", f, "--ranges", "-1e9,0,1e9", "-o", out, "--report", rep)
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
