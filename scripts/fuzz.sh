#!/usr/bin/env bash
# make fuzz: coverage-guided fuzzing of every reader (fuzz/fuzz_reader.cpp) with clang's libFuzzer,
# AddressSanitizer and UBSan, each target for FUZZ_SECONDS (default 600) from a seed corpus made of
# the public data (../shared/data, read in place) and small files written by geomesh itself.
# Every input that fails is copied to tests/fuzz/<target>/, which `make test` replays
# (fuzz_regressions_<target>); the script then exits 1.
#   scripts/fuzz.sh [TARGET...]      env: FUZZ_SECONDS, FUZZ_JOBS (targets at once), BUILD
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD:-$here/build}
out=$here/build-fuzz
seconds=${FUZZ_SECONDS:-600}
jobs=${FUZZ_JOBS:-1}
data=${GEOMESH_SHARED_DATA:-$here/../shared/data}
all=(inp obj off stl ply ts ml gri polygon picks_csv picks_vs picks_irap voxet cube_json segy)
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=("${all[@]}")

cmake -S "$here" -B "$out" -DGEOMESH_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 >/dev/null
cmake --build "$out" -j"$(nproc)" --target $(printf 'fuzz_%s ' "${targets[@]}") >/dev/null

# --- seeds ---------------------------------------------------------------------------------------
seed() {  # seed TARGET FILE...: copy (at most 200 KB each) into the target's corpus
  local t=$1; shift
  mkdir -p "$out/corpus/$t"
  for f in "$@"; do
    [ -f "$f" ] || continue
    [ "$(stat -c %s "$f")" -le 204800 ] || continue
    cp "$f" "$out/corpus/$t/seed_$(basename "$f")" 2>/dev/null || true
  done
}
gen=$out/seeds
mkdir -p "$gen"
if [ -d "$data" ]; then
  mapfile -t ts < <(find "$data" -iname '*.ts' -size -200k | sort | head -40)
  seed ts "${ts[@]}"
  seed ml $(find "$data" -iname '*.ml' -size -200k | sort)
  seed gri $(find "$data" -iname '*.gri' -size -200k | sort)
  seed polygon $(find "$data" -iname '*.pol' | sort) $(find "$data" -iname '*.xyz' -size -200k | sort)
  seed picks_csv $(find "$data/implicit-benchmark" -iname '*.csv' -size -200k | sort)
  seed picks_vs $(find "$data" -iname '*.vs' -size -200k | sort)
  seed voxet $(find "$data" -iname '*.vo' -size -200k | sort)
  segy=$(find "$data" -iname '*.segy' -o -iname '*.sgy' | sort | head -1)
  if [ -n "$segy" ]; then  # the first two inlines: a valid small cube
    n=$(od -An -j3220 -N2 --endian=big -tu2 "$segy" | tr -d ' ')
    head -c $((3600 + 2 * 75 * (240 + 4 * n))) "$segy" > "$gen/small.segy"
    seed segy "$gen/small.segy"
  fi
  first_ts=${ts[0]:-}
  if [ -n "$first_ts" ] && [ -x "$build/bin/gm-convert" ]; then
    for f in inp obj off stl ply; do
      "$build/bin/gm-convert" "${ts[@]:0:3}" -o "$gen/model.$f" -q 2>/dev/null && seed "$f" "$gen/model.$f"
    done
    "$build/bin/gm-convert" "$first_ts" -o "$gen/binary.stl" --binary -q 2>/dev/null && seed stl "$gen/binary.stl"
    "$build/bin/gm-convert" "$first_ts" -o "$gen/binary.ply" --binary -q 2>/dev/null && seed ply "$gen/binary.ply"
  fi
fi
printf '0 0\n1000 0\n1000 800\n0 800\n999 999 999\n' > "$gen/square.pol"; seed polygon "$gen/square.pol"
printf 'X;Y;Z;Strati\n0;0;-100;A\n100;0;-101;A\n0;100;-99;A\n50;50;-300;B\n150;50;-310;B\n' > "$gen/picks.csv"; seed picks_csv "$gen/picks.csv"
printf '0 0 -100\n100 0 -101\n0 100 -99\n999 999 999\n50 50 -300\n' > "$gen/picks.poi"; seed picks_irap "$gen/picks.poi"
printf 'GOCAD VSet 1\nHEADER {\nname: p\n}\nVRTX 1 0 0 -100\nVRTX 2 100 0 -101\nPVRTX 3 0 100 -99 7\nEND\n' > "$gen/picks.vs"; seed picks_vs "$gen/picks.vs"
printf '{"dims": [8, 8, 16], "origin": [0, 0, 0], "spacing": [25, 25, 10], "dtype": "float32",\n "endian": "little", "order": "x-fastest", "z_positive": "down", "properties": {"vp": "values.raw"}}\n' > "$gen/cube.json"; seed cube_json "$gen/cube.json"
printf 'GOCAD Voxet 1\nHEADER {\nname: v\n}\nAXIS_O 0 0 0\nAXIS_U 175 0 0\nAXIS_V 0 175 0\nAXIS_W 0 0 150\nAXIS_MIN 0 0 0\nAXIS_MAX 1 1 1\nAXIS_N 8 8 16\nPROPERTY 1 vp\nPROP_ESIZE 1 4\nPROP_ETYPE 1 IEEE\nPROP_FILE 1 values@@\nEND\n' > "$gen/cube.vo"; seed voxet "$gen/cube.vo"

# --- runs ----------------------------------------------------------------------------------------
run_target() {
  local t=$1 log=$out/logs/$1.log
  rm -rf "$out/artifacts/$t"  # only this run's failures are counted and kept
  mkdir -p "$out/artifacts/$t" "$out/logs" "$out/corpus/$t"
  "$out/bin/fuzz_$t" "$out/corpus/$t" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2560 \
    -max_len=131072 -print_final_stats=1 -artifact_prefix="$out/artifacts/$t/" >"$log" 2>&1 || true
}
export -f run_target
export out seconds
printf '%s\n' "${targets[@]}" | xargs -P "$jobs" -I{} bash -c 'run_target {}'

failed=0
echo "| target | seconds | runs | coverage (edges) | corpus | failures kept |"
echo "|---|---|---|---|---|---|"
for t in "${targets[@]}"; do
  log=$out/logs/$t.log
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  cov=$(grep -E '^#[0-9]+' "$log" | tail -1 | grep -o 'cov: [0-9]*' | grep -o '[0-9]*' || echo "?")
  corp=$(find "$out/corpus/$t" -type f | wc -l)
  kept=0
  for a in "$out/artifacts/$t"/*; do
    [ -f "$a" ] || continue
    mkdir -p "$here/tests/fuzz/$t"
    cp "$a" "$here/tests/fuzz/$t/$(basename "$a")"
    kept=$((kept + 1))
  done
  [ "$kept" -gt 0 ] && failed=1
  echo "| $t | $seconds | $runs | $cov | $corp | $kept |"
done
exit $failed
