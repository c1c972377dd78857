#!/usr/bin/python3
"""gm-view: pictures of small generated models checked by their pixels.

The PNGs are decoded here (zlib and the five PNG filters, from the PNG specification), never by
geomesh. Where the colours are is predicted from the geometry and the report's view area and
scale: two squares side by side in map view come out as two runs of their legend colours with
the background between in the right proportions; lighting only darkens; edges and curves add
dark pixels; a cut through a two-layer tet mesh, seen level from the side, shows the upper
region's colour above the lower one's, in the order the tets' own depths give (read by meshio).
Bad input (unknown colouring, a cut plane missing the model, an unknown surface, an unwritable
path) gets a clear error and leaves no file."""
import json
import os
import struct
import sys
import xml.etree.ElementTree as ET
import zlib

sys.path.insert(0, os.path.dirname(__file__))
from harness import Harness  # noqa: E402

H = Harness("view")
path = H.path
BG = (255, 255, 255)


def read_png(name):
    """(width, height, rows of (r, g, b)) of an 8-bit RGB PNG."""
    with open(name, "rb") as f:
        data = f.read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG signature"
    pos, idat, w = 8, b"", None
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos:pos + 4])
        kind = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + n]
        (crc,) = struct.unpack(">I", data[pos + 8 + n:pos + 12 + n])
        assert zlib.crc32(kind + body) & 0xFFFFFFFF == crc, f"bad CRC in {kind}"
        if kind == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and ctype == 2, "not 8-bit RGB"
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            break
        pos += 12 + n
    raw = zlib.decompress(idat)
    stride, bpp = w * 3, 3
    rows, prev, at = [], bytearray(stride), 0
    for _ in range(h):
        ftype, line = raw[at], bytearray(raw[at + 1:at + 1 + stride])
        at += 1 + stride
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if ftype == 1:
                line[i] = (line[i] + a) & 255
            elif ftype == 2:
                line[i] = (line[i] + b) & 255
            elif ftype == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif ftype == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append([tuple(line[3 * x:3 * x + 3]) for x in range(w)])
        prev = line
    return w, h, rows


def tsurf(name, pts, tris, kind="top"):
    with open(path(name + ".ts"), "w") as f:
        f.write(f"GOCAD TSurf 1\nHEADER {{\nname: {name}\n}}\nGEOLOGICAL_TYPE {kind}\nTFACE\n")
        for i, p in enumerate(pts):
            f.write("VRTX %d %.6f %.6f %.6f\n" % (i + 1, *p))
        for t in tris:
            f.write("TRGL %d %d %d\n" % (t[0] + 1, t[1] + 1, t[2] + 1))
        f.write("END\n")
    return path(name + ".ts")


def square(name, x0, x1, y0, y1, z, n=4):
    pts, tris = [], []
    for j in range(n + 1):
        for i in range(n + 1):
            pts.append((x0 + (x1 - x0) * i / n, y0 + (y1 - y0) * j / n, z))
    for j in range(n):
        for i in range(n):
            a = j * (n + 1) + i
            tris += [(a, a + 1, a + n + 2), (a, a + n + 2, a + n + 1)]
    return tsurf(name, pts, tris)


def view(args, out, report=None):
    rep = report or out + ".json"
    rc, _, err = H.run("gm-view", *args, "-o", out, "--report", rep, "-q")
    j = json.load(open(rep)) if rc == 0 and os.path.exists(rep) else None
    return rc, err, j


def runs(row, tol=0):
    """Runs of equal colour along a row: [(colour, start, length)]."""
    out = []
    for x, c in enumerate(row):
        if out and max(abs(a - b) for a, b in zip(out[-1][0], c)) <= tol:
            out[-1][2] += 1
        else:
            out.append([c, x, 1])
    return out


def main():
    a = square("A", 0, 1000, 0, 1000, 0.0)
    b = square("B", 1200, 2200, 0, 1000, 0.0)
    size = "360,260"

    # Map view, flat colours: A then the gap then B along the middle row, in proportion.
    rc, err, j = view([a, b, "--view", "0,90", "--no-lighting", "--no-curves", "--size", size], path("map.png"))
    if H.check("map view runs", rc == 0, err):
        w, h, rows = read_png(path("map.png"))
        H.check("size", (w, h) == (360, 260), (w, h))
        legend = {e["name"]: tuple(e["rgb"]) for e in j["legend"]}
        H.check("legend names the surfaces", set(legend) == {"A", "B"}, legend)
        vw, vh = j["view_area"]
        mid = rows[vh // 2][:vw]
        seq = [r for r in runs(mid) if r[2] > 1]
        colours = [tuple(r[0]) for r in seq]
        H.check("background, A, background, B, background",
                colours == [BG, legend["A"], BG, legend["B"], BG], colours)
        if len(seq) == 5:
            ppu = j["pixels_per_unit"]
            H.check("A is 1000 m wide", abs(seq[1][2] - 1000 * ppu) <= 2, (seq[1][2], 1000 * ppu))
            H.check("the gap is 200 m", abs(seq[2][2] - 200 * ppu) <= 2, (seq[2][2], 200 * ppu))
            H.check("B is 1000 m wide", abs(seq[3][2] - 1000 * ppu) <= 2, (seq[3][2], 1000 * ppu))
            H.check("centred", abs(seq[0][2] - seq[4][2]) <= 2, (seq[0][2], seq[4][2]))
        # Above and below the squares (north and south of them) only background.
        top = rows[max(0, vh // 2 - int(500 * j["pixels_per_unit"]) - 4)][:vw]
        H.check("background beyond the model", all(c == BG for c in top), set(top))
        H.check("text drawn", j["text"] is True)

        # Lighting only darkens each surface's colour (same hue, factor in [0.35, 1]).
        rc, err, jl = view([a, b, "--view", "0,60", "--no-curves", "--size", size], path("lit.png"))
        if H.check("lit view runs", rc == 0, err):
            _, _, lit = read_png(path("lit.png"))
            row = lit[jl["view_area"][1] // 2][:jl["view_area"][0]]
            shades = [c for c in row if c != BG]
            ok = True
            for c in shades:
                best = min(legend.values(), key=lambda l: sum(abs(c[k] / max(l[k], 1) - c[0] / max(l[0], 1)) for k in range(3)))
                f = [c[k] / best[k] for k in range(3) if best[k] > 40]
                ok = ok and all(0.33 <= x <= 1.01 for x in f) and max(f) - min(f) < 0.05
            H.check("lighting darkens the palette colour", shades and ok, shades[:5])

        # Edges: dark pixels inside A (0.45 of its colour), none without --edges.
        rc, err, je = view([a, b, "--view", "0,90", "--no-lighting", "--no-curves", "--edges", "--size", size], path("edges.png"))
        if H.check("edges view runs", rc == 0, err):
            _, _, ed = read_png(path("edges.png"))
            dark = tuple(round(v * 0.45) for v in legend["A"])
            n_dark = sum(1 for r in ed[:vh] for c in r[:vw] if max(abs(c[k] - dark[k]) for k in range(3)) <= 1)
            n_plain = sum(1 for r in rows[:vh] for c in r[:vw] if max(abs(c[k] - dark[k]) for k in range(3)) <= 1)
            H.check("edges drawn", n_dark > 4 * vw // 10 and n_plain == 0, (n_dark, n_plain))

        # --surfaces B: only B's run is left in the middle row.
        rc, err, jsel = view([a, b, "--surfaces", "B", "--view", "0,90", "--no-lighting", "--no-curves",
                              "--size", size], path("sel.png"))
        if H.check("--surfaces runs", rc == 0, err):
            _, _, sel = read_png(path("sel.png"))
            vw2, vh2 = jsel["view_area"]
            cols = {c for c in sel[vh2 // 2][:vw2]}
            H.check("--surfaces B draws B only", legend["B"] in cols and legend["A"] not in cols and
                    [e["name"] for e in jsel["legend"]] == ["B"], cols)

    # A two-layer model in a box, tetrahedralised; the cut at x = 500 seen from the west, level.
    pts, tris = [], []
    n = 8
    for jj in range(n + 1):
        for ii in range(n + 1):
            x, y = -100 + 1200 * ii / n, -100 + 1200 * jj / n
            pts.append((x, y, -400 + 30 * ((x + y) / 2400.0)))
    for jj in range(n):
        for ii in range(n):
            q = jj * (n + 1) + ii
            tris += [(q, q + 1, q + n + 2), (q, q + n + 2, q + n + 1)]
    hz = tsurf("H", pts, tris)
    box = "0,0,-1000,1000,1000,0"
    rc, _, err = H.run("gm-intersect", hz, "--box", box, "-o", path("model.inp"), "-q")
    ok = H.check("gm-intersect", rc == 0, err)
    rc, _, err = H.run("gm-remesh", path("model.inp"), "--spacing", "150", "-o", path("rem.inp"), "-q") if ok else (1, b"", "")
    ok = ok and H.check("gm-remesh", rc == 0, err)
    rc, _, err = H.run("gm-tet", path("rem.inp"), "-o", path("tet.inp"), "-q") if ok else (1, b"", "")
    ok = ok and H.check("gm-tet", rc == 0, err)
    if ok:
        import meshio
        import numpy as np
        m = meshio.read(path("tet.inp"))
        zs = {}
        for name, sets in m.cell_sets.items():
            cells = [np.asarray(s) for s in sets if s is not None and len(s)]
            if not cells:
                continue
            idx = np.concatenate(cells)
            tet = m.cells_dict["tetra"][idx]
            zs[name] = m.points[tet][:, :, 2].mean()
        rc, err, jc = view([path("tet.inp"), "--cut", "X=500", "--view", "90,0", "--color", "region",
                            "--no-lighting", "--size", "300,300"], path("cut.png"))
        if H.check("cut view runs", rc == 0, err):
            legend = {tuple(e["rgb"]): e["name"] for e in jc["legend"]}
            H.check("two regions in the legend", len(legend) == 2, jc["legend"])
            H.check("tets crossed", jc["tets_cut"] > 0, jc["tets_cut"])
            _, _, cut = read_png(path("cut.png"))
            vw, vh = jc["view_area"]
            col = [cut[y][vw // 2] for y in range(vh)]
            order = [legend[tuple(r[0])] for r in runs(col) if tuple(r[0]) in legend and r[2] > 3]
            seen = [o for i, o in enumerate(order) if i == 0 or order[i - 1] != o]
            expect = sorted((k for k in zs if k in legend.values()), key=lambda k: -zs[k])
            H.check("the cut shows the regions top to bottom", seen == expect, (seen, expect, zs))
            # Tets drawn whole: the cut's width (the crossed tets stick out of the plane)
            # covers the box's 1000 m in y seen from the west.
            row = [cut[vh // 2][x] for x in range(vw)]
            filled = sum(1 for c in row if c != BG)
            H.check("the box's width is covered", filled >= 1000 * jc["pixels_per_unit"] - 2,
                    (filled, 1000 * jc["pixels_per_unit"]))
        # Quality of the tets on the colour bar's fixed range; SVG of the same view parses.
        rc, err, jq = view([path("tet.inp"), "--cut", "Y=500", "--color", "quality", "--size", "300,240"], path("q.png"))
        if H.check("quality cut runs", rc == 0, err):
            H.check("colour bar: minimum dihedral 0..70.53 deg",
                    jq["field"]["name"] == "minimum dihedral angle" and jq["field"]["unit"] == "deg"
                    and jq["field"]["max"] == 70.53, jq.get("field"))
        rc, err, js = view([path("rem.inp"), "--color", "region", "--edges", "--size", "300,240"], path("rem.svg"))
        if H.check("SVG runs", rc == 0, err):
            root = ET.parse(path("rem.svg")).getroot()
            polys = root.findall(".//{http://www.w3.org/2000/svg}polygon")
            H.check("one polygon per triangle drawn", len(polys) == js["triangles"], (len(polys), js["triangles"]))
            H.check("curves in the SVG", js["curve_edges"] > 0 and
                    len(root.findall(".//{http://www.w3.org/2000/svg}line")) >= js["curve_edges"], js["curve_edges"])
        # Curves drawn in ink on the remeshed model; none without --curves.
        ink = (20, 20, 20)
        counts = []
        for flag in ("--curves", "--no-curves"):
            rc, err, jv = view([path("rem.inp"), flag, "--no-lighting", "--size", "300,240"], path("curves.png"))
            if rc == 0:
                _, _, im = read_png(path("curves.png"))
                vw, vh = jv["view_area"]
                counts.append(sum(1 for r in im[:vh * 3 // 4] for c in r[:vw] if c == ink))
        H.check("curves drawn on top", len(counts) == 2 and counts[0] > 50 and counts[1] == 0, counts)
        # Deviation from a copy shifted up by 10 m: every node 10 m away.
        lines = open(path("rem.inp")).read().split("\n")
        out, in_nodes = [], False
        for ln in lines:
            if ln.startswith("*"):
                in_nodes = ln.upper().split(",")[0].strip() == "*NODE"
            elif in_nodes and ln.strip():
                parts = ln.split(",")
                parts[3] = "%.9g" % (float(parts[3]) + 10.0)
                ln = ",".join(parts)
            out.append(ln)
        open(path("shifted.inp"), "w").write("\n".join(out))
        rc, err, jd = view([path("rem.inp"), "--color", "deviation", "--reference", path("shifted.inp"),
                            "--size", "300,240"], path("dev.png"))
        if H.check("deviation runs", rc == 0, err):
            H.check("deviation range 0..10 m", abs(jd["field"]["max"] - 10.0) < 1e-6 and jd["field"]["unit"] == "m",
                    jd["field"])
        # Patches in the legend; spacing against H on its fixed range; vertical exaggeration.
        rc, err, jp = view([path("rem.inp"), "--color", "patch", "--size", "300,240"], path("patch.png"))
        H.check("patch legend", rc == 0 and len(jp["legend"]) >= 7 and all(":" in e["name"] for e in jp["legend"]),
                jp and jp["legend"])
        rc, err, jh = view([path("rem.inp"), "--color", "spacing", "--spacing", "150", "--size", "300,240"],
                           path("spacing.png"))
        H.check("spacing / H on 0.5..2", rc == 0 and jh["field"]["min"] == 0.5 and jh["field"]["max"] == 2.0
                and jh["field"]["unit"] == "", jh and jh.get("field"))
        boxes = []
        for ve in ("1", "3"):
            rc, err, jv = view([path("rem.inp"), "--vertical-exaggeration", ve, "--size", "300,240"], path("ve.png"))
            if rc == 0:
                boxes.append(jv["box"])
        H.check("vertical exaggeration 3 triples the drawn height", len(boxes) == 2 and
                abs((boxes[1][5] - boxes[1][2]) - 3 * (boxes[0][5] - boxes[0][2])) < 1e-6 and
                boxes[1][3] - boxes[1][0] == boxes[0][3] - boxes[0][0], boxes)
        # A tet mesh with no cut: its boundary, coloured by region.
        rc, err, jb = view([path("tet.inp"), "--size", "300,240"], path("boundary.png"))
        H.check("tet mesh boundary drawn", rc == 0 and jb["boundary_faces"] > 0, err)

    # Pipes: a model on stdin, the picture on stdout.
    import subprocess
    with open(a, "rb") as f:
        p = subprocess.run([os.path.join(H.bin, "gm-view"), "-", "--input-format", "ts", "-o", "-", "--format", "png",
                            "--size", "200,150", "-q"], stdin=f, capture_output=True, timeout=60)
    H.check("stdin to stdout PNG", p.returncode == 0 and p.stdout[:8] == b"\x89PNG\r\n\x1a\n" and
            not os.path.exists("-"), (p.returncode, p.stderr[-200:]))
    p = subprocess.run([os.path.join(H.bin, "gm-view"), a, "-o", "-", "--format", "svg", "--size", "200,150", "-q"],
                       capture_output=True, timeout=60)
    H.check("SVG on stdout", p.returncode == 0 and p.stdout.startswith(b"<svg"), p.stderr[-200:])

    # Bad input: clear error, nothing written.
    for name, args, code, words in [
        ("unknown colouring", [a, "--color", "rainbow"], 2, "rainbow"),
        ("cut plane missing the model", [a, "--cut", "X=5000"], 3, "misses the model"),
        ("unknown surface", [a, "--surfaces", "nope"], 3, "nope"),
        ("deviation without a reference", [a, "--color", "deviation"], 2, "--reference"),
        ("bad size", [a, "--size", "10,abc"], 2, "--size"),
        ("bad view", [a, "--view", "30"], 2, "--view"),
        ("picture format", [a, "-o", path("x.jpg")], 2, ".png or .svg"),
    ]:
        out = path("bad.png")
        argv = args if "-o" in args else args + ["-o", out]
        rc, _, err = H.run("gm-view", *argv)
        H.check(name, rc == code and words in err and not os.path.exists(out) and not os.path.exists(path("x.jpg")),
                (rc, err))
    rc, _, err = H.run("gm-view", a, "-o", "/nonexistent/dir/x.png")
    H.check("unwritable path", rc != 0 and "/nonexistent/dir/x.png" in err, (rc, err))
    left = [f for f in os.listdir(H.tmp) if f.startswith("bad") or ".tmp" in f]
    H.check("no partial files", not left, left)
    H.finish()


if __name__ == "__main__":
    main()
