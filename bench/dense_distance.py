#!/usr/bin/python3
"""Independent dense Hausdorff sampler: the distance between two surface models, both ways.

Reads both files with meshio (not geomesh's readers), samples every surface of each uniformly by
area (seeded, so repeatable) and along every edge, and takes for each sample its exact distance
to the triangles of the other model (a point-triangle closest point in numpy). The nearest
triangles come from a k-d tree of triangle centroids; the largest distances are then made exact
by checking every triangle whose centroid lies within (distance + the triangle's radius), so the
maxima printed are exact for the samples taken.

Usage: bench/dense_distance.py A.inp B.inp [--points N] [--edge-points M] [--json] [--at X,Y,Z]
  --points N       random points per surface (default 200000)
  --edge-points M  points per edge, ends included (default 8)
  --at X,Y,Z       only the exact distance of that point to A and to B (to check a tool's
                   reported place of the largest distance)
Prints per surface (matched by name) max(A->B, B->A), and overall (to all surfaces of the
other model), with the place of the largest distance.
"""
import argparse
import json
import sys

import meshio
import numpy as np
from scipy.spatial import cKDTree


def surfaces(path):
    m = meshio.read(path)
    pts = np.asarray(m.points, dtype=float)
    names = {}
    for name, blocks in m.cell_sets.items():
        for i, b in enumerate(blocks):
            if b is not None and len(b) and m.cells[i].type == "triangle":
                names[i] = name
    out = {}
    for i, c in enumerate(m.cells):
        if c.type != "triangle":
            continue
        name = names.get(i, "block%d" % i)
        tri = pts[np.asarray(c.data)]
        out[name] = tri if name not in out else np.concatenate([out[name], tri])
    return out


def closest_on_triangles(p, a, b, c):
    """Squared distance from points p (n,3) to triangles (a,b,c) (n,3 each), Ericson 5.1.5."""
    ab, ac, ap = b - a, c - a, p - a
    d1 = np.einsum("ij,ij->i", ab, ap)
    d2 = np.einsum("ij,ij->i", ac, ap)
    bp = p - b
    d3 = np.einsum("ij,ij->i", ab, bp)
    d4 = np.einsum("ij,ij->i", ac, bp)
    cp = p - c
    d5 = np.einsum("ij,ij->i", ab, cp)
    d6 = np.einsum("ij,ij->i", ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        v = vb / denom
        w = vc / denom
        q = a + ab * v[:, None] + ac * w[:, None]  # inside
        # edges
        t_ab = d1 / (d1 - d3)
        q_ab = a + ab * t_ab[:, None]
        t_ac = d2 / (d2 - d6)
        q_ac = a + ac * t_ac[:, None]
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        q_bc = b + (c - b) * t_bc[:, None]
    m = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
    q[m] = q_ab[m]
    m = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
    q[m] = q_ac[m]
    m = (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0)
    q[m] = q_bc[m]
    m = (d1 <= 0) & (d2 <= 0)
    q[m] = a[m]
    m = (d3 >= 0) & (d4 <= d3)
    q[m] = b[m]
    m = (d6 >= 0) & (d5 <= d6)
    q[m] = c[m]
    bad = ~np.isfinite(q).all(axis=1)  # degenerate triangle: nearest corner
    if bad.any():
        corners = np.stack([a[bad], b[bad], c[bad]], axis=1)
        k = np.argmin(((corners - p[bad, None, :]) ** 2).sum(axis=2), axis=1)
        q[bad] = corners[np.arange(len(k)), k]
    return ((q - p) ** 2).sum(axis=1)


def samples(tri, n, per_edge, rng):
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    out = [tri.reshape(-1, 3)]
    if area.sum() > 0 and n > 0:
        f = rng.choice(len(tri), size=n, p=area / area.sum())
        r1, r2 = rng.random(n), rng.random(n)
        s = np.sqrt(r1)
        u, v = 1 - s, s * (1 - r2)
        t = tri[f]
        out.append(t[:, 0] * u[:, None] + t[:, 1] * v[:, None] + t[:, 2] * (1 - u - v)[:, None])
    if per_edge > 1:
        ts = np.linspace(0.0, 1.0, per_edge)
        for i, j in ((0, 1), (1, 2), (2, 0)):
            a, b = tri[:, i], tri[:, j]
            out.append((a[:, None, :] + (b - a)[:, None, :] * ts[None, :, None]).reshape(-1, 3))
    return np.concatenate(out)


class Target:
    def __init__(self, tri):
        self.tri = tri
        cen = tri.mean(axis=1)
        radius = np.linalg.norm(tri - cen[:, None, :], axis=2).max(axis=1)
        # Size classes (radius within a factor 2), each with its own tree, so that the exact
        # search radius (distance + the class's largest radius) stays small for small triangles.
        cls = np.floor(np.log2(np.maximum(radius, 1e-300))).astype(int)
        self.classes = []
        for c in np.unique(cls):
            members = np.nonzero(cls == c)[0]
            self.classes.append((members, float(radius[members].max()), cKDTree(cen[members])))
        self.tree = cKDTree(cen)

    def upper(self, p, k=12, chunk=400000):
        """Distance to the k nearest triangles by centroid: an upper bound of the distance."""
        k = min(k, len(self.tri))
        out = np.empty(len(p))
        for s in range(0, len(p), chunk):
            q = p[s:s + chunk]
            _, idx = self.tree.query(q, k=k)
            idx = idx.reshape(len(q), k)
            best = np.full(len(q), np.inf)
            for j in range(k):
                t = self.tri[idx[:, j]]
                best = np.minimum(best, closest_on_triangles(q, t[:, 0], t[:, 1], t[:, 2]))
            out[s:s + chunk] = np.sqrt(best)
        return out

    def exact(self, p, bound):
        """Exact distances of the points p (n,3) whose upper bounds are `bound` (n,)."""
        out = bound.copy()
        for members, rmax, tree in self.classes:
            lists = tree.query_ball_point(p, out + rmax)
            lens = np.array([len(c) for c in lists])
            if not lens.sum():
                continue
            owner = np.repeat(np.arange(len(p)), lens)
            t = self.tri[members[np.concatenate([np.asarray(c, dtype=int) for c in lists])]]
            d2 = closest_on_triangles(p[owner], t[:, 0], t[:, 1], t[:, 2])
            best = np.full(len(p), np.inf)
            np.minimum.at(best, owner, d2)
            out = np.minimum(out, np.sqrt(best))
        return out


def one_way(points, target, batch=2000):
    """Exact largest distance from the points to the target, and where."""
    d = target.upper(points)
    order = np.argsort(-d)
    best, at = -1.0, None
    for s in range(0, len(order), batch):
        idx = order[s:s + batch]
        idx = idx[d[idx] > best]
        if len(idx) == 0:
            break  # every other upper bound is below the exact maximum found
        e = target.exact(points[idx], d[idx])
        i = int(np.argmax(e))
        if e[i] > best:
            best, at = float(e[i]), points[idx[i]]
    return best, at


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--points", type=int, default=200000)
    ap.add_argument("--edge-points", type=int, default=8)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--at", help="X,Y,Z: only the exact distance of this point to each model")
    args = ap.parse_args()
    if args.at:
        p = np.array([[float(x) for x in args.at.split(",")]])
        for label, path in (("a", args.a), ("b", args.b)):
            t = Target(np.concatenate(list(surfaces(path).values())))
            print("%s: %.6f" % (label, float(t.exact(p, t.upper(p))[0])))
        return
    rng = np.random.default_rng(12345)
    A, B = surfaces(args.a), surfaces(args.b)
    pa = {n: samples(t, args.points, args.edge_points, rng) for n, t in A.items()}
    pb = {n: samples(t, args.points, args.edge_points, rng) for n, t in B.items()}
    per = {}
    for name in sorted(set(A) & set(B)):
        ab, at_ab = one_way(pa[name], Target(B[name]))
        ba, at_ba = one_way(pb[name], Target(A[name]))
        per[name] = {"distance": max(ab, ba), "a_to_b": ab, "b_to_a": ba,
                     "at": (at_ab if ab >= ba else at_ba).tolist()}
    all_a, all_b = Target(np.concatenate(list(A.values()))), Target(np.concatenate(list(B.values())))
    ab, at_ab = one_way(np.concatenate(list(pa.values())), all_b)
    ba, at_ba = one_way(np.concatenate(list(pb.values())), all_a)
    overall = {"distance": max(ab, ba), "a_to_b": ab, "b_to_a": ba,
               "at": (at_ab if ab >= ba else at_ba).tolist()}
    if args.json:
        json.dump({"overall": overall, "surfaces": per}, sys.stdout, indent=1)
        print()
        return
    print("overall: %.3f (a->b %.3f, b->a %.3f) at %s" % (
        overall["distance"], ab, ba, ", ".join("%.1f" % x for x in overall["at"])))
    for name, r in sorted(per.items(), key=lambda kv: -kv[1]["distance"]):
        print("%-40s %.3f (a->b %.3f, b->a %.3f)" % (name, r["distance"], r["a_to_b"], r["b_to_a"]))


if __name__ == "__main__":
    main()
