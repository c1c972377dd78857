#!/usr/bin/python3
"""Writes a deterministic synthetic velocity cube (raw float32 + JSON sidecar) for gm-extract.

A layered earth: 5 layers whose interfaces dip 8 degrees towards +x (in metres, with the
sidecar's spacing 25 x 25 x 10 m), undulate gently along y (a sine of 1.5 periods over the cube,
amplitude 2-3% of the depth), and are offset by a normal fault through x = 0.55 nx at mid-depth
(dipping 70 degrees towards +x; the hanging wall, on the +x side, is down by --throw cells).
The interfaces are evenly spaced at x = nx/2, so every size shows all 5 layers (the top and the
bottom layers pinch out against the top and the bottom of the cube at large nx).
Velocity: 1500, 2000, 2600, 3300, 4100 m/s at the top of the cube for layers 1..5, plus a
smooth gradient of 300 m/s over the cube's depth and a smooth lateral term of 0..40 m/s, so each
layer stays within [base, base + 340] and the 5 ranges printed on stdout select the 5 layers.
Then --lenses small ellipsoidal blobs (about 1 to 30 cells) of another layer's velocity are
planted (deterministic positions, an LCG: no dependence on numpy's random streams), so that a
cleanup (gm-extract --min-cells) has work.

Output: OUTDIR/vp.raw (float32, little-endian, x fastest: C order [z][y][x], z = 0 at the top,
z positive down) and OUTDIR/cube.json. Written in slabs of --slab z-layers: peak memory is
about 30 bytes per cell of one z-layer times the slab, plus 40 bytes per column (about 150 MB
for 1000 x 500 x 500, whose output is 1 GB). The same arguments always give the same bytes.

Usage: extract_gen.py OUTDIR [--nx 1000] [--ny 500] [--nz 500] [--throw 15] [--lenses 24]
       [--seed 1] [--slab 16]
Prints the suggested gm-extract --ranges V0,...,V5 on stdout (one line), statistics on stderr.
"""

import argparse
import json
import math
import os
import sys
import time

import numpy as np

SPACING = (25.0, 25.0, 10.0)
BASE = np.array([1500.0, 2000.0, 2600.0, 3300.0, 4100.0])  # layer 1..5 at the top of the cube
GRADIENT = 300.0  # m/s over the cube's depth, in every layer
LATERAL = 40.0  # the lateral term is in [0, LATERAL]
# Bounds between the layers' velocity intervals [BASE, BASE + GRADIENT + LATERAL]: the middle of
# each gap, below the first and above the last.
RANGES = (1400, 1920, 2470, 3120, 3870, 4600)
DIP_DEG = 8.0
FAULT_DIP_DEG = 70.0
N_LAYERS = 5


class Lcg:
    """Small deterministic generator (as in make_big_surface.py)."""

    def __init__(self, seed):
        self.state = (seed * 6364136223846793005 + 1442695040888963407) % (1 << 64)

    def next(self):
        """Uniform in [0, 1)."""
        self.state = (self.state * 6364136223846793005 + 1442695040888963407) % (1 << 64)
        return (self.state >> 11) / float(1 << 53)

    def uniform(self, lo, hi):
        return lo + (hi - lo) * self.next()


class Model:
    """The layered, faulted earth in cell units: i, j, k = x, y, z cell indices, k down."""

    def __init__(self, nx, ny, nz, throw):
        self.nx, self.ny, self.nz, self.throw = nx, ny, nz, float(throw)
        dx, _, dz = SPACING
        self.dip = math.tan(math.radians(DIP_DEG)) * dx / dz  # z cells per x cell
        # Fault plane: i_f(k) = fault_x + (k - nz/2) * fault_slope (x cells per z cell).
        self.fault_x = 0.55 * nx
        self.fault_slope = dz / dx / math.tan(math.radians(FAULT_DIP_DEG))
        x = (np.arange(nx) + 0.5)[None, :]
        y = (np.arange(ny) + 0.5)[:, None]
        # Interface depths (z cells) of the footwall, m = 1..4, shape (4, ny, nx), float32.
        depth = []
        for m in range(1, N_LAYERS):
            amp = 0.02 * nz * (1.0 + 0.15 * m)
            und = amp * np.sin(2.0 * math.pi * 1.5 * y / ny + 0.7 * m)
            depth.append((nz * m / N_LAYERS + (x - nx / 2.0) * self.dip + und).astype(np.float32))
        self.depth = np.stack(depth)
        lateral = 0.5 * LATERAL * (1.0 + np.sin(2.0 * math.pi * 1.3 * x / nx)
                                   * np.cos(2.0 * math.pi * 0.7 * y / ny + 0.4))
        self.lateral = lateral.astype(np.float32)  # (ny, nx), in [0, LATERAL]
        self.base = np.concatenate([[0.0], BASE]).astype(np.float32)  # by layer 0..5

    def fault_i(self, kc):
        """First x cell of the hanging wall in the z-layer whose centre is at kc."""
        xf = self.fault_x + (kc - self.nz / 2.0) * self.fault_slope
        return int(min(max(math.ceil(xf - 0.5), 0), self.nx))  # cell centre i + 0.5 > xf

    def layer_slice(self, k):
        """Layer numbers (1..5, uint8) of z-layer k, shape (ny, nx)."""
        kc = k + 0.5
        cut = self.fault_i(kc)
        lay = np.ones((self.ny, self.nx), np.uint8)
        for m in range(N_LAYERS - 1):
            d = self.depth[m]
            lay[:, :cut] += d[:, :cut] < kc
            lay[:, cut:] += d[:, cut:] < kc - self.throw  # hanging wall: interfaces lower
        return lay

    def layer_at(self, i, j, k):
        """Layer number of one cell."""
        kc = k + 0.5
        shift = self.throw if i >= self.fault_i(kc) else 0.0
        return 1 + sum(int(self.depth[m, j, i] + shift < kc) for m in range(N_LAYERS - 1))

    def velocity(self, lay, k):
        """Velocity (float32) of z-layer k from its layer numbers."""
        return self.base[lay] + (self.lateral + np.float32(GRADIENT * (k + 0.5) / self.nz))


def plan_lenses(model, count, seed):
    """[(ci, cj, ck, ri, rj, rk, layer)]: ellipsoids in cell units, each of a layer other than
    the one at its centre."""
    rng = Lcg(seed)
    out = []
    nx, ny, nz = model.nx, model.ny, model.nz
    for _ in range(count):
        ci = rng.uniform(3, nx - 3)
        cj = rng.uniform(3, ny - 3)
        ck = rng.uniform(3, nz - 3)
        ri, rj, rk = rng.uniform(0.6, 2.2), rng.uniform(0.6, 2.2), rng.uniform(0.6, 1.6)
        host = model.layer_at(min(int(ci), nx - 1), min(int(cj), ny - 1), min(int(ck), nz - 1))
        other = (host - 1 + 1 + int(rng.next() * (N_LAYERS - 1))) % N_LAYERS + 1
        out.append((ci, cj, ck, ri, rj, rk, other))
    return out


def lens_cells(lens, k, nx, ny):
    """(j0, i0, mask) of the lens's cells in z-layer k, or None. The cell nearest the centre is
    always in, so that every lens has at least one cell."""
    ci, cj, ck, ri, rj, rk, _ = lens
    dzn = (k + 0.5 - ck) / rk
    core = k == int(ck)
    if dzn * dzn > 1.0 and not core:
        return None
    i0, i1 = max(int(ci - ri) - 1, 0), min(int(ci + ri) + 2, nx)
    j0, j1 = max(int(cj - rj) - 1, 0), min(int(cj + rj) + 2, ny)
    ii = (np.arange(i0, i1) + 0.5 - ci) / ri
    jj = (np.arange(j0, j1) + 0.5 - cj) / rj
    mask = ii[None, :] ** 2 + jj[:, None] ** 2 + dzn * dzn <= 1.0
    if core:
        mask[int(cj) - j0, int(ci) - i0] = True
    return (j0, i0, mask) if mask.any() else None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("outdir")
    ap.add_argument("--nx", type=int, default=1000)
    ap.add_argument("--ny", type=int, default=500)
    ap.add_argument("--nz", type=int, default=500)
    ap.add_argument("--throw", type=float, default=15.0, help="fault throw in z cells")
    ap.add_argument("--lenses", type=int, default=24, help="number of planted lenses")
    ap.add_argument("--seed", type=int, default=1, help="seed of the lenses' positions")
    ap.add_argument("--slab", type=int, default=16, help="z-layers generated at a time")
    a = ap.parse_args()
    if min(a.nx, a.ny, a.nz) < 8:
        ap.error("--nx, --ny and --nz must be at least 8")
    t0 = time.perf_counter()
    os.makedirs(a.outdir, exist_ok=True)
    nx, ny, nz = a.nx, a.ny, a.nz
    model = Model(nx, ny, nz, a.throw)
    lenses = plan_lenses(model, a.lenses, a.seed)
    lens_cell_count = 0
    counts = np.zeros(N_LAYERS + 1, np.int64)
    raw = os.path.join(a.outdir, "vp.raw")
    slab = np.empty((a.slab, ny, nx), np.float32)
    with open(raw, "wb") as f:
        for k0 in range(0, nz, a.slab):
            k1 = min(k0 + a.slab, nz)
            for k in range(k0, k1):
                lay = model.layer_slice(k)
                for lens in lenses:
                    cells = lens_cells(lens, k, nx, ny)
                    if cells is not None:
                        j0, i0, mask = cells
                        h, w = mask.shape
                        lay[j0:j0 + h, i0:i0 + w][mask] = lens[6]
                        lens_cell_count += int(mask.sum())
                counts += np.bincount(lay.ravel(), minlength=N_LAYERS + 1)
                slab[k - k0] = model.velocity(lay, k)
            # float32 native order; little-endian written explicitly for big-endian hosts.
            slab[:k1 - k0].astype("<f4", copy=False).tofile(f)
    sidecar = {"dims": [nx, ny, nz], "origin": [0, 0, 0], "spacing": [25, 25, 10],
               "dtype": "float32", "endian": "little", "order": "x-fastest",
               "z_positive": "down", "properties": {"vp": "vp.raw"}}
    with open(os.path.join(a.outdir, "cube.json"), "w") as f:
        json.dump(sidecar, f)
        f.write("\n")
    print("extract_gen: %d x %d x %d = %d cells, cells per layer 1..5: %s, %d lenses (%d cells), "
          "%.1f s" % (nx, ny, nz, nx * ny * nz, ",".join(str(c) for c in counts[1:]), len(lenses),
                      lens_cell_count, time.perf_counter() - t0), file=sys.stderr)
    print(",".join(str(v) for v in RANGES))


if __name__ == "__main__":
    main()
