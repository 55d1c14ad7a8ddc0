#!/usr/bin/env bash
# The issue-13 search table: our kd-tree against nanoflann, exact 1-NN, on every real
# cloud of ../shared/data, raw (every return the file holds: 3dtk's no-return points
# at max range, duplicates) and filtered (0.48-30 m, as the NNS tables), plus the
# simulated 32-ring LiDAR pair of docs/benchmarks.md ("kd-tree with duplicates").
# Thread CPU time (robust on the shared machine), median of RUNS runs, the two
# backends interleaved in each run. Prints one markdown row per case.
#   scripts/bench_nns_real.sh [BUILD_DIR=build/release] [RUNS=7] [OUT_DIR=build/bench-nns-real]
# Environment: DATA (default ../shared/data), ALGOS (default kdtree,nanoflann; the
# ratio is column 1 over column 2), CASES (space-separated case names, default all).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build/release}
RUNS=${2:-7}
OUT=${3:-build/bench-nns-real}
DATA=${DATA:-../shared/data}
ALGOS=${ALGOS:-kdtree,nanoflann}
EXE="$BUILD/apps/rescuemap/rescuemap"
mkdir -p "$OUT"
T=$DATA/3dtk_dat
H=$DATA/hannover1_scans000-065
B=$DATA/stanford_bunny
FILTER=(--min-range 0.48 --max-range 30)

# name | radius mm | filter (raw/filtered) | bench-nns arguments (model, queries, poses)
run_case() {
  local name=$1 mm=$2 filt=$3
  shift 3
  local extra=()
  [ "$filt" = filtered ] && extra=("${FILTER[@]}")
  [ "$filt" = sim-filtered ] && extra=(--min-range 0.1)
  local log="$OUT/$name-$filt.csv"
  "$EXE" bench-nns "$@" "${extra[@]}" --algorithms "$ALGOS" --mode nn --radius-mm "$mm" \
    --lower "$QUERIES" --upper "$QUERIES" --step 1 --runs "$RUNS" --threads 1 --clock cpu --log "$log" > /dev/null
  awk -F, -v name="$name" -v filt="$filt" -v mm="$mm" -v algos="$ALGOS" '
    FNR == 1 { next }
    { t[$1, ++n[$1]] = $9 + 0; f[$1] = $10; m = $4; q = $5 }
    function med(a,    k, i, j, x, v) {
      k = n[a]; for (i = 1; i <= k; i++) v[i] = t[a, i]
      for (i = 2; i <= k; i++) { x = v[i]; for (j = i - 1; j >= 1 && v[j] > x; j--) v[j + 1] = v[j]; v[j + 1] = x }
      return k % 2 ? v[(k + 1) / 2] : (v[k / 2] + v[k / 2 + 1]) / 2
    }
    END {
      split(algos, a, ","); x = med(a[1]); y = med(a[2])
      printf "| %s | %s | %s mm | %d | %d | %.2f | %.2f | %.2fx | %s / %s |\n", name, filt, mm, m, q, x, y, y / x, f[a[1]], f[a[2]]
    }' "$log"
}

want() { [ -z "${CASES:-}" ] || [[ " $CASES " == *" $1 "* ]]; }

echo "| cloud | input | max dist | model points | queries | ${ALGOS%%,*} ms | ${ALGOS##*,} ms | ratio | found |"
echo "|---|---|---:|---:|---:|---:|---:|---:|---|"
for filt in raw filtered; do
  if want 3dtk-000-001; then
    QUERIES=81360 run_case 3dtk-000-001 100 $filt --model "$T/scan000.3d" --queries "$T/scan001.3d" \
      --queries-pose "$T/scan001.pose"
  fi
  if want 3dtk-001-002; then
    QUERIES=81360 run_case 3dtk-001-002 100 $filt --model "$T/scan001.3d" --model-pose "$T/scan001.pose" \
      --queries "$T/scan002.3d" --queries-pose "$T/scan002.pose"
  fi
  if want hannover-000-001; then
    # scan000 and scan001 are the same file (the robot stands): every query has a twin at distance 0.
    QUERIES=13725 run_case hannover-000-001 100 $filt --model "$H/scan000.asc" --queries "$H/scan001.asc" \
      --queries-pose "$H/scan001.pose"
  fi
  if want hannover-005-006; then
    # A moving pair: 1.75 m apart by odometry (3-DoF, so queries sit off by the odometry error).
    QUERIES=13560 run_case hannover-005-006 100 $filt --model "$H/scan005.asc" --model-pose "$H/scan005.pose" \
      --queries "$H/scan006.asc" --queries-pose "$H/scan006.pose"
  fi
done
# The bunny has no invalid returns and no scanner origin to range-filter from: raw only.
# bun045 is moved into bun000's frame by bun.conf (bun000's entry is the identity).
# 1 mm is about one point spacing of the bunny scans (~0.8 mm), as 100 mm is about one
# spacing of the 3dtk scans a few metres out (SICK, ~1 degree); BUNNY_MM overrides it.
if want bunny-000-045; then
  QUERIES=40097 run_case bunny-000-045 "${BUNNY_MM:-1}" raw --model "$B/bun000.ply" --queries "$B/bun045.ply" \
    --queries-pose "$B/bun.conf" --queries-pose-name bun045
fi
# Simulated 32-ring LiDAR (bench_lidar_registration writes the pair into the working directory).
if want sim-lidar && [ -x "$BUILD/bench/bench_lidar_registration" ]; then
  sim=$(cd "$BUILD/bench" && pwd)/bench_lidar_registration
  (cd "$OUT" && "$sim" 1 0 1 0 1.0 50 0 lidar > /dev/null)
  for filt in raw sim-filtered; do
    QUERIES=57600 run_case sim-lidar 100 $filt --model "$OUT/lidar_target.xyz" --queries "$OUT/lidar_source.xyz"
  done
fi
