#!/usr/bin/python3
"""Writes a deterministic synthetic horizon of about 1M triangles as Wavefront .obj.

A gently folded and dipping surface over 20 km x 20 km, triangulated like a horizon picked on a
seismic grid: a structured grid whose column spacing varies smoothly from 8 m to 32 m (rows every
40 m, so cells are stretched up to 5:1), nodes jittered by up to 20 % of the local spacing, and
the diagonal of each cell chosen at random. The same arguments always give the same file.

Usage: make_big_surface.py OUT.obj [--nx 1000] [--ny 500] [--seed 1]
       (2 * nx * ny triangles; the defaults give 1,000,000)
"""

import argparse
import math


class Lcg:
    """Small deterministic generator (no dependence on Python's random module versions)."""

    def __init__(self, seed):
        self.state = (seed * 6364136223846793005 + 1442695040888963407) % (1 << 64)

    def next(self):
        """Uniform in [0, 1)."""
        self.state = (self.state * 6364136223846793005 + 1442695040888963407) % (1 << 64)
        return (self.state >> 11) / float(1 << 53)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("output")
    ap.add_argument("--nx", type=int, default=1000, help="cells along x")
    ap.add_argument("--ny", type=int, default=500, help="cells along y")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    nx, ny = args.nx, args.ny
    rng = Lcg(args.seed)
    width, depth = 20000.0, 20000.0
    x0, y0 = 500000.0, 3700000.0  # UTM-like offsets, as real horizons have

    # Column positions: spacing proportional to 1 + 3 * (1 + sin) / 2, i.e. 1:4 between the
    # narrowest and widest columns, scaled to the width.
    weights = [1.0 + 1.5 * (1.0 + math.sin(2.0 * math.pi * (i + 0.5) / nx * 3.0)) for i in range(nx)]
    total = sum(weights)
    xs = [0.0]
    for w in weights:
        xs.append(xs[-1] + width * w / total)
    dy = depth / ny

    def height(x, y):
        return (-2500.0 + 0.05 * x - 0.02 * y + 250.0 * math.sin(x / 3200.0) * math.cos(y / 4100.0)
                + 60.0 * math.sin((x + 2.0 * y) / 1300.0))

    with open(args.output, "w") as out:
        out.write("# synthetic seismic horizon, bench/make_big_surface.py --nx %d --ny %d --seed %d\n"
                  % (nx, ny, args.seed))
        out.write("g big_horizon\n")
        lines = []
        for j in range(ny + 1):
            for i in range(nx + 1):
                x, y = xs[i], j * dy
                # Jitter interior nodes only, so the border stays a rectangle.
                if 0 < i < nx:
                    x += (rng.next() - 0.5) * 0.4 * min(xs[i] - xs[i - 1], xs[i + 1] - xs[i])
                if 0 < j < ny:
                    y += (rng.next() - 0.5) * 0.4 * dy
                lines.append("v %.3f %.3f %.3f\n" % (x0 + x, y0 + y, height(x, y)))
            if len(lines) > 50000:
                out.write("".join(lines))
                lines = []
        out.write("".join(lines))
        lines = []
        row = nx + 1
        for j in range(ny):
            for i in range(nx):
                a = j * row + i + 1  # .obj indices start at 1
                b, c, d = a + 1, a + row + 1, a + row
                if rng.next() < 0.5:
                    lines.append("f %d %d %d\nf %d %d %d\n" % (a, b, c, a, c, d))
                else:
                    lines.append("f %d %d %d\nf %d %d %d\n" % (a, b, d, b, c, d))
            if len(lines) > 50000:
                out.write("".join(lines))
                lines = []
        out.write("".join(lines))


if __name__ == "__main__":
    main()
