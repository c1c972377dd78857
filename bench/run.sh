#!/usr/bin/env bash
# make bench: every benchmark, side by side with its peer, as Markdown on stdout.
set -euo pipefail
build=${1:-build}
here=$(dirname "$0")
echo "## I/O (bench/io.sh)"
bash "$here/io.sh" "$build"
echo
echo "## Surface remeshing (bench/remesh.sh)"
bash "$here/remesh.sh" "$build"
echo
echo "## Volume meshing (bench/tet.sh)"
bash "$here/tet.sh" "$build"
echo
echo "## Volume meshes that follow the spacing (bench/tet_band.sh)"
bash "$here/tet_band.sh" "$build"
echo
echo "## Surface intersection (bench/intersect.sh)"
bash "$here/intersect.sh" "$build"
echo
echo "## Extraction from a velocity cube (bench/extract.sh)"
bash "$here/extract.sh" "$build"
echo
echo "## Claudius chain (bench/claudius.sh)"
bash "$here/claudius.sh" "$build"
echo
echo "## Pictures (bench/view.sh)"
bash "$here/view.sh" "$build"
