#!/usr/bin/env python3
"""Tool tests: exit codes and messages of the gm-* tools on bad input and bad parameters, no
partial output, pipes, determinism, and the files read back by real clients (meshio, gmsh).

Run by CTest with Debian's /usr/bin/python3 (meshio is a Debian package)."""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile

ap = argparse.ArgumentParser()
ap.add_argument("--bin", required=True)
ap.add_argument("--source", required=True)
args = ap.parse_args()
BIN = args.bin
DATA = os.environ.get("GEOMESH_SHARED_DATA", os.path.join(args.source, "..", "shared", "data"))
tmp = tempfile.mkdtemp(prefix="geomesh_cli_")
passed = failed = skipped = 0


def run(tool, *argv, stdin=None):
    p = subprocess.run([os.path.join(BIN, tool), *argv], input=stdin, capture_output=True,
                       timeout=300)
    return p.returncode, p.stdout, p.stderr.decode(errors="replace")


def check(name, cond, detail=""):
    global passed, failed
    if cond:
        passed += 1
    else:
        failed += 1
        print(f"FAIL {name}: {detail}")


def write(name, text, mode="w"):
    path = os.path.join(tmp, name)
    with open(path, mode) as f:
        f.write(text)
    return path


# --- Malformed input: exit 3, the message names the file (and line), no output left. ---------
TRI = "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1, 0\n"
bad = [
    # name, content, message fragment
    ("missing.inp", None, "cannot open"),
    ("empty.inp", "", "not an Abaqus input file"),
    ("undef_node.inp", TRI + "*ELEMENT, TYPE=S3, ELSET=A\n1, 1, 2, 9\n", ":6: element 1 refers to undefined node 9"),
    ("nan.inp", "*NODE\n1, nan, 0, 0\n", ":2: coordinate is not finite"),
    ("inf.inp", "*NODE\n1, 1e999, 0, 0\n", ":2: coordinate out of range"),
    ("unknown_type.inp", TRI + "*ELEMENT, TYPE=B31, ELSET=A\n1, 1, 2\n", ":5: unsupported element type 'B31'"),
    ("no_type.inp", TRI + "*ELEMENT, ELSET=A\n1, 1, 2, 3\n", ":5: *ELEMENT without TYPE"),
    ("short_elem.inp", TRI + "*ELEMENT, TYPE=S3\n1, 1, 2\n", ":6: element needs 4 values"),
    ("dup_node.inp", "*NODE\n1, 0, 0, 0\n1, 1, 0, 0\n", ":3: node 1 defined twice"),
    ("text_coord.inp", "*NODE\n1, 0, abc, 0\n", ":2: expected a number for coordinate, found 'abc'"),
    ("truncated_elem.inp", TRI + "*ELEMENT, TYPE=S3\n1, 1, 2,\n", "ends in the middle of an element"),
    ("data_first.inp", "1, 0, 0, 0\n", ":1: data before the first keyword"),
    ("huge_generate.inp", TRI + "*ELEMENT, TYPE=S3\n1, 1, 2, 3\n*ELSET, ELSET=X, GENERATE\n1, 999999999999, 1\n", "GENERATE range too large"),
    ("bad_obj_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", ":4: vertex index 4 out of range"),
    ("bad_obj_coord.obj", "v 0 0 x\n", ":1: expected a number for z"),
    ("bad_obj_stmt.obj", "v 0 0 0\nfoo 1 2\n", ":2: unknown OBJ statement 'foo'"),
    ("short_face.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n", ":3: a face needs at least 3 vertices"),
    ("empty.obj", "# nothing\n", "not an OBJ file"),
    ("bad_off.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n", "unexpected end of file"),
    ("bad_off_index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n", ":6: vertex index 5 out of range"),
    ("not_off.off", "PLY\n", "not an OFF file"),
    ("huge_off.off", "OFF\n99999999999 1 0\n0 0 0\n", "unexpected end of file"),
    ("bad_stl.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid x\n", ":6: a facet needs exactly 3 vertices"),
    ("open_stl.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n", "no endsolid"),
    ("ply_magic.ply", "plx\n", "not a PLY file"),
    ("ply_header.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n", "without end_header"),
    ("ply_type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty quux x\nend_header\n", ":4: unknown PLY type 'quux'"),
    ("ply_index.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
     "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "vertex index 7 out of range"),
    ("ts_trgl.ts", "GOCAD TSurf 1\nHEADER {\nname:x\n}\nTFACE\nVRTX 1 0 0 0\nVRTX 2 1 0 0\nVRTX 3 0 1 0\nTRGL 1 2 9\nEND\n", ":9:"),
    ("ts_truncated.ts", "GOCAD TSurf 1\nHEADER {\nname:x\n}\nTFACE\nVRTX 1 0 0 0\n", "x"),
    ("ts_nan.ts", "GOCAD TSurf 1\nTFACE\nVRTX 1 0 nan 0\nEND\n", ":3:"),
    ("not_gocad.ts", "hello\n", "not a GOCAD file"),
    ("binary.inp", "*NODE\n1, 0\x00, 0, 0\n", "NUL byte"),
    ("huge_coord.obj", "v 1e308 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "point 1 has X = "),
    ("huge_coord.ts", "GOCAD TSurf 1\nTFACE\nVRTX 1 0 0 0\nVRTX 2 1 0 -3e14\nVRTX 3 0 1 0\nTRGL 1 2 3\nEND\n",
     "beyond 1e12"),
    ("ply_surface_id.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
     "element face 1\nproperty list uchar int vertex_indices\nproperty double surface_id\nend_header\n"
     "0 0 0\n1 0 0\n0 1 0\n3 0 1 2 2e109\n", "face 1: surface_id 2e+109 is not a whole number"),
    ("stl_endsolid_in_loop.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
     "endsolid x\nendloop\n", ":7: 'endsolid' inside a facet's loop"),
    ("coincident.obj", "v 5 5 5\nv 5 5 5\nv 5 5 5\nv 5 5 5\nf 1 2 3\nf 1 3 4\n", "all 4 points of the triangles coincide"),
]
for name, content, fragment in bad:
    path = os.path.join(tmp, name)
    if content is not None:
        write(name, content)
    out = os.path.join(tmp, "out_" + name + ".inp")
    rc, _, err = run("gm-convert", path, "-o", out)
    check(f"bad input {name}: exit 3", rc == 3, f"rc={rc} err={err.strip()}")
    check(f"bad input {name}: names the file", os.path.basename(path) in err, err.strip())
    check(f"bad input {name}: message", fragment in err, f"expected '{fragment}' in: {err.strip()}")
    check(f"bad input {name}: no output", not os.path.exists(out), out)
leftovers = [f for f in os.listdir(tmp) if ".tmp." in f]
check("no temporary files left", not leftovers, str(leftovers))

# A line longer than the readers' bound (64 MiB): refused at the bound, not read whole.
write("long_line.obj", "v 0 0 0\n# " + "x" * (65 << 20) + "\n")
rc, _, err = run("gm-convert", os.path.join(tmp, "long_line.obj"), "-o", os.path.join(tmp, "long_line.off"))
check("line over 64 MiB: exit 3 at line 2", rc == 3 and "long_line.obj:2: line longer than 64 MiB" in err, err)
check("line over 64 MiB: no output", not os.path.exists(os.path.join(tmp, "long_line.off")))
os.remove(os.path.join(tmp, "long_line.obj"))

# Binary STL whose header announces more triangles than the file holds.
stl = bytearray(84)
stl[80:84] = (1000000).to_bytes(4, "little")
write("huge.stl", bytes(stl), "wb")
rc, _, err = run("gm-convert", os.path.join(tmp, "huge.stl"), "-o", os.path.join(tmp, "huge.inp"))
check("binary STL with absurd count: exit 3", rc == 3 and "announces 1000000 triangles" in err, err)

# --- Defects that real data has: repaired with a warning, refused with --strict. -------------
dup = write("dup.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\nf 3 2 1\nf 1 1 2\n")
rc, _, err = run("gm-convert", dup, "-o", os.path.join(tmp, "dup.inp"), "--report", os.path.join(tmp, "dup.json"))
check("defects repaired: exit 0", rc == 0, err)
check("defects repaired: warnings name them", "dup.obj:7" in err and "dup.obj:8" in err, err)
rep = json.load(open(os.path.join(tmp, "dup.json")))
check("defects counted in the report", rep["repairs"]["duplicate_triangles"] == 1 and rep["repairs"]["degenerate_triangles"] == 1, str(rep["repairs"]))
rc, _, err = run("gm-convert", dup, "-o", os.path.join(tmp, "dup_strict.inp"), "--strict")
check("--strict refuses defects: exit 3", rc == 3 and "--strict" in err, err)
check("--strict: no output", not os.path.exists(os.path.join(tmp, "dup_strict.inp")))

# --- Usage errors: exit 2. --------------------------------------------------------------------
good = write("good.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n")
cfg_bad = write("bad.json", '{"no_such_key": 1}')
cfg_broken = write("broken.json", "{not json")
for name, argv, tool in [
    ("no arguments", [], "gm-convert"),
    ("unknown option", [good, "-o", "x.inp", "--frobnicate"], "gm-convert"),
    ("unknown config key", [good, "-o", os.path.join(tmp, "x.inp"), "--config", cfg_bad], "gm-convert"),
    ("broken config", [good, "-o", os.path.join(tmp, "x.inp"), "--config", cfg_broken], "gm-convert"),
    ("stdin without --format", ["-", "-o", os.path.join(tmp, "x.inp")], "gm-convert"),
    ("unknown output extension", [good, "-o", os.path.join(tmp, "x.dxf")], "gm-convert"),
    ("negative spacing", [good, "--spacing", "-1"], "gm-quality"),
    ("missing config file", [good, "--config", os.path.join(tmp, "nope.json")], "gm-quality"),
]:
    rc, _, err = run(tool, *argv)
    check(f"usage error '{name}': exit 2", rc == 2, f"rc={rc} err={err.strip()}")
    check(f"usage error '{name}': message", len(err.strip()) > 0)
check("unknown config key named", "no_such_key" in run("gm-convert", good, "-o", "x.inp", "--config", cfg_bad)[2])

# --print-config shows the effective options, with config < flags.
cfg = write("cfg.json", '{"spacing": 2.5, "self_intersections": false}')
rc, out, err = run("gm-quality", good, "--config", cfg, "--spacing", "3", "--print-config")
pc = json.loads(out)
check("--print-config", rc == 0 and pc["spacing"] == 3.0 and pc["self_intersections"] is False, out.decode())

# --- Pipes, determinism, round trips. ---------------------------------------------------------
a2 = os.path.join(DATA, "ringmesh-models", "modelA2.ml")
if os.path.exists(a2):
    inp1 = os.path.join(tmp, "a2.inp")
    rc, _, err = run("gm-convert", a2, "-o", inp1, "-q")
    check("A2 to inp", rc == 0, err)
    data = open(inp1, "rb").read()
    rc, out, err = run("gm-convert", "-", "--format", "inp", "-o", "-", stdin=data)
    check("pipe: inp stdin -> stdout", rc == 0 and out == data, err)
    rc2, q, err = run("gm-quality", "-", "--format", "inp", "--no-self-intersections", stdin=out)
    qj = json.loads(q) if rc2 == 0 else {}
    check("pipe into gm-quality", rc2 == 0 and qj.get("regions") == 13 and qj["overall"]["triangles"] == 16346, err)
    inp2 = os.path.join(tmp, "a2_again.inp")
    run("gm-convert", a2, "-o", inp2, "-q")
    check("deterministic output", open(inp2, "rb").read() == data)
    for fmt in ["obj", "ts", "ml"]:
        mid = os.path.join(tmp, "a2_rt." + fmt)
        back = os.path.join(tmp, "a2_rt_" + fmt + ".inp")
        run("gm-convert", inp1, "-o", mid, "-q")
        rc, _, err = run("gm-convert", mid, "-o", back, "-q")
        same = rc == 0 and open(back, "rb").read() == data
        if fmt in ("ts", "ml"):  # GOCAD lists vertices per surface: compare the figures
            q1 = json.loads(run("gm-quality", inp1, "--no-self-intersections")[1])
            q2 = json.loads(run("gm-quality", back, "--no-self-intersections")[1]) if rc == 0 else {}
            same = rc == 0 and q1["overall"]["edges"] == q2["overall"]["edges"] \
                and q1["overall"]["min_angle_deg"] == q2["overall"]["min_angle_deg"] \
                and (fmt == "ts" or q1["regions"] == q2["regions"])  # .ts has no regions
        check(f"inp -> {fmt} -> inp keeps everything", same, err)
    # Idempotence: a second conversion of the output is byte-identical.
    rc, _, _ = run("gm-convert", inp2, "-o", os.path.join(tmp, "a2_3.inp"), "-q")
    check("idempotent inp -> inp", open(os.path.join(tmp, "a2_3.inp"), "rb").read() == data)

    # --- Real clients: meshio reads .inp/.vtu/.msh, gmsh reads .msh. ---------------------------
    for fmt in ["vtu", "msh"]:
        run("gm-convert", a2, "-o", os.path.join(tmp, "a2." + fmt), "-q")
    try:
        import meshio
        for fmt in ["inp", "vtu", "msh"]:
            m = meshio.read(os.path.join(tmp, "a2." + fmt))
            ntri = sum(len(c.data) for c in m.cells if c.type == "triangle")
            check(f"meshio reads .{fmt}", len(m.points) == 6530 and ntri == 16346, f"{len(m.points)} {ntri}")
        m = meshio.read(os.path.join(tmp, "a2.vtu"))
        check("meshio sees surface_id cell data", "surface_id" in m.cell_data)
    except ImportError:
        skipped += 1
        print("SKIP meshio not installed (python3-meshio)")
    if shutil.which("gmsh"):
        out_msh = os.path.join(tmp, "gmsh_out.msh")
        p = subprocess.run(["gmsh", os.path.join(tmp, "a2.msh"), "-0", "-format", "msh41", "-o", out_msh],
                           capture_output=True, timeout=120)
        text = open(out_msh).read() if os.path.exists(out_msh) else ""
        check("gmsh reads .msh", p.returncode == 0 and "$Elements" in text and "Error" not in p.stdout.decode(), p.stdout.decode()[-500:])
        check("gmsh keeps the physical names", '"f1_model3_0"' in text)
    else:
        skipped += 1
        print("SKIP gmsh not installed")
else:
    skipped += 1
    print("SKIP ../shared/data/ringmesh-models not found")

# --- gm-remesh: bad parameters (exit 2), a piped three-stage pipeline, determinism. ---------
grid_obj = ["v %d %d 0" % (i, j) for j in range(11) for i in range(11)]
faces = []
for j in range(10):
    for i in range(10):
        a = j * 11 + i + 1
        faces += ["f %d %d %d" % (a, a + 1, a + 12), "f %d %d %d" % (a, a + 12, a + 11)]
plate = write("plate.obj", "\n".join(grid_obj + faces) + "\n")
bad_cfg = write("remesh_bad.json", '{"spacing": 1, "no_such_key": 3}')
for name, argv in [
    ("negative spacing", [plate, "-o", os.path.join(tmp, "r.inp"), "--spacing", "-2"]),
    ("no spacing at all", [plate, "-o", os.path.join(tmp, "r.inp")]),
    ("min > max", [plate, "-o", os.path.join(tmp, "r.inp"), "--spacing", "1", "--curvature-tolerance", "0.1", "--min-spacing", "3", "--max-spacing", "2"]),
    ("unknown config key", [plate, "-o", os.path.join(tmp, "r.inp"), "--config", bad_cfg]),
    ("bad relaxation", [plate, "-o", os.path.join(tmp, "r.inp"), "--spacing", "1", "--relaxation", "7"]),
    ("negative thickness", [plate, "-o", os.path.join(tmp, "r.inp"), "--spacing", "1", "--thickness", "-1"]),
]:
    rc, _, err = run("gm-remesh", *argv)
    check(f"gm-remesh {name}: exit 2", rc == 2, f"rc={rc} {err.strip()}")
    check(f"gm-remesh {name}: no output", not os.path.exists(os.path.join(tmp, "r.inp")))
rc, _, err = run("gm-remesh", plate, "-o", os.path.join(tmp, "r.inp"), "--config", bad_cfg)
check("gm-remesh names the unknown key", "no_such_key" in err, err)
src_cfg = write("remesh_src.json", '{"spacing": 2.0, "sources": [{"type": "point", "a": [5, 5, 0], "spacing": 0.5, "inner_radius": 1, "outer_radius": 3}]}')
# convert | remesh | quality, all through pipes
p1 = subprocess.Popen([os.path.join(BIN, "gm-convert"), plate, "-o", "-", "--format", "inp", "-q"], stdout=subprocess.PIPE)
p2 = subprocess.Popen([os.path.join(BIN, "gm-remesh"), "-", "--format", "inp", "-o", "-", "--config", src_cfg, "-q"],
                      stdin=p1.stdout, stdout=subprocess.PIPE)
p3 = subprocess.run([os.path.join(BIN, "gm-quality"), "-", "--format", "inp"], stdin=p2.stdout, capture_output=True, timeout=300)
p2.wait()
p1.wait()
q = json.loads(p3.stdout) if p3.returncode == 0 else {}
check("pipe convert | remesh | quality", p3.returncode == 0 and p2.returncode == 0 and q["overall"]["triangles"] > 0, p3.stderr.decode())
check("source refines: more triangles than uniform 2.0", q.get("overall", {}).get("triangles", 0) > 60)
r1, r2 = os.path.join(tmp, "r1.inp"), os.path.join(tmp, "r2.inp")
run("gm-remesh", plate, "-o", r1, "--config", src_cfg, "-q")
rc, _, err = run("gm-remesh", plate, "-o", r2, "--config", src_cfg, "-q", "--report", os.path.join(tmp, "rr.json"))
check("gm-remesh deterministic", rc == 0 and open(r1, "rb").read() == open(r2, "rb").read(), err)
rr = json.load(open(os.path.join(tmp, "rr.json")))
check("gm-remesh report has timings and quality", "timings" in rr["remesh"] and "overall" in rr["quality"] and rr["params"]["spacing"] == 2.0)

# --- gm-quality on hand-checkable input. ----------------------------------------------------
sq = write("square.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4\nf 1 4 3\n")
rc, out, err = run("gm-quality", sq, "--spacing", "1", "--svg", os.path.join(tmp, "svg"))
q = json.loads(out)
o = q["overall"]
check("gm-quality: two right isosceles triangles", rc == 0 and abs(o["min_angle_deg"]["min"] - 45.0) < 1e-9, out.decode()[:300])
check("gm-quality: 5 edges, 4 open", o["edges"]["edges"] == 5 and o["edges"]["open"] == 4)
check("gm-quality: normalised lengths 1 and sqrt 2 in band", o["edge_length"]["share_in_band"] == 1.0, str(o["edge_length"]))
check("gm-quality: svg figures", all(os.path.exists(os.path.join(tmp, "svg", f)) for f in ["edge_length.svg", "node_ratio.svg", "min_angle.svg"]))
# --reference: the same square with its corner (1, 1) raised by 0.3: the largest deviation is
# at that node of the reference, 0.3 above the input's plane.
sq_up = write("square_up.obj", "o square\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0.3\nf 1 2 4\nf 1 4 3\n")
rc, out, err = run("gm-quality", sq, "--reference", sq_up)
q = json.loads(out) if rc == 0 else {}
at = q.get("hausdorff_at", {})
check("gm-quality --reference: Hausdorff distance and where it is",
      rc == 0 and abs(q["hausdorff"] - 0.3) < 1e-9 and at.get("on") == "reference"
      and all(abs(a - b) < 1e-9 for a, b in zip(at.get("point", []), [1, 1, 0.3])), str(out[:400]) + str(err))

# A notch in the reference's border: the largest distance lies on the input's edge, at (5, 0),
# 3/sqrt(10) from the notch's sides, where no node or centroid is: found by the dense sampling
# (within 2%; nodes and centroids alone see 0, to rounding).
plate = write("plate.obj", "v 0 0 0\nv 10 0 0\nv 10 10 0\nv 0 10 0\nf 1 2 3\nf 1 3 4\n")
notch = write("notch.obj", "v 0 0 0\nv 4 0 0\nv 5 3 0\nv 6 0 0\nv 10 0 0\nv 10 10 0\nv 0 10 0\n"
              "f 1 2 3\nf 3 4 5\nf 3 5 6\nf 1 3 6\nf 1 6 7\n")
want = 3.0 / 10 ** 0.5
rc, out, err = run("gm-quality", plate, "--reference", notch, "--no-self-intersections")
rc0, out0, _ = run("gm-quality", plate, "--reference", notch, "--no-self-intersections", "--sample-density", "0")
d, d0 = (json.loads(out)["hausdorff"] if rc == 0 else -1), (json.loads(out0)["hausdorff"] if rc0 == 0 else -1)
check("gm-quality --reference samples faces and edges: the notch's 0.9487 within 2% (0 at nodes and centroids)",
      abs(d - want) <= 0.02 * want and 0.0 <= d0 <= 1e-12, (d, d0))
# The refinement bounds it: the largest distance lies in [hausdorff, hausdorff_upper], within 1%,
# even when the grid is too coarse to see the notch (density 1: a step of the median edge).
for density in ("4", "1"):
    rc, out, err = run("gm-quality", plate, "--reference", notch, "--no-self-intersections",
                       "--sample-density", density)
    q = json.loads(out) if rc == 0 else {}
    lo, hi = q.get("hausdorff", -1), q.get("hausdorff_upper") or -1
    per = q.get("surfaces", [{}])[0].get("hausdorff_upper")
    check(f"gm-quality --reference --sample-density {density}: 0.9487 certified in [hausdorff, hausdorff_upper], within 1%",
          rc == 0 and lo <= want + 1e-12 <= hi + 2e-12 and hi <= 1.01 * lo + 1e-9 and per is not None and per >= lo,
          (lo, hi, per, err))
check("gm-quality --reference --sample-density 0: sampled, no bound (hausdorff_upper null)",
      rc0 == 0 and json.loads(out0).get("hausdorff_upper", 0) is None, out0[:200])
# Coplanar surfaces (the plate against itself cut along the other diagonal): the distance is 0
# everywhere and no relative tolerance can be met; refinement stops at 1% of the median edge
# (10), so the bound is at most 0.1.
plate2 = write("plate2.obj", "v 0 0 0\nv 10 0 0\nv 10 10 0\nv 0 10 0\nf 1 2 4\nf 2 3 4\n")
rc, out, err = run("gm-quality", plate, "--reference", plate2, "--no-self-intersections")
q = json.loads(out) if rc == 0 else {}
check("gm-quality --reference on coplanar surfaces: 0, bounded by a small upper bound",
      rc == 0 and q["hausdorff"] <= 1e-12 and 0 <= (q["hausdorff_upper"] or 1) <= 0.1, (q.get("hausdorff"), q.get("hausdorff_upper")))

shutil.rmtree(tmp, ignore_errors=True)
print(f"{passed} passed, {failed} failed, {skipped} skipped")
sys.exit(1 if failed else 0)
