#!/usr/bin/python3
"""The peer of gm-extract (bench/extract.sh): numpy classification + VTK's vtkDiscreteFlyingEdges3D.

Reads a raw cube through its JSON sidecar (as bench/extract_gen.py writes it: float32, x
fastest), classifies every cell into strata 1..n by the ranges V0,...,Vn with numpy
(np.searchsorted, stratum i = values in [V(i-1), Vi), as gm-extract; outside every range or NaN
= 0), reading the raw file in slabs of z-layers (no memory map, so the peak RSS counts the label
image and a slab, not the page cache of the whole file). The labels go into a uint8 vtkImageData
padded by one layer of 0 on every side, so that the surfaces close along the cube's outer faces
as gm-extract's do (--no-pad: open there). Cell centres are VTK's points (origin + spacing / 2;
z is kept as given, z positive down is not flipped).

Then vtkDiscreteFlyingEdges3D with the contour values 1..n (ComputeScalars on: each output point
carries its label; normals and gradients off), run by vtkSMPTools with --threads threads (TBB in
Debian's VTK). Note how VTK counts: every label gets its own closed surface, so an interface
between two labels is made twice (once for each label, coincident triangles, no shared points),
while gm-extract makes it once; the surface is marching-cubes-like (cut at the midpoints between
cell centres), not a stair case.

Prints one JSON line on stdout:
  {"classify_s": read+classify, "surface_s": Update() of the surface filter only,
   "triangles": output triangles, "threads": vtkSMPTools' estimated threads, ...}
with also the points, the CPU seconds of Update() (process time: about threads x surface_s when
the threads are really used), the backend and the VTK version. Peak memory: from outside
(/usr/bin/time -v, "Maximum resident set size").

Usage: extract_vtk.py CUBE_DIR --ranges V0,...,Vn [--threads 2] [--property vp] [--no-pad]
"""

import argparse
import json
import os
import sys
import time

import numpy as np
from vtkmodules.util import numpy_support
from vtkmodules.vtkCommonCore import VTK_UNSIGNED_CHAR, vtkSMPTools, vtkVersion
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.vtkFiltersGeneral import vtkDiscreteFlyingEdges3D


def read_sidecar(cube_dir, prop):
    path = os.path.join(cube_dir, "cube.json") if os.path.isdir(cube_dir) else cube_dir
    with open(path) as f:
        side = json.load(f)
    props = side["properties"]
    if prop is None:
        if len(props) != 1:
            sys.exit("extract_vtk.py: the cube has several properties: choose one with --property")
        prop = next(iter(props))
    if side.get("order", "x-fastest") != "x-fastest":
        sys.exit("extract_vtk.py: only x-fastest cubes are read")
    dtype = np.dtype(side.get("dtype", "float32")).newbyteorder(
        "<" if side.get("endian", "little") == "little" else ">")
    raw = os.path.join(os.path.dirname(os.path.abspath(path)), props[prop])
    return side, raw, dtype


def classify(raw, dtype, dims, bounds, pad, slab_layers):
    """uint8 labels [z][y][x] (padded by one 0 layer on every side with pad)."""
    nx, ny, nz = dims
    p = 1 if pad else 0
    labels = np.zeros((nz + 2 * p, ny + 2 * p, nx + 2 * p), np.uint8)
    n = len(bounds) - 1
    bounds = np.asarray(bounds, np.float64)
    layer = nx * ny
    buf = np.empty(slab_layers * layer, dtype)
    with open(raw, "rb", buffering=0) as f:
        for k0 in range(0, nz, slab_layers):
            k1 = min(k0 + slab_layers, nz)
            view = buf[:(k1 - k0) * layer]
            got = f.readinto(memoryview(view).cast("B"))
            if got != view.nbytes:
                sys.exit("extract_vtk.py: %s is shorter than its dims" % raw)
            c = np.searchsorted(bounds, view, side="right")  # 0: below V0, n + 1: >= Vn or NaN
            c[c > n] = 0
            labels[k0 + p:k1 + p, p:ny + p, p:nx + p] = c.reshape(k1 - k0, ny, nx)
    return labels


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cube_dir", help="folder of cube.json (or the sidecar itself)")
    ap.add_argument("--ranges", required=True, help="V0,V1,...,Vn")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--property", default=None)
    ap.add_argument("--no-pad", action="store_true",
                    help="no 0 layer around the cube: surfaces open along the outer faces")
    ap.add_argument("--slab", type=int, default=16, help="z-layers read and classified at a time")
    a = ap.parse_args()
    bounds = [float(v) for v in a.ranges.split(",")]
    if len(bounds) < 2 or any(b1 <= b0 for b0, b1 in zip(bounds, bounds[1:])):
        ap.error("--ranges: at least two increasing bounds")
    if len(bounds) - 1 > 255:
        ap.error("--ranges: at most 255 strata (uint8 labels)")
    side, raw, dtype = read_sidecar(a.cube_dir, a.property)
    dims = [int(d) for d in side["dims"]]
    pad = not a.no_pad

    if hasattr(vtkSMPTools, "SetBackend"):
        vtkSMPTools.SetBackend("TBB")
    vtkSMPTools.Initialize(a.threads)

    t0 = time.perf_counter()
    labels = classify(raw, dtype, dims, bounds, pad, a.slab)
    classify_s = time.perf_counter() - t0

    p = 1 if pad else 0
    spacing = [float(s) for s in side["spacing"]]
    origin = [float(o) + (0.5 - p) * s for o, s in zip(side.get("origin", [0, 0, 0]), spacing)]
    img = vtkImageData()
    img.SetDimensions(labels.shape[2], labels.shape[1], labels.shape[0])
    img.SetSpacing(*spacing)
    img.SetOrigin(*origin)
    arr = numpy_support.numpy_to_vtk(labels.reshape(-1), deep=0, array_type=VTK_UNSIGNED_CHAR)
    arr.SetName("label")
    img.GetPointData().SetScalars(arr)

    fe = vtkDiscreteFlyingEdges3D()
    fe.SetInputData(img)
    for i in range(1, len(bounds)):
        fe.SetValue(i - 1, i)
    fe.ComputeScalarsOn()
    fe.ComputeNormalsOff()
    fe.ComputeGradientsOff()
    t1, c1 = time.perf_counter(), time.process_time()
    fe.Update()
    surface_s = time.perf_counter() - t1
    surface_cpu_s = time.process_time() - c1
    out = fe.GetOutput()
    print(json.dumps({
        "classify_s": round(classify_s, 3),
        "surface_s": round(surface_s, 3),
        "triangles": out.GetNumberOfPolys(),
        "threads": vtkSMPTools.GetEstimatedNumberOfThreads(),
        "points": out.GetNumberOfPoints(),
        "surface_cpu_s": round(surface_cpu_s, 3),
        "cells": dims[0] * dims[1] * dims[2],
        "padded": pad,
        "backend": vtkSMPTools.GetBackend(),
        "vtk": vtkVersion.GetVTKVersion(),
    }))


if __name__ == "__main__":
    main()
