#!/usr/bin/env python3
"""Volume pipeline tests (issue: gm-tet): the RING models A1, A2, A4 remeshed by gm-remesh and
filled by gm-tet, checked independently of gm-tet's own report (face conformity, orientation,
volumes, regions, dihedral angles); CalculiX solving a gravity step on A1 with a material table;
meshio and gmsh reading the .vtu and .msh; the raw models; bad input.

Run by CTest with Debian's /usr/bin/python3 (numpy and meshio are Debian packages)."""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

import numpy as np

try:
    import meshio
except ImportError:  # pragma: no cover
    meshio = None

ap = argparse.ArgumentParser()
ap.add_argument("--bin", required=True)
ap.add_argument("--source", required=True)
ap.add_argument("--keep", action="store_true")
args = ap.parse_args()
BIN = args.bin
DATA = os.environ.get("GEOMESH_SHARED_DATA", os.path.join(args.source, "..", "shared", "data"))
RING = os.path.join(DATA, "ringmesh-models")
tmp = tempfile.mkdtemp(prefix="geomesh_volume_")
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


def min_dihedral_deg(P, T):
    """Minimum dihedral angle of every tet (numpy, independent of geomesh)."""
    X = [P[T[:, i]] for i in range(4)]
    faces = [(1, 2, 3), (0, 2, 3), (0, 1, 3), (0, 1, 2)]
    normals = []
    for k, (a, b, c) in enumerate(faces):
        n = np.cross(X[b] - X[a], X[c] - X[a])
        n /= np.linalg.norm(n, axis=1)[:, None]
        # outward: away from the opposite corner k
        s = np.sign(np.einsum("ij,ij->i", n, X[a] - X[k]))
        normals.append(n * s[:, None])
    angles = []
    for i in range(4):
        for j in range(i + 1, 4):
            c = np.clip(-np.einsum("ij,ij->i", normals[i], normals[j]), -1.0, 1.0)
            angles.append(np.degrees(np.arccos(c)))
    return np.min(np.array(angles), axis=0)


def tets_of(mesh):
    return np.vstack([c.data for c in mesh.cells if c.type == "tetra"])


def face_keys(T):
    F = np.vstack([T[:, [1, 2, 3]], T[:, [0, 2, 3]], T[:, [0, 1, 3]], T[:, [0, 1, 2]]])
    F.sort(axis=1)
    return set(map(tuple, F))


if meshio is None:
    print("SKIP meshio is not installed (python3-meshio)")
    sys.exit(0)
if not os.path.isdir(RING):
    print(f"SKIP {RING} is absent: the RING models are needed")
    sys.exit(0)

# --- A1, A2, A4: remesh, fill, check. -----------------------------------------------------------
def check_volume(name, engine, surf, regions):
    """gm-tet with `engine` on the remeshed model, checked independently of its report."""
    key = name if engine == "tetgen" else f"{name} {engine}"
    vol = path(f"{name}_{engine}_volume.inp")
    rep = path(f"{name}_{engine}_tet.json")
    rc, _, err = run("gm-tet", surf, "--engine", engine, "-o", vol, "--report", rep, "-q")
    if rc != 0 and "not available in a sanitizer build" in err:
        global skipped
        skipped += 1
        print(f"SKIP {key}: {err.strip()}")
        return
    check(f"{key} gm-tet runs", rc == 0, err[-800:])
    if rc != 0:
        return

    r = json.load(open(rep))["tet"]
    q = r["quality"]
    m = meshio.read(vol)
    s = meshio.read(surf)
    P, T = m.points, tets_of(m)
    # The region count matches the model's REGION list (which counts the universe).
    check(f"{key} regions", len(q["regions"]) + 1 == regions,
          f"{len(q['regions'])} tet regions + universe != {regions}")
    check(f"{key} every region has tets", all(x["tets"] > 0 for x in q["regions"]))
    # Orientation and volumes, recomputed.
    A, B, C, D = (P[T[:, i]] for i in range(4))
    vol6 = np.einsum("ij,ij->i", np.cross(B - A, C - A), D - A)
    check(f"{key} no inverted or zero-volume tet", (vol6 > 0).all() and q["inverted"] == 0,
          f"{int((vol6 <= 0).sum())} tets with volume <= 0")
    total = vol6.sum() / 6.0
    check(f"{key} tet volume = enclosed volume", abs(total - q["surface_volume"]) <= 1e-9 * abs(total),
          f"{total} vs {q['surface_volume']}")
    for x in q["regions"]:
        check(f"{key} region {x['name']} volume", abs(x["volume"] - x["surface_volume"]) <= 1e-8 * abs(total),
              f"{x['volume']} vs {x['surface_volume']}")
    # Every triangle of the remeshed surface is a face of the tet mesh (by coordinates).
    index = {tuple(p): i for i, p in enumerate(P)}
    tris = np.vstack([c.data for c in s.cells if c.type == "triangle"])
    missing = 0
    keys = face_keys(T)
    for t in tris:
        k = tuple(sorted(index.get(tuple(s.points[v]), -1) for v in t))
        missing += k not in keys
    check(f"{key} every surface triangle is a tet face", missing == 0, f"{missing} of {len(tris)} missing")
    # Dihedral angles, recomputed.
    md = min_dihedral_deg(P, T)
    check(f"{key} min dihedral agrees with the report", abs(md.min() - q["min_dihedral_deg"]["min"]) < 1e-6,
          f"{md.min()} vs {q['min_dihedral_deg']['min']}")
    figures[key] = dict(tets=len(T), min_dihedral=round(float(md.min()), 2),
                         below_30=round(float((md < 30).mean() * 100), 2),
                         below_10=int((md < 10).sum()), forced=q["below_10_deg_at_surface"],
                         seconds=r["seconds"]["total"])
    # TetGen's refinement and gm-tet's own sliver removal: no tet below 10 degrees except where
    # two of its faces are surface triangles (the kept surface forces the angle: A4 has one, where
    # a fault meets a horizon at 5 degrees), and under 1% below 30 degrees (A1 0.01%, A2 0.2%,
    # A4 0.3%); HXT under 3%. (HXT's mesh changed with the process's heap: up to 2 unforced tets
    # below 10 degrees were allowed on A4, and a clean-clone CI run then kept 4. It is reproducible
    # now, check_hxt_reproducible, and held to the same rule as TetGen.)
    unforced = int((md < 10).sum()) - q["below_10_deg_at_surface"]
    check(f"{key} below 10 deg only where the surface forces it", unforced == 0,
          f"{int((md < 10).sum())} below 10 deg, {q['below_10_deg_at_surface']} forced")
    check(f"{key} min dihedral floor", md.min() >= 4.0, f"{md.min():.2f} deg")
    check(f"{key} share below 30 deg", (md < 30).mean() < (0.01 if engine == "tetgen" else 0.03),
          f"{(md < 30).mean() * 100:.2f}%")
    check(f"{key} the optimiser ran and improved", r["optimise"]["below_30_after"] < r["optimise"]["below_30_before"])


def check_hxt_reproducible(name, surf):
    """HXT again under another output path and a bigger environment: the same bytes. Gmsh orders
    some of its sets by memory address; run on the parent's heap (before gm-tet ran it on a
    fresh thread of its child process), A4's mesh changed with either."""
    first = path(f"{name}_hxt_volume.inp")
    if not os.path.exists(first):
        return
    again = path(f"{name}_hxt_volume_again_under_a_much_longer_name.inp")
    p = subprocess.run([os.path.join(BIN, "gm-tet"), surf, "--engine", "hxt", "-o", again, "-q"], capture_output=True,
                       timeout=600, env={**os.environ, "GEOMESH_PAD": "x" * 333})
    check(f"{name} hxt: the same bytes under another output path and environment",
          p.returncode == 0 and open(first, "rb").read() == open(again, "rb").read(),
          p.stderr.decode(errors="replace")[-300:])


def read_inp_triangles(fname):
    """Nodes and S3 triangles of a surface .inp (plain text, independent of geomesh)."""
    nodes, tris, mode = {}, [], None
    for line in open(fname):
        if line.startswith("**"):
            continue
        if line.startswith("*"):
            u = line.upper()
            mode = "n" if u.startswith("*NODE") else ("e" if "TYPE=S3" in u else None)
            continue
        if mode == "n":
            a = line.split(",")
            nodes[int(a[0])] = [float(x) for x in a[1:4]]
        elif mode == "e":
            tris.append([int(x) for x in line.split(",")][1:4])
    order = sorted(nodes)
    ids = {k: i for i, k in enumerate(order)}
    return np.array([nodes[k] for k in order]), np.array([[ids[k] for k in t] for t in tris])


def check_poor_triangles(name, surf, rrep, spacing):
    """gm-remesh's report of its triangles below 10 deg against the written file: the same count,
    each example a triangle of the file with that angle, each reason's bound recomputed."""
    P, T = read_inp_triangles(surf)
    A, B, C = P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]

    def angle(p, q, r):
        u, v = q - p, r - p
        return np.degrees(np.arctan2(np.linalg.norm(np.cross(u, v), axis=1), (u * v).sum(1)))
    ta = np.minimum(np.minimum(angle(A, B, C), angle(B, C, A)), angle(C, A, B))
    cen = (A + B + C) / 3
    uses = {}  # faces per edge over the whole model: curves and borders are not 2
    for t in T:
        for j in range(3):
            key = tuple(sorted((t[j], t[(j + 1) % 3])))
            uses[key] = uses.get(key, 0) + 1
    r = json.load(open(rrep))["remesh"]
    why, ex = r["below_10_deg_by_reason"], r["below_10_deg_examples"]
    check(f"{name} remesh report: triangles below 10 deg as many as in the file",
          sum(why.values()) == int((ta < 10).sum()), f"{why} against {int((ta < 10).sum())}")
    ok = len(ex) == min(20, int((ta < 10).sum()))
    lo = spacing / 2 ** 0.5
    for e in ex:
        i = int(np.argmin(np.linalg.norm(cen - np.array(e["at"]), axis=1)))
        ok = ok and abs(ta[i] - e["min_angle_deg"]) < 1e-6 and np.linalg.norm(cen[i] - e["at"]) < 1e-6 * spacing
        if e["reason"] == "close_curves":  # the apex's height over a curve edge: width
            ok = ok and np.degrees(np.arctan(2 * e["width"] / lo)) < 10 and e["width"] < 0.5 * spacing
        elif e["reason"] == "short_curve":
            ok = ok and np.degrees(2 * np.arcsin(e["width"] / (2 * lo))) < 10
        elif e["reason"] == "sharp_corner":  # both edges at the smallest angle on curves
            t = T[i]
            k = int(np.argmin([angle(P[t[j]][None], P[t[(j + 1) % 3]][None], P[t[(j + 2) % 3]][None])[0]
                               for j in range(3)]))
            ok = ok and all(uses.get(tuple(sorted((t[k], t[(k + d) % 3]))), 0) != 2 for d in (1, 2))
    check(f"{name} remesh report: its examples below 10 deg are the file's, their bounds below 10 deg", ok,
          json.dumps(ex[:3]))
    print(f"{name} at {spacing} m: triangles below 10 deg by reason {why}")


# The remeshed surfaces at 300 m (issue 17: A2's tets had 1.3% below 30 degrees there, next to
# triangles of 7.5 degrees, so A2 was tested at 200 m; since gm-remesh's curve moves 0.73%).
MODELS = [("A1", 300, 5), ("A2", 300, 13), ("A4", 300, 9)]
figures = {}
for name, spacing, regions in MODELS:
    src = os.path.join(RING, f"model{name}.ml")
    surf = path(f"{name}_surface.inp")
    vol = path(f"{name}_volume.inp")
    rep = path(f"{name}_tet.json")
    rrep = path(f"{name}_remesh.json")
    rc, _, err = run("gm-remesh", src, "--spacing", str(spacing), "-o", surf, "--report", rrep, "-q")
    check(f"{name} remesh", rc == 0, err[-500:])
    if rc != 0:
        continue
    check_poor_triangles(name, surf, rrep, spacing)
    for engine in ("tetgen", "hxt"):
        check_volume(name, engine, surf, regions)
    check_hxt_reproducible(name, surf)
for key, f in figures.items():
    print(f"{key}: {f}")

# --- Issue 18: tets that follow the spacing. A1 remeshed at 300 m, filled with --spacing 300: the
# edges of the written file against the uniform 300 m (numpy), with and without the adaptation.
def edges_in_band(P, T, h):
    E = np.unique(np.sort(np.vstack([T[:, [i, j]] for i in range(4) for j in range(i + 1, 4)]), axis=1), axis=0)
    L = np.linalg.norm(P[E[:, 0]] - P[E[:, 1]], axis=1) / h
    return float(((L >= 2 ** -0.5) & (L <= 2 ** 0.5)).mean())


if "A1" in figures:
    band = {}
    for mode in ([], ["--no-adapt-sizes"]):
        out = path(f"A1_spacing{''.join(mode)}.vtu")
        rep = path(f"A1_spacing{''.join(mode)}.json")
        rc, _, err = run("gm-tet", path("A1_surface.inp"), "--spacing", "300", *mode, "-o", out, "--report", rep, "-q")
        check(f"A1 --spacing 300 {mode} runs", rc == 0, err[-500:])
        if rc != 0:
            continue
        m = meshio.read(out)
        P, T = m.points, tets_of(m)
        key = "adapted" if not mode else "engine only"
        band[key] = edges_in_band(P, T, 300.0)
        md = min_dihedral_deg(P, T)
        o = json.load(open(rep))["tet"]
        print(f"A1 --spacing 300, {key}: {len(T)} tets, {100 * band[key]:.2f}% of edges in band, "
              f"min dihedral {md.min():.2f}, {100 * (md < 30).mean():.3f}% below 30; "
              f"engine {o['seconds']['engine']:.1f} s, optimise {o['seconds']['optimise']:.1f} s")
        check(f"A1 --spacing 300 {key}: min dihedral >= 15 deg", md.min() >= 15.0, f"{md.min():.2f}")
        check(f"A1 --spacing 300 {key}: < 1% below 30 deg", (md < 30).mean() < 0.01, f"{(md < 30).mean():.4f}")
        if not mode:
            check("A1 --spacing 300: >= 99% of the edges within [H/sqrt2, sqrt2 H]", band[key] >= 0.99, f"{band[key]:.4f}")
            check("A1 --spacing 300: the report's share in band is the file's",
                  abs(o["quality"]["edge_length"]["share_in_band"] - band[key]) < 0.005,
                  f"{o['quality']['edge_length']['share_in_band']} vs {band[key]}")
    if len(band) == 2:
        check("A1 --spacing 300: the adaptation is what puts the edges in band",
              band["engine only"] < 0.9 < band["adapted"], str(band))

# --- gm-quality reads a gm-tet .inp back: the volume figures and the regions by name. -----------
if "A1" in figures:
    p = subprocess.run([os.path.join(BIN, "gm-quality"), path("A1_tetgen_volume.inp"), "-q"], capture_output=True,
                       timeout=300)
    try:
        v = json.loads(p.stdout)["volume"]
        check("gm-quality reports the volume of a gm-tet .inp",
              v["tets"] == figures["A1"]["tets"] and abs(v["min_dihedral_deg"]["min"] - figures["A1"]["min_dihedral"]) < 0.01
              and sorted(r["name"] for r in v["regions"]) == ["Region_1", "Region_2", "Region_3", "h1_model1_1"],
              json.dumps(v)[:300])
    except (ValueError, KeyError) as e:
        check("gm-quality reports the volume of a gm-tet .inp", False, f"{e}: {p.stderr.decode()[-300:]}")

# --- A1 in CalculiX: gravity with rollers on the sides and base. ---------------------------------
CCX = shutil.which("ccx")
if CCX and "A1" in figures:
    d = path("ccx")
    os.makedirs(d, exist_ok=True)
    table = {
        "Region_1": {"density": 2300, "youngs_modulus": 1.0e10, "poisson_ratio": 0.25, "porosity": 0.20, "name": "sandstone"},
        "Region_2": {"density": 2450, "youngs_modulus": 2.0e10, "poisson_ratio": 0.27, "porosity": 0.12, "name": "shale"},
        "Region_3": {"density": 2600, "youngs_modulus": 3.5e10, "poisson_ratio": 0.30, "porosity": 0.05, "name": "limestone"},
        "default": {"density": 2700, "youngs_modulus": 5.0e10, "poisson_ratio": 0.25, "porosity": 0.02},
    }
    json.dump(table, open(os.path.join(d, "materials.json"), "w"))
    rc, _, err = run("gm-tet", path("A1_surface.inp"), "--materials", os.path.join(d, "materials.json"),
                     "-o", os.path.join(d, "mesh.inp"), "-q")
    check("A1 with materials", rc == 0, err[-500:])
    text = open(os.path.join(d, "mesh.inp")).read()
    check("A1 .inp has materials and sections",
          text.count("*MATERIAL") == 4 and text.count("*SOLID SECTION") == 4 and "*DENSITY" in text)
    check("A1 .inp: the materials under the table's names",
          all(f"*MATERIAL, NAME={n}\n*ELASTIC" in text for n in ("sandstone", "shale", "limestone", "default")),
          [l for l in text.splitlines() if l.startswith("*MATERIAL")])
    check("A1 .inp has node sets and element-face surfaces per surface",
          "*NSET, NSET=N_Top" in text and "*SURFACE, NAME=S_h1_model1_FRONT, TYPE=ELEMENT" in text
          and "*SURFACE, NAME=S_h1_model1_BACK, TYPE=ELEMENT" in text)
    # A1 stores depth (ZPOSITIVE Depth): gravity points to +z; Top is the smallest z.
    with open(os.path.join(d, "job.inp"), "w") as f:
        f.write("*INCLUDE, INPUT=mesh.inp\n*BOUNDARY\nN_Left, 1, 1\nN_Right, 1, 1\nN_Front, 2, 2\n"
                "N_Back, 2, 2\nN_Bottom, 3, 3\n*STEP\n*STATIC\n*DLOAD\nEALL, GRAV, 9.81, 0., 0., 1.\n"
                "*EL PRINT, ELSET=EALL\nS\n*END STEP\n")
    p = subprocess.run([CCX, "-i", "job"], cwd=d, capture_output=True, timeout=600)
    log = p.stdout.decode(errors="replace")
    check("ccx solves the gravity step", p.returncode == 0 and "Job finished" in log, log[-1500:])
    dat = os.path.join(d, "job.dat")
    if p.returncode == 0 and os.path.exists(dat):
        m = meshio.read(os.path.join(d, "mesh.inp"))
        P, T = m.points, tets_of(m)
        # meshio keeps cell blocks in file order = element id order.
        szz = np.full(len(T), np.nan)
        for line in open(dat):
            tok = line.split()
            if len(tok) == 8 and tok[0].isdigit():
                szz[int(tok[0]) - 1] = float(tok[4])
        check("ccx prints a stress for every element", not np.isnan(szz).any())
        density = np.zeros(len(T))
        region_density = {"Region_1": 2300, "Region_2": 2450, "Region_3": 2600}
        # Densities by element id from the ELSETs of the C3D4 blocks.
        eid = 0
        current = None
        for line in text.splitlines():
            if line.startswith("*ELEMENT, TYPE=C3D4, ELSET="):
                current = line.split("ELSET=")[1].strip()
            elif line.startswith("*"):
                current = None
            elif current is not None and line and line[0].isdigit():
                density[eid] = region_density.get(current, 2700)
                eid += 1
        A, B, C, D = (P[T[:, i]] for i in range(4))
        V = np.abs(np.einsum("ij,ij->i", np.cross(B - A, C - A), D - A)) / 6.0
        z = (A[:, 2] + B[:, 2] + C[:, 2] + D[:, 2]) / 4.0
        top, bottom = P[:, 2].min(), P[:, 2].max()
        # Lithostatic vertical stress: the weight of the slices above (layer-mean density).
        bins = np.linspace(top, bottom, 41)
        which = np.clip(np.digitize(z, bins) - 1, 0, 39)
        rho = np.array([np.sum(density[which == b] * V[which == b]) / max(np.sum(V[which == b]), 1e-30)
                        for b in range(40)])
        dz = bins[1] - bins[0]
        weight_top = np.concatenate([[0.0], np.cumsum(rho * dz * 9.81)])  # at bin edges
        worst = 0.0
        for b in range(4, 40):  # below the top few slices, where the stress is small
            sel = which == b
            lith = 0.5 * (weight_top[b] + weight_top[b + 1])
            mean = -np.sum(szz[sel] * V[sel]) / np.sum(V[sel])
            worst = max(worst, abs(mean - lith) / lith)
        print(f"A1 CalculiX: worst slice-mean |szz - lithostatic| / lithostatic = {worst:.4f}")
        check("A1 vertical stress is lithostatic", worst < 0.03, f"{worst:.4f}")
elif not CCX:
    skipped += 1
    print("SKIP ccx not installed (calculix-ccx)")

# --- .vtu and .msh read by meshio and gmsh. ------------------------------------------------------
if "A1" in figures:
    for ext in ("vtu", "msh"):
        out = path(f"A1_volume.{ext}")
        rc, _, err = run("gm-tet", path("A1_surface.inp"), "-o", out, "-q")
        check(f"gm-tet writes .{ext}", rc == 0, err[-300:])
        try:
            mm = meshio.read(out)
            n = sum(len(c.data) for c in mm.cells if c.type == "tetra")
            check(f"meshio reads the .{ext} tets", n == figures["A1"]["tets"], f"{n} vs {figures['A1']['tets']}")
        except Exception as e:  # noqa: BLE001
            check(f"meshio reads the .{ext}", False, str(e))
    if shutil.which("gmsh"):
        p = subprocess.run(["gmsh", path("A1_volume.msh"), "-0", "-format", "msh41", "-o", path("gmsh_out.msh")],
                           capture_output=True, timeout=300)
        out = open(path("gmsh_out.msh")).read() if os.path.exists(path("gmsh_out.msh")) else ""
        check("gmsh reads the volume .msh", p.returncode == 0 and "Error" not in p.stdout.decode() and "$Elements" in out,
              p.stdout.decode()[-500:])
        check("gmsh keeps the region names", '"Region_1"' in out)

# --- The raw models: a mesh or a clear diagnostic, never an abort or a hang. ---------------------
for name, _, regions in MODELS:
    out = path(f"raw_{name}.inp")
    rc, _, err = run("gm-tet", os.path.join(RING, f"model{name}.ml"), "-o", out, "--timeout-s", "300",
                     timeout=600)
    if rc == 0:
        m = meshio.read(out)
        T = tets_of(m)
        check(f"raw {name}: a valid mesh", len(T) > 0 and "below 1.000000 deg" in err, err[-300:])
    else:
        check(f"raw {name}: a diagnostic, exit 4", rc == 4 and "TetGen" in err and "surface check found" in err
              and "remesh the surface" in err, f"rc={rc} {err[-500:]}")
        check(f"raw {name}: no output", not os.path.exists(out))
    print(f"raw {name}: exit {rc}: {err.strip().splitlines()[-1][:200] if err.strip() else ''}")

# --- Bad input: named, non-zero exit, no output. -------------------------------------------------
CUBE_V = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
CUBE_F = [(1, 3, 2), (1, 4, 3), (5, 6, 7), (5, 7, 8), (1, 2, 6), (1, 6, 5), (2, 3, 7), (2, 7, 6),
          (3, 4, 8), (3, 8, 7), (4, 1, 5), (4, 5, 8)]


def obj(name, faces, shift=(0, 0, 0), extra=""):
    lines = [f"v {x + shift[0]} {y + shift[1]} {z + shift[2]}" for x, y, z in CUBE_V]
    lines += ["g box"] + [f"f {a} {b} {c}" for a, b, c in faces]
    with open(path(name), "w") as f:
        f.write("\n".join(lines) + "\n" + extra)
    return path(name)


def no_output(out):
    return not os.path.exists(out) and not [x for x in os.listdir(tmp) if x.startswith(os.path.basename(out) + ".")]


cube = obj("cube.obj", CUBE_F)
rc, _, err = run("gm-tet", cube, "-o", path("cube_tet.inp"), "-q")
check("a cube is filled", rc == 0, err)
openbox = obj("open.obj", CUBE_F[:-2])
out = path("open_tet.inp")
rc, _, err = run("gm-tet", openbox, "-o", out)
check("open surface: exit 4 and the open edges named", rc == 4 and "open" in err and "surface 'box'" in err, f"rc={rc} {err}")
check("open surface: no output", no_output(out))
# Two crossing cubes in one file: self-intersecting.
with open(path("crossing.obj"), "w") as f:
    for shift in ((0, 0, 0), (0.5, 0.5, 0.5)):
        for x, y, z in CUBE_V:
            f.write(f"v {x + shift[0]} {y + shift[1]} {z + shift[2]}\n")
    for gi, base in (("a", 0), ("b", 8)):
        f.write(f"g {gi}\n")
        for a, b, c in CUBE_F:
            f.write(f"f {a + base} {b + base} {c + base}\n")
out = path("crossing_tet.inp")
rc, _, err = run("gm-tet", path("crossing.obj"), "-o", out)
check("self-intersecting: exit 3 and the surfaces named", rc == 3 and "intersects surface" in err and "'a'" in err,
      f"rc={rc} {err}")
check("self-intersecting, never intersected: the advice is gm-intersect", "run gm-intersect on them first" in err, err)
check("self-intersecting: no output", no_output(out))
for bad, msg in ((["--radius-edge", "0.5"], "radius_edge"), (["--min-dihedral-deg", "80"], "min_dihedral_deg"),
                 (["--engine", "foo"], "engine"), (["--optimise-level", "11"], "optimise_level")):
    rc, _, err = run("gm-tet", cube, "-o", path("x.inp"), *bad)
    check(f"bad parameter {bad}: exit 2", rc == 2 and msg in err, f"rc={rc} {err}")
with open(path("bad_materials.json"), "w") as f:
    json.dump({"nowhere": {"density": 1}}, f)
rc, _, err = run("gm-tet", cube, "-o", path("x.inp"), "--materials", path("bad_materials.json"))
check("unknown region in the material table: exit 2", rc == 2 and "no region is called 'nowhere'" in err, err)
with open(path("density_only.json"), "w") as f:
    json.dump({"default": {"density": 2400}}, f)
rc, _, err = run("gm-tet", cube, "-o", path("x.inp"), "--materials", path("density_only.json"))
check("a material with a density only: exit 2, the elastic constants asked for, nothing written",
      rc == 2 and "youngs_modulus" in err and not os.path.exists(path("x.inp")), (rc, err))
# Determinism.
rc1, _, _ = run("gm-tet", path("A1_surface.inp"), "-o", path("det1.inp"), "-q")
rc2, _, _ = run("gm-tet", path("A1_surface.inp"), "-o", path("det2.inp"), "-q")
check("deterministic output", rc1 == 0 and rc2 == 0 and open(path("det1.inp"), "rb").read() == open(path("det2.inp"), "rb").read())
# (hxt: check_hxt_reproducible.)

print(f"{passed} passed, {failed} failed, {skipped} skipped")
if not args.keep:
    shutil.rmtree(tmp, ignore_errors=True)
sys.exit(1 if failed else 0)
