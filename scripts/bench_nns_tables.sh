#!/usr/bin/env bash
# Reproduces the thesis's three NNS tables (SYSTEM.md §3) with rescuemap bench-nns
# on 3dtk_dat and prints them as markdown (median of RUNS runs; cells show
# "median (runs)"). Also writes the two figures as SVG.
#   scripts/bench_nns_tables.sh [BUILD_DIR=build/release] [OUT_DIR=build/bench-nns] [RUNS=5] [THREADS=1]
# Environment: ALGOS (default kdtree,nanoflann,ann,flann), DATA (default ../shared/data),
# CLOCK (wall or cpu, default wall; cpu = thread CPU time, for a loaded machine, THREADS=1 only).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build/release}
OUT=${2:-build/bench-nns}
RUNS=${3:-5}
THREADS=${4:-1}
ALGOS=${ALGOS:-kdtree,nanoflann,ann,flann}
DATA=${DATA:-../shared/data}
CLOCK=${CLOCK:-wall}
EXE="$BUILD/apps/rescuemap/rescuemap"
D="$DATA/3dtk_dat"
mkdir -p "$OUT"
COMMON=(--min-range 0.48 --max-range 30 --algorithms "$ALGOS" --threads "$THREADS" --runs "$RUNS" --clock "$CLOCK")
MODEL=(--model "$D/scan000.3d,$D/scan001.3d,$D/scan002.3d")
QUERIES=(--queries "$D/scan001.3d" --queries-pose "$D/scan001.pose")

# Table 1: build times for 10k / 50k / 100k / 200k model points.
for n in 10000 50000 100000 200000; do
  "$EXE" bench-nns "${MODEL[@]}" "${QUERIES[@]}" --points "$n" --mode nn --radius-mm 100 \
    --lower 1000 --upper 1000 --step 1000 "${COMMON[@]}" --log "$OUT/build_$n.csv" > /dev/null
done
# Tables 2 and 3: 10k / 20k / 60k / 100k queries against scan000, 10 mm and 100 mm, nn and radius.
for mm in 10 100; do
  for mode in nn radius; do
    for range in "10000 20000 10000" "60000 100000 40000"; do
      set -- $range
      "$EXE" bench-nns --model "$D/scan000.3d" "${QUERIES[@]}" --mode "$mode" --radius-mm "$mm" \
        --lower "$1" --upper "$2" --step "$3" "${COMMON[@]}" --log "$OUT/query_${mode}_${mm}_$1.csv" > /dev/null
    done
  done
done
# Figures: query time against the number of queries (direct NN at 100 mm, radius at 10 mm).
"$EXE" bench-nns --model "$D/scan000.3d" "${QUERIES[@]}" --mode nn --radius-mm 100 --lower 10000 --upper 100000 \
  --step 10000 "${COMMON[@]}" --log "$OUT/plot_nn_100.csv" --plot "$OUT/nns_nn_100mm.svg" > /dev/null
"$EXE" bench-nns --model "$D/scan000.3d" "${QUERIES[@]}" --mode radius --radius-mm 10 --lower 10000 --upper 100000 \
  --step 10000 "${COMMON[@]}" --log "$OUT/plot_radius_10.csv" --plot "$OUT/nns_radius_10mm.svg" > /dev/null

echo "### Build time (ms) by number of model points"
awk -v what=build -f scripts/bench_nns_format.awk "$OUT"/build_*.csv
for mm in 10 100; do
  echo
  echo "### Query time (ms) by number of queries, ${mm} mm"
  awk -v what=query -f scripts/bench_nns_format.awk "$OUT"/query_nn_"$mm"_*.csv "$OUT"/query_radius_"$mm"_*.csv
done
echo
echo "Figures: $OUT/nns_nn_100mm.svg $OUT/nns_radius_10mm.svg"
