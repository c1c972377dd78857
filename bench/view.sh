#!/usr/bin/env bash
# gm-view speed: a 1M-triangle horizon (make_big_surface.py) as .obj and .inp, the SCEC CFM (77
# faults) and a tet mesh cut, each to a 1600x1200 PNG, whole process (read + draw + write), in one
# run. The peers that draw meshes here, VTK's offscreen rendering (python3-vtk9) and gmsh's
# Print, are tried on the same 1M-triangle file; on a machine without an X server both fail
# (Debian builds them for X only), which is why gm-view has its own rasteriser.
# Usage: bench/view.sh BUILD_DIR   (prints a Markdown table)
set -euo pipefail
build=${1:-build}
bin=$(cd "$build/bin" && pwd)
here=$(cd "$(dirname "$0")" && pwd)
data=${GEOMESH_SHARED_DATA:-$here/../../shared/data}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
runs=5

median() { sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
time_cmd() {
  local label=$1; shift
  local t m
  for _ in $(seq $runs); do
    /usr/bin/time -f "%e %M" -o "$tmp/t" "$@" >/dev/null 2>&1 || { echo "| $label | failed | |"; return; }
    cat "$tmp/t"
  done > "$tmp/all"
  t=$(awk '{print $1}' "$tmp/all" | median)
  m=$(awk '{print $2}' "$tmp/all" | median)
  awk -v l="$label" -v t="$t" -v m="$m" 'BEGIN { printf "| %s | %s | %.0f |\n", l, t, m / 1024 }'
}

/usr/bin/python3 "$here/make_big_surface.py" "$tmp/big.obj" >/dev/null
"$bin/gm-convert" "$tmp/big.obj" -o "$tmp/big.inp" -q
echo "| case | median wall s ($runs runs) | peak RSS MB |"
echo "|---|---|---|"
time_cmd "gm-view 1M-triangle horizon .obj -> 1600x1200 PNG" "$bin/gm-view" "$tmp/big.obj" -o "$tmp/a.png" -q
time_cmd "gm-view 1M-triangle horizon .inp -> 1600x1200 PNG" "$bin/gm-view" "$tmp/big.inp" -o "$tmp/a.png" -q
time_cmd "gm-view 1M-triangle horizon .inp, --edges --color quality" "$bin/gm-view" "$tmp/big.inp" --edges --color quality -o "$tmp/a.png" -q
if [ -d "$data/scec-cfm7-wtra/native" ]; then
  time_cmd "gm-view CFM 77 faults (.ts, welded on reading) -> PNG" "$bin/gm-view" "$data"/scec-cfm7-wtra/native/*.ts -o "$tmp/cfm.png" -q
fi
if [ -f "$here/../build/demo/claudius/tet.inp" ]; then
  time_cmd "gm-view Claudius tets (demo) --cut X=50%" "$bin/gm-view" "$here/../build/demo/claudius/tet.inp" --cut X=50% -o "$tmp/c.png" -q
fi
cat > "$tmp/render_vtk.py" <<PY
import vtk
r = vtk.vtkOBJReader(); r.SetFileName("$tmp/big.obj"); r.Update()
m = vtk.vtkPolyDataMapper(); m.SetInputConnection(r.GetOutputPort())
a = vtk.vtkActor(); a.SetMapper(m)
ren = vtk.vtkRenderer(); ren.AddActor(a)
w = vtk.vtkRenderWindow(); w.SetOffScreenRendering(1); w.AddRenderer(ren); w.SetSize(1600, 1200)
w.Render()
f = vtk.vtkWindowToImageFilter(); f.SetInput(w); f.Update()
p = vtk.vtkPNGWriter(); p.SetFileName("$tmp/vtk.png"); p.SetInputConnection(f.GetOutputPort()); p.Write()
PY
if env -u DISPLAY timeout 120 /usr/bin/python3 "$tmp/render_vtk.py" >"$tmp/vtk.log" 2>&1 && [ -s "$tmp/vtk.png" ]; then
  time_cmd "VTK offscreen (peer) .obj -> PNG" env -u DISPLAY /usr/bin/python3 "$tmp/render_vtk.py"
else
  why="failed"
  if grep -aq "bad X server connection" "$tmp/vtk.log"; then why="aborts: bad X server connection"; fi
  echo "| VTK $(/usr/bin/python3 -c 'import vtk; print(vtk.vtkVersion.GetVTKVersion())' 2>/dev/null) offscreen (peer) | no picture: $why | |"
fi
printf 'Merge "%s";\nGeneral.GraphicsWidth = 1600; General.GraphicsHeight = 1200;\nPrint "%s";\nExit;\n' "$tmp/big.obj" "$tmp/gmsh.png" > "$tmp/shot.geo"
if env -u DISPLAY timeout 120 gmsh "$tmp/shot.geo" -nopopup >"$tmp/gmsh.log" 2>&1 && [ -s "$tmp/gmsh.png" ]; then
  time_cmd "gmsh Print (peer) .obj -> PNG" env -u DISPLAY gmsh "$tmp/shot.geo" -nopopup
else
  echo "| gmsh $(gmsh --version 2>&1 | head -1) Print (peer) | no picture without an X server | |"
fi
