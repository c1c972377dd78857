#!/usr/bin/python3
"""Writes a deterministic synthetic case of crossing surfaces (horizons and faults) as .obj.

The benchmark case of gm-intersect (bench/intersect.sh): N surfaces of about T triangles each,
all over the same 20 km x 20 km footprint (x, y in [0, 20000]), in geomesh's .obj dialect (one
`g surface_<i>` group per surface, preceded by `# geomesh surface id=<i> kind=<kind> name=<name>`).

- Horizons (60 % of N): gently undulating graphs z(x, y) (a common fold, slightly stronger with
  depth, plus a small waviness of their own), between z = -3000 and -500, at least 200 m apart
  everywhere (checked: at most 10 horizons fit, i.e. N <= 16), on a structured grid of the whole
  footprint.
- Faults (40 % of N, 4 of the default 10): steep planes (dip 60 to 80 degrees) with a little
  waviness, in two strike families, from z = -3300 to -200, so that each one crosses every
  horizon from one side of the footprint to the other and the two families cross each other.
  Each is a graph over its own (strike, depth) plane, gridded into nearly square cells, and it
  reaches 500 m beyond the footprint at every depth.

Every surface is a graph over a plane, so none intersects itself. No randomness: the same
arguments always give the same file.

Usage: make_sheets.py [--surfaces 10] [--triangles 100000] -o OUT.obj
"""

import argparse
import math
import sys

import numpy as np

SIZE = 20000.0  # footprint [0, SIZE]^2
HORIZON_TOP, HORIZON_BOTTOM = -500.0, -3000.0
FAULT_TOP, FAULT_BOTTOM = -200.0, -3300.0
MIN_SEPARATION = 200.0  # between horizons
FAULT_MARGIN = 500.0  # faults reach this far beyond the footprint
FAULT_WAVE = 60.0  # amplitude of the faults' waviness, normal to the fault
HORIZON_WAVE = 25.0  # amplitude of each horizon's own waviness


def grid_triangles(nu, nv):
    """0-based triangles of a (nu + 1) x (nv + 1) node grid (u fastest).

    Diagonals alternate like a checkerboard; all triangles have the same orientation."""
    j, i = np.meshgrid(np.arange(nv), np.arange(nu), indexing="ij")
    a = (j * (nu + 1) + i).ravel()
    b, c, d = a + 1, a + nu + 2, a + nu + 1
    even = ((i + j) % 2 == 0).ravel()
    t1 = np.where(even[:, None], np.stack([a, b, c], 1), np.stack([a, b, d], 1))
    t2 = np.where(even[:, None], np.stack([a, c, d], 1), np.stack([b, c, d], 1))
    return np.stack([t1, t2], 1).reshape(-1, 3)


def fold(x, y):
    """The fold all horizons share, within +-230 m."""
    return (150.0 * np.sin(2.0 * math.pi * x / 9000.0 + 0.3) * np.cos(2.0 * math.pi * y / 11000.0)
            + 0.008 * (x - SIZE / 2.0))


def horizons(count, triangles):
    """Heights of `count` horizons on one grid; returns (xs, ys, [z arrays], nx, ny)."""
    n = max(2, int(round(math.sqrt(triangles / 2.0))))
    xs, ys = np.meshgrid(np.linspace(0.0, SIZE, n + 1), np.linspace(0.0, SIZE, n + 1))
    xs, ys = xs.ravel(), ys.ravel()
    # Base levels from -2720 to -780: with the fold (x1.075 at most) and the waviness the
    # horizons stay inside [-3000, -500].
    top, bottom = -780.0, -2720.0
    step = (top - bottom) / (count - 1) if count > 1 else 0.0
    # With many horizons the spacing of the base levels shrinks: flatten the waviness so that
    # they stay MIN_SEPARATION apart.
    wave = HORIZON_WAVE * (1.0 if count < 2 else min(1.0, max(0.0, (step - 210.0) / 100.0)))
    zs = []
    for k in range(count):
        z0 = top - k * step  # k = 0 is the shallowest
        gain = 1.0 + (0.075 * (2.0 * k / (count - 1) - 1.0) if count > 1 else 0.0)
        phi = 0.7 * k + 0.2
        z = (z0 + gain * fold(xs, ys)
             + wave * np.sin(2.0 * math.pi * (xs * math.cos(phi) + ys * math.sin(phi)) / 3000.0
                             + 1.3 * k))
        zs.append(np.round(z, 3))
    # The horizons share the grid and the diagonals, so the vertical distance between two of
    # them is linear on each triangle: checking it at the nodes is exact.
    for k in range(count - 1):
        gap = float(np.min(zs[k] - zs[k + 1]))
        if gap < MIN_SEPARATION:
            sys.exit("make_sheets.py: %d horizons do not fit in [%g, %g] %g m apart (%.1f m)"
                     % (count, HORIZON_BOTTOM, HORIZON_TOP, MIN_SEPARATION, gap))
    lo, hi = min(float(z.min()) for z in zs), max(float(z.max()) for z in zs)
    assert HORIZON_BOTTOM <= lo and hi <= HORIZON_TOP, (lo, hi)
    return xs, ys, zs, n, n


def chord(px, py, dx, dy, lo, hi):
    """Parameter range [u0, u1] of the line p + u d inside the square [lo, hi]^2."""
    u0, u1 = -math.inf, math.inf
    for p, d in ((px, dx), (py, dy)):
        if abs(d) < 1e-12:
            continue
        a, b = (lo - p) / d, (hi - p) / d
        u0, u1 = max(u0, min(a, b)), min(u1, max(a, b))
    return u0, u1


def fault(k, triangles):
    """Nodes (x, y, z arrays) and grid size of fault k."""
    # Two families (NE and NW strikes) alternating, each fault shifted off the centre so that
    # crossings fall at different places; dips 60-80 degrees, dipping to either side.
    strike_deg = (35.0, 125.0, 62.0, 152.0)[k % 4] + 9.0 * (k // 4)
    dip_deg = (60.0, 67.0, 80.0, 73.0)[k % 4] - 3.0 * ((k // 4) % 3)
    shift = (-3200.0, 2500.0, 3600.0, -1800.0)[k % 4] * (0.85 ** (k // 4))
    side = 1.0 if k % 2 == 0 else -1.0
    s = math.radians(strike_deg)
    d = (math.cos(s), math.sin(s))  # along strike (horizontal)
    nrm = (-d[1] * side, d[0] * side)  # horizontal, towards the dip direction
    cx, cy = SIZE / 2.0 + shift * nrm[0], SIZE / 2.0 + shift * nrm[1]
    zmid = 0.5 * (FAULT_TOP + FAULT_BOTTOM)
    run = 1.0 / math.tan(math.radians(dip_deg))  # horizontal offset per metre of depth
    # Range along strike: at every depth (offset along the normal within +-reach) the fault
    # crosses the footprint widened by FAULT_MARGIN. The chord's ends are convex/concave in the
    # offset, so the two extreme offsets bound it.
    reach = run * (zmid - FAULT_BOTTOM) + FAULT_WAVE
    u0, u1 = math.inf, -math.inf
    for off in (-reach, reach):
        a, b = chord(cx + off * nrm[0], cy + off * nrm[1], d[0], d[1], -FAULT_MARGIN,
                     SIZE + FAULT_MARGIN)
        u0, u1 = min(u0, a), max(u1, b)
    length = u1 - u0
    slant = (FAULT_TOP - FAULT_BOTTOM) / math.sin(math.radians(dip_deg))
    nz = max(2, int(round(math.sqrt(triangles / 2.0 * slant / length))))
    nu = max(2, int(round(triangles / (2.0 * nz))))
    z, u = np.meshgrid(np.linspace(FAULT_BOTTOM, FAULT_TOP, nz + 1), np.linspace(u0, u1, nu + 1),
                       indexing="ij")
    u, z = u.ravel(), z.ravel()
    off = (zmid - z) * run + FAULT_WAVE * np.sin(2.0 * math.pi * u / 5200.0 + k) * np.cos(
        2.0 * math.pi * z / 4100.0 + 0.5 * k)
    x = cx + u * d[0] + off * nrm[0]
    y = cy + u * d[1] + off * nrm[1]
    return x, y, z, nu, nz, strike_deg, dip_deg


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--surfaces", type=int, default=10, help="number of surfaces N")
    ap.add_argument("--triangles", type=int, default=100000, help="triangles per surface T")
    ap.add_argument("-o", "--output", required=True, help="output .obj")
    args = ap.parse_args()
    if args.surfaces < 1 or args.triangles < 8:
        ap.error("need at least 1 surface and 8 triangles")
    n_faults = args.surfaces * 2 // 5 if args.surfaces >= 2 else 0
    n_horizons = args.surfaces - n_faults

    blocks = []  # (id, kind, name, nodes (n x 3), triangles (m x 3, 0-based within the block))
    xs, ys, zs, nx, ny = horizons(n_horizons, args.triangles)
    tri = grid_triangles(nx, ny)
    for k, z in enumerate(zs):
        blocks.append((k, "horizon", "horizon_%d" % (k + 1), np.stack([xs, ys, z], 1), tri))
    for k in range(n_faults):
        x, y, z, nu, nz, strike, dip = fault(k, args.triangles)
        name = "fault_%d_strike%03.0f_dip%02.0f" % (k + 1, strike, dip)
        blocks.append((n_horizons + k, "fault", name, np.stack([x, y, z], 1),
                       grid_triangles(nu, nz)))

    with open(args.output, "w") as out:
        out.write("# geomesh model units=m name=sheets\n")
        out.write("# bench/make_sheets.py --surfaces %d --triangles %d: %d horizons, %d faults\n"
                  % (args.surfaces, args.triangles, n_horizons, n_faults))
        for _, _, _, nodes, _ in blocks:
            np.savetxt(out, nodes, fmt="v %.3f %.3f %.3f")
        base = 1
        for sid, kind, name, nodes, t in blocks:
            out.write("# geomesh surface id=%d kind=%s name=%s\n" % (sid, kind, name))
            out.write("g surface_%d\n" % sid)
            np.savetxt(out, t + base, fmt="f %d %d %d")
            base += len(nodes)
    total = sum(len(b[4]) for b in blocks)
    print("make_sheets.py: %d surfaces (%d horizons, %d faults), %d triangles -> %s"
          % (len(blocks), n_horizons, n_faults, total, args.output), file=sys.stderr)


if __name__ == "__main__":
    main()
