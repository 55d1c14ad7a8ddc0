#!/usr/bin/env bash
# GICP and point-to-point against Open3D 0.16 on simulated 32-ring LiDAR pairs
# (issue 13; docs/benchmarks.md, "GICP against Open3D"). Writes SEEDS pairs per
# scene (arena, outdoor yard) with bench_lidar_registration, then for every run
# and thread count (1, 2) registers them with rescuemap (bench_icp_pairs) and right
# after with Open3D (bench_icp_peers --pairs), so that both see the same load on a
# shared machine; prints the summary (summarise_pairs.py). Needs a build configured
# with libopen3d-dev installed (scripts/install-deps.sh --peers).
#   [VOXEL=m] bench/peers/run_gicp_vs_open3d.sh BUILD_DIR OUT_DIR [SEEDS=5] [RUNS=3] [extra flags for both, e.g. --fixed]
# VOXEL (default 0 = off): both turns reduced to one centroid per cube of that edge
# before they are written, so both sides register the same reduced pairs.
set -euo pipefail
build="${1:?usage: run_gicp_vs_open3d.sh BUILD_DIR OUT_DIR [SEEDS] [RUNS] [flags]}"
out="${2:?usage: run_gicp_vs_open3d.sh BUILD_DIR OUT_DIR [SEEDS] [RUNS] [flags]}"
seeds="${3:-5}"
runs="${4:-3}"
shift $(( $# < 4 ? $# : 4 ))
extra=("$@")
here="$(cd "$(dirname "$0")" && pwd)"
ours="$build/bench/bench_icp_pairs"
peer="$build/bench/bench_icp_peers"
for b in "$ours" "$peer" "$build/bench/bench_lidar_registration"; do
  [[ -x "$b" ]] || { echo "run_gicp_vs_open3d: $b not built" >&2; exit 2; }
done
mkdir -p "$out"
# Pairs as bench_lidar_registration registers them: 1 m correspondence distance, 50 iterations.
for scene in 0 1; do
  name=$([[ $scene == 0 ]] && echo arena || echo outdoor)
  "$build/bench/bench_lidar_registration" "$seeds" "$scene" 1 0 1.0 50 "${VOXEL:-0}" "$out/$name" > /dev/null
done
rows="$out/rows.tsv"
: > "$rows"
for ((r = 0; r < runs; ++r)); do
  for threads in 1 2; do
    for name in arena outdoor; do
      common=(--pairs "$out/$name" --count "$seeds" --label "$name" --threads "$threads" --runs 1
              --max-dist 1.0 --iterations 50 "${extra[@]}")
      "$ours" "${common[@]}" | grep '^row' >> "$rows"
      OMP_NUM_THREADS="$threads" "$peer" "${common[@]}" | grep '^row' >> "$rows"
    done
  done
done
python3 "$here/summarise_pairs.py" "$rows"
