# Sourced by bench/tet_band.sh and bench/tet_time.sh: the surfaces of issue 18, remeshed at their
# spacing H. Needs $bin (gm-intersect, gm-remesh), $here (bench/), $data (../shared/data) and
# $tmp (a scratch directory).
# shellcheck shell=bash disable=SC2154
surface() {  # surface CASE -> prints "INP H"; CASE: cake, box, A1, A2, A4
  case $1 in
    cake)
      "$bin/gm-intersect" "$here/../examples/layered/horizons.ts" "$here/../examples/layered/fault.ts" \
        --box 100,100,-1900,3900,2900,-600 --spacing 60 -o "$tmp/cake.inp" -q
      "$bin/gm-remesh" "$tmp/cake.inp" --spacing 60 -o "$tmp/cake_60.inp" -q
      echo "$tmp/cake_60.inp 60" ;;
    box)
      "$bin/gm-remesh" "$here/../examples/box/layers.inp" --spacing 150 -o "$tmp/box_150.inp" -q
      echo "$tmp/box_150.inp 150" ;;
    A*)
      local model=$data/ringmesh-models/model$1.ml
      if [[ ! -f $model ]]; then
        echo "$(basename "$0"): $model is absent" >&2
        return 1
      fi
      "$bin/gm-remesh" "$model" --spacing 300 -o "$tmp/$1_300.inp" -q
      echo "$tmp/$1_300.inp 300" ;;
  esac
}
