#!/usr/bin/env python3
"""Take a conforming surface model apart into separate, non-conforming surfaces.

Input for the gm-intersect acceptance test: a conforming model (e.g. the RING models
modelA2.ml / modelA4.ml) is converted with gm-convert to geomesh's OBJ dialect, its bounding
box surfaces are dropped, and every other surface is written to its own file with its own copy
of its nodes, re-triangulated so that it shares no node with another surface except the nodes
of the original intersection curves and boundaries (which cannot move without opening gaps):

1. Every edge of a surface that lies on its boundary (one face in this surface) or on a curve
   shared with another surface (an edge of another surface too) is split at a parameter t drawn
   from a surface-specific seeded RNG in [0.3, 0.7], exactly on the straight segment
   (p = a + t*(b - a) in float64), and the adjacent face(s) of this surface are split in two.
   Two surfaces meeting along a curve thus get different nodes on it, and a boundary edge lying
   in a box plane keeps that coordinate exactly (b - a is 0 along it).
2. A random ~30% (--flip-fraction) of the other interior edges are flipped, where the flip is
   valid: the two triangles form a convex quad, the new edge does not exist yet, no face normal
   turns by more than --max-turn degrees, the smallest angle stays above 1 degree and above a
   quarter of the old smallest angle (no slivers, no flips at split points), and the
   surface area changes by at most --max-area-change (relative to the quad area) so that the
   geometry is kept (the area of every surface is meant to stay unchanged to 1e-9). On
   curved horizons this last condition, not the 30%, limits the number of flips.
3. New faces keep the winding of their parent face, so each surface keeps its orientation.

Nodes of the dropped box surfaces that lie within --snap-tol of a plane of the bounding box are
first snapped onto it, identically in every surface (no gap opens): in modelA2 the ymax side
of the box has nodes up to 6.3 mm inside the box (float32 noise in the data), and the box given
to gm-intersect should coincide exactly with the boundary nodes of the surfaces.

Output in OUTDIR: <name>.obj per surface (kind=fault for names starting with 'f' or containing
'fault', else kind=horizon), box.txt (XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX, the min/max of all points
of the model, repr precision), expected.json ({"regions": number of REGIONs, "surfaces": names}).
Deterministic for a given --seed.

Usage: make_apart.py MODEL.ml OUTDIR [--gm-convert PATH] [--seed N]
Needs numpy (Debian's /usr/bin/python3).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import zlib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_GM_CONVERT = os.path.join(HERE, "..", "..", "build", "bin", "gm-convert")


# --- Reading the geomesh OBJ dialect ---------------------------------------------------------

def read_obj(path):
    """Return (points (n,3) float64, surfaces [{'id','kind','name','faces'(m,3) 0-based}],
    number of region lines)."""
    points, surfaces, regions = [], [], 0
    cur = None
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                points.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("f "):
                if cur is None:
                    raise ValueError(f"{path}: face before any surface")
                idx = [int(tok.split("/")[0]) for tok in line.split()[1:]]
                if len(idx) != 3:
                    raise ValueError(f"{path}: non-triangular face: {line.strip()}")
                cur["faces"].append([i - 1 for i in idx])
            elif line.startswith("# geomesh surface"):
                kv = dict(tok.split("=", 1) for tok in line.split()[3:] if "=" in tok)
                cur = {"id": kv.get("id"), "kind": kv.get("kind", "unknown"),
                       "name": kv.get("name", f"surface_{len(surfaces)}"), "faces": []}
                surfaces.append(cur)
            elif line.startswith("# geomesh region"):
                regions += 1
    pts = np.array(points, dtype=np.float64).reshape(-1, 3)
    for s in surfaces:
        s["faces"] = np.array(s["faces"], dtype=np.int64).reshape(-1, 3)
    return pts, surfaces, regions


def is_box_surface(s):
    name = s["name"].lower()
    return s["kind"] == "boundary" or "box" in name or "boundary" in name


def output_kind(name):
    low = name.lower()
    return "fault" if low.startswith("f") or "fault" in low else "horizon"


def undirected_edges(faces):
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    e.sort(axis=1)
    return set(map(tuple, np.unique(e, axis=0).tolist()))


# --- Re-triangulation of one surface ---------------------------------------------------------

class Surface:
    """A triangulated surface with mutable faces and a directed-edge -> face map."""

    def __init__(self, pts, faces):
        self.pts = [p for p in pts]            # list of float64 (3,) arrays
        self.faces = [list(f) for f in faces]  # each [a, b, c], counter-clockwise
        self.dedge = {}
        for fi, f in enumerate(self.faces):
            self._link(fi)

    def _link(self, fi):
        a, b, c = self.faces[fi]
        for e in ((a, b), (b, c), (c, a)):
            if e in self.dedge:
                raise ValueError(f"directed edge {e} used twice: not an oriented manifold")
            self.dedge[e] = fi

    def _unlink(self, fi):
        a, b, c = self.faces[fi]
        for e in ((a, b), (b, c), (c, a)):
            del self.dedge[e]

    def _set_face(self, fi, tri):
        self._unlink(fi)
        self.faces[fi] = list(tri)
        self._link(fi)

    def _add_face(self, tri):
        self.faces.append(list(tri))
        self._link(len(self.faces) - 1)

    @staticmethod
    def _rotate(tri, a, b):
        """tri rotated so that it reads (a, b, c)."""
        i = tri.index(a)
        r = tri[i:] + tri[:i]
        assert r[1] == b
        return r

    def split(self, a, b, t):
        """Split edge {a,b} at a + t*(b-a); return the new node. Both adjacent faces are split,
        each into two faces with the parent's winding."""
        pa, pb = self.pts[a], self.pts[b]
        p = len(self.pts)
        self.pts.append(pa + t * (pb - pa))
        for u, v in ((a, b), (b, a)):
            fi = self.dedge.get((u, v))
            if fi is None:
                continue
            _, _, c = self._rotate(self.faces[fi], u, v)
            self._set_face(fi, (u, p, c))
            self._add_face((p, v, c))
        return p

    def flip_candidate(self, a, b, max_turn_cos, max_area_change):
        """If edge {a,b} may be flipped, return (f1, f2, new_tri1, new_tri2, area_change)."""
        f1, f2 = self.dedge.get((a, b)), self.dedge.get((b, a))
        if f1 is None or f2 is None:
            return None
        _, _, c = self._rotate(self.faces[f1], a, b)   # (a, b, c)
        _, _, d = self._rotate(self.faces[f2], b, a)   # (b, a, d)
        if c == d or (c, d) in self.dedge or (d, c) in self.dedge:
            return None
        P = self.pts
        old = [(a, b, c), (b, a, d)]
        new = [(a, d, c), (d, b, c)]   # quad a-d-b-c, new diagonal c-d, same winding
        n_old = [np.cross(P[y] - P[x], P[z] - P[x]) for x, y, z in old]
        n_new = [np.cross(P[y] - P[x], P[z] - P[x]) for x, y, z in new]
        a_old = [np.linalg.norm(n) for n in n_old]
        a_new = [np.linalg.norm(n) for n in n_new]
        if min(a_new) <= 1e-12 * sum(a_old):
            return None
        # convex quad and normals nearly kept: every new normal within max_turn of both old ones
        for nn, an in zip(n_new, a_new):
            for no, ao in zip(n_old, a_old):
                if np.dot(nn, no) < max_turn_cos * an * ao:
                    return None
        # do not degrade the triangles much (rejects near-collinear quads, e.g. at split points)
        if min_angle(P, new) < max(np.radians(1.0), 0.25 * min_angle(P, old)):
            return None
        change = (a_new[0] + a_new[1] - a_old[0] - a_old[1]) / 2
        if abs(change) > max_area_change * (a_old[0] + a_old[1]) / 2:
            return None
        return f1, f2, new[0], new[1], change

    def flip(self, cand):
        f1, f2, t1, t2, _ = cand
        self._unlink(f1)
        self._unlink(f2)
        self.faces[f1], self.faces[f2] = list(t1), list(t2)
        self._link(f1)
        self._link(f2)


def min_angle(P, tris):
    best = np.pi
    for tri in tris:
        for i in range(3):
            o, u, v = P[tri[i]], P[tri[(i + 1) % 3]], P[tri[(i + 2) % 3]]
            e1, e2 = u - o, v - o
            n1, n2 = np.linalg.norm(e1), np.linalg.norm(e2)
            if n1 == 0 or n2 == 0:
                return 0.0
            best = min(best, np.arccos(np.clip(np.dot(e1, e2) / (n1 * n2), -1.0, 1.0)))
    return best


def take_apart(pts, surf, other_edges, seed, args):
    """Re-triangulate one surface; return (points, faces, stats)."""
    rng = np.random.default_rng([seed, zlib.crc32(surf["name"].encode())])
    used = np.unique(surf["faces"])
    local = {int(g): i for i, g in enumerate(used)}
    faces = np.vectorize(local.__getitem__)(surf["faces"]) if len(used) else surf["faces"]
    S = Surface(pts[used], faces)

    # 1. split boundary edges and edges of curves shared with other surfaces
    own = {}
    for f in surf["faces"].tolist():
        for u, v in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0])):
            k = (min(u, v), max(u, v))
            own[k] = own.get(k, 0) + 1
    to_split = sorted(k for k, n in own.items() if n == 1 or k in other_edges)
    constrained = set()
    for ga, gb in to_split:
        a, b = local[ga], local[gb]
        p = S.split(a, b, rng.uniform(0.3, 0.7))
        constrained.add((min(a, p), max(a, p)))
        constrained.add((min(p, b), max(p, b)))

    # 2. flip a random fraction of the remaining interior edges where the flip is valid
    interior = sorted({(min(u, v), max(u, v)) for (u, v) in S.dedge
                       if (v, u) in S.dedge} - constrained)
    target = int(round(args.flip_fraction * len(interior)))
    cos_turn = np.cos(np.radians(args.max_turn))
    flips, area_change = 0, 0.0
    budget = args.area_budget * surface_area(S.pts, S.faces)
    for i in rng.permutation(len(interior)):
        if flips >= target:
            break
        a, b = interior[i]
        cand = S.flip_candidate(a, b, cos_turn, args.max_area_change)
        if cand is None or abs(area_change + cand[4]) > budget:
            continue
        S.flip(cand)
        area_change += cand[4]
        flips += 1
    stats = {"faces_in": len(surf["faces"]), "faces_out": len(S.faces), "split_edges":
             len(to_split), "interior_edges": len(interior), "flips": flips}
    return np.array(S.pts), np.array(S.faces, dtype=np.int64), stats


def surface_area(pts, faces):
    P = np.asarray(pts)
    F = np.asarray(faces)
    return 0.5 * np.linalg.norm(np.cross(P[F[:, 1]] - P[F[:, 0]], P[F[:, 2]] - P[F[:, 0]]),
                                axis=1).sum()


def write_surface(path, name, kind, pts, faces):
    with open(path, "w") as f:
        f.write("# geomesh model units=m\n")
        for p in pts:
            f.write(f"v {float(p[0])!r} {float(p[1])!r} {float(p[2])!r}\n")
        f.write(f"# geomesh surface id=0 kind={kind} name={name}\n")
        f.write("g surface_0\n")
        for a, b, c in faces.tolist():
            f.write(f"f {a + 1} {b + 1} {c + 1}\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("model", help="conforming model (any format gm-convert reads, or .obj)")
    ap.add_argument("outdir")
    ap.add_argument("--gm-convert", default=DEFAULT_GM_CONVERT)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--flip-fraction", type=float, default=0.3)
    ap.add_argument("--max-turn", type=float, default=5.0, help="degrees")
    ap.add_argument("--max-area-change", type=float, default=1e-10,
                    help="per flip, relative to the quad area")
    ap.add_argument("--area-budget", type=float, default=5e-10,
                    help="total area change of the flips, relative to the surface area")
    ap.add_argument("--snap-tol", type=float, default=1e-6,
                    help="snap box nodes this close to a box plane (relative to the box "
                         "diagonal) onto it; 0 = no snapping")
    args = ap.parse_args()

    if args.model.lower().endswith(".obj"):
        pts, surfaces, regions = read_obj(args.model)
    else:
        with tempfile.TemporaryDirectory(prefix="make_apart_") as tmp:
            obj = os.path.join(tmp, "model.obj")
            subprocess.run([args.gm_convert, args.model, "-o", obj], check=True,
                           stdout=subprocess.DEVNULL)
            pts, surfaces, regions = read_obj(obj)

    lo, hi = pts.min(axis=0), pts.max(axis=0)
    box = [float(x) for x in lo] + [float(x) for x in hi]
    kept = [s for s in surfaces if not is_box_surface(s)]
    dropped = [s for s in surfaces if is_box_surface(s)]

    snapped = 0
    if args.snap_tol > 0 and dropped:
        tol = args.snap_tol * float(np.linalg.norm(hi - lo))
        on_box = np.unique(np.concatenate([s["faces"].ravel() for s in dropped]))
        for plane in (lo, hi):
            for ax in range(3):
                col = pts[on_box, ax]
                m = (np.abs(col - plane[ax]) <= tol) & (col != plane[ax])
                pts[on_box[m], ax] = plane[ax]
                snapped += int(m.sum())

    edges = [undirected_edges(s["faces"]) for s in surfaces]
    os.makedirs(args.outdir, exist_ok=True)
    names, total = [], {"faces_out": 0, "split_edges": 0, "flips": 0}
    for s in kept:
        others = set().union(*(e for t, e in zip(surfaces, edges) if t is not s))
        P, F, st = take_apart(pts, s, others, args.seed, args)
        kind = output_kind(s["name"])
        write_surface(os.path.join(args.outdir, s["name"] + ".obj"), s["name"], kind, P, F)
        names.append(s["name"])
        for k in total:
            total[k] += st[k]
        print(f"{s['name']}: kind={kind} triangles {st['faces_in']} -> {st['faces_out']}, "
              f"split edges {st['split_edges']}, flips {st['flips']} of {st['interior_edges']} "
              f"interior edges")

    box_text = ",".join(repr(x) for x in box)
    with open(os.path.join(args.outdir, "box.txt"), "w") as f:
        f.write(box_text + "\n")
    with open(os.path.join(args.outdir, "expected.json"), "w") as f:
        json.dump({"regions": regions, "surfaces": names}, f, indent=1)
        f.write("\n")
    print(f"dropped box surfaces: {', '.join(s['name'] for s in dropped) or 'none'}; "
          f"box node coordinates snapped onto the box planes: {snapped}")
    print(f"{len(names)} surfaces, {total['faces_out']} triangles, "
          f"{total['split_edges']} split edges, {total['flips']} flips, {regions} regions")
    print(f"box {box_text}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
