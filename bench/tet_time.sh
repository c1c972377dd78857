#!/usr/bin/env bash
# gm-tet's time against its engine's (issue 18: (engine + optimise) / engine at most 1.5), two
# binaries side by side: on the surfaces of bench/tet_band.sh (the layered cake at 60 m, the demo
# box at 150 m, RING A1, A2, A4 at 300 m), `gm-tet --spacing H` run RUNS times with each binary,
# alternated (single runs on this machine vary by 20-50%: only alternated medians compare), and
# the median seconds of gm-tet's report printed, with the output compared byte for byte.
# Usage: bench/tet_time.sh BUILD_DIR GM_TET_A GM_TET_B [RUNS]   (Markdown on stdout)
# BUILD_DIR's gm-intersect and gm-remesh make the surfaces. Environment: GEOMESH_SHARED_DATA
# (default ../shared/data), CASES (default "cake box A1 A2 A4").
set -euo pipefail
build=${1:?usage: tet_time.sh BUILD_DIR GM_TET_A GM_TET_B [RUNS]}
a=${2:?}
b=${3:?}
runs=${4:-7}
here=$(cd "$(dirname "$0")" && pwd)
bin=$(cd "$build/bin" && pwd)
data=${GEOMESH_SHARED_DATA:-$here/../../shared/data}
cases=${CASES:-cake box A1 A2 A4}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# shellcheck source=bench/issue18_surfaces.sh
source "$here/issue18_surfaces.sh"

echo "Machine: $(nproc) cores. A: \`$a\`, B: \`$b\`; median of $runs alternated runs each."
echo
echo "| surface | engine s A / B | optimise s A / B | change | (engine + optimise) / engine A / B | same output |"
echo "|---|---|---|---|---|---|"
for c in $cases; do
  read -r inp h <<< "$(surface "$c")"
  : > "$tmp/a.txt"
  : > "$tmp/b.txt"
  for _ in $(seq "$runs"); do
    for w in a b; do
      tool=$a
      [[ $w == b ]] && tool=$b
      "$tool" "$inp" --spacing "$h" -o "$tmp/$w.vtu" --report "$tmp/$w.json" -q 2> /dev/null
      /usr/bin/python3 -c "import json,sys; s=json.load(open(sys.argv[1]))['tet']['seconds']; print(s['engine'], s['optimise'])" \
        "$tmp/$w.json" >> "$tmp/$w.txt"
    done
  done
  same=no
  cmp -s "$tmp/a.vtu" "$tmp/b.vtu" && same=yes
  /usr/bin/python3 - "$c" "$h" "$same" "$tmp/a.txt" "$tmp/b.txt" << 'EOF'
import sys
import numpy as np
name, h, same = sys.argv[1:4]
A, B = (np.loadtxt(f, ndmin=2) for f in sys.argv[4:6])
ma, mb = np.median(A, 0), np.median(B, 0)
print("| %s @ %s m | %.2f / %.2f | %.3f / %.3f | %+.0f%% | %.2f / %.2f | %s |" % (
    name, h, ma[0], mb[0], ma[1], mb[1], 100 * (mb[1] / ma[1] - 1),
    np.median(1 + A[:, 1] / A[:, 0]), np.median(1 + B[:, 1] / B[:, 0]), same))
EOF
done
