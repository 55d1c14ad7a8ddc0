#!/usr/bin/env bash
# Builds the libFuzzer targets (one per parser) with clang in build/fuzz and runs
# each for a bounded time, two at a time. Fails on any crash, sanitizer report,
# timeout or out-of-memory.
#   scripts/fuzz.sh                 20 s per target
#   FUZZ_SECONDS=300 scripts/fuzz.sh
# Seed corpora are generated from small slices of ../shared/data (when present) and
# from hand-written files; crashes are kept in build/fuzz/crashes/<target>/.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${FUZZ_SECONDS:-20}"
jobs="${JOBS:-2}"
build=build/fuzz
data=../shared/data

cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DRESCUEMAP_BUILD_FUZZ=ON -DRESCUEMAP_BUILD_TESTS=OFF -DRESCUEMAP_BUILD_BENCH=OFF -DRESCUEMAP_WERROR=OFF >/dev/null
targets=(fuzz_uos fuzz_xyz fuzz_ply fuzz_pcd fuzz_kitti_bin fuzz_pose fuzz_frames fuzz_trajectory
         fuzz_ros1_bag fuzz_mcap fuzz_ros_msg)
targets+=(fuzz_http_target)  # the server's request-target decoder (issue 15)
cmake --build "$build" -j "$jobs" --target "${targets[@]}"

# Seeds: small, so that the fuzzer mutates structure rather than churning through data.
seeds="$build/seeds"
rm -rf "$seeds"
for t in "${targets[@]}"; do mkdir -p "$seeds/$t" "$build/corpus/$t" "$build/crashes/$t"; done
printf '360 x 225\n10.1 0 0\n-5 2.5e1 3\n' > "$seeds/fuzz_uos/header.3d"
printf '1 2 3 0.5\n4 5 6 7\n# comment\n' > "$seeds/fuzz_xyz/xyzi.xyz"
printf 'ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nelement range_grid 2\nproperty list uchar int vertex_indices\nend_header\n1 2 3\n4 5 6\n1 0\n0\n' > "$seeds/fuzz_ply/grid.ply"
printf 'ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty double x\nproperty float y\nproperty uchar z\nproperty list uchar int f\nend_header\n\0\0\0\0\0\0\360?\0\0\200?\1\1\2\0\0\0' > "$seeds/fuzz_ply/binary.ply"
printf 'VERSION .5\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n' > "$seeds/fuzz_pcd/v5.pcd"
printf 'VERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 2\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 1\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA binary\n\0\0\200?\0\0\0@\0\0@@\7\0' > "$seeds/fuzz_pcd/binary.pcd"
printf '\0\0\200?\0\0\0@\0\0@@\0\0\0?' > "$seeds/fuzz_kitti_bin/one.bin"
printf '0 0 100\n0 90 0\n' > "$seeds/fuzz_pose/a.pose"
printf '1 0 0 1\n0 1 0 2\n0 0 1 3\n0 0 0 1\n' > "$seeds/fuzz_pose/m.txt"
printf '1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1 2\n1 0 0 0 0 1 0 0 0 0 1 0 10 20 30 1 1\n' > "$seeds/fuzz_frames/a.frames"
printf '# t x y z qx qy qz qw\n1.0 1 2 3 0 0 0 1\n' > "$seeds/fuzz_trajectory/tum.txt"
printf '1 0 0 1 0 1 0 2 0 0 1 3\n' > "$seeds/fuzz_trajectory/kitti.txt"
printf 'camera 0 0 0 0 0 0 1\nbmesh a.ply 0 0 0 0 0 0 1\n' > "$seeds/fuzz_trajectory/bun.conf"
# Request targets from the attacks of issue 15: percent escapes, traversal, query.
printf '/api/scans/0/points?stride=4&token=ab%%2Bc' > "$seeds/fuzz_http_target/points.txt"
printf '/assets/%%2e%%2E/..%%2fsecret.txt?since=1+2&x' > "$seeds/fuzz_http_target/traversal.txt"
# Hostile and real-world inputs (issue 15, docs/io.md): a PCD whose LZF header claims 1 GB, double
# coordinates, lenient PLY headers, .xyz column layouts, float-range values, a nuScenes-like .bin.
printf 'VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 89478485\nHEIGHT 1\nPOINTS 89478485\nDATA binary_compressed\n\4\0\0\0\374\377\377\77\1\0\0\0' > "$seeds/fuzz_pcd/lzf_lie.pcd"
printf 'VERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n500123.456 5400321.123 312.5\n500124.5 5400322.25 313.125\n' > "$seeds/fuzz_pcd/utm_f8.pcd"
printf 'ply \nformat ascii 1.0\nwuson 1\nelement vertex 2\nproperty double x\nproperty double y\nproperty double z\nend_header\n500123.456 5400321.123 312.5\n1 2 3\n' > "$seeds/fuzz_ply/lenient_double.ply"
printf 'x y z nx ny nz\n1 2 3 0 0 1\n4 5 6 1 0 0\n' > "$seeds/fuzz_xyz/normals_header.xyz"
printf '//X,Y,Z,R,G,B\n1,2,3,255,0,10\n4,5,6,0,128,255\n' > "$seeds/fuzz_xyz/cloudcompare_rgb.xyz"
printf '1 2 3 0 0 1\n4 5 6 0.6 0.8 0\n' > "$seeds/fuzz_xyz/normals_guess.xyz"
printf '1e39 2 3\n4 5 6\n7 8 9\n' > "$seeds/fuzz_xyz/float_range.xyz"
printf '500123.456 5400321.123 312.5\n500124.5 5400322.25 313.125\n' > "$seeds/fuzz_xyz/utm.xyz"
printf '\0\0\200?\0\0\0@\0\0@@\0\0\0?\0\0\200?\0\0\200?\0\0\0@\0\0@@\0\0\0?\0\0\0@' > "$seeds/fuzz_kitti_bin/nuscenes_like.bin"
# Bags: the committed MCAP fixtures, and a small ROS 1 bag from python3-rosbag when it is installed.
cp tests/bag/fixtures/*.mcap "$seeds/fuzz_mcap/"
if /usr/bin/python3 -c 'import rosbag' 2>/dev/null; then
  /usr/bin/python3 tests/bag/fixtures/write_ros1_bag.py synthetic "$seeds/fuzz_ros1_bag/lz4.bag" --compression lz4 --chunk-threshold 3000
  /usr/bin/python3 tests/bag/fixtures/write_ros1_bag.py synthetic "$seeds/fuzz_ros1_bag/bz2.bag" --compression bz2
fi
printf '\x01\x00\x01\x00\x00\x01\x00\x00\x00\x02\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00' > "$seeds/fuzz_ros_msg/cdr_header.bin"
# sensor_msgs/Imu, CDR little-endian (type byte 5 << 1 | 1): identity orientation, zero covariances.
python3 -c 'import struct,sys; sys.stdout.buffer.write(b"\x0b\x00\x01\x00\x00" + struct.pack("<iII", 7, 0, 1) + b"\x00" + b"\x00" * 3 + struct.pack("<4d", 0, 0, 0, 1) + struct.pack("<33d", *([0.0] * 33)))' > "$seeds/fuzz_ros_msg/imu_cdr.bin"
if [[ -d "$data" ]]; then
  head -n 40 "$data/3dtk_dat/scan000.3d" > "$seeds/fuzz_uos/scan000_head.3d"
  head -n 30 "$data/hannover1_scans000-065/scan000.asc" > "$seeds/fuzz_uos/hannover_head.asc"
  head -c 1500 "$data/stanford_bunny/bun000.ply" > "$seeds/fuzz_ply/bun000_head.ply"
  head -n 20 "$data/stanford_bunny/pcl_test_downsampled/bun0.pcd" > "$seeds/fuzz_pcd/bun0_head.pcd"
  cp "$data/3dtk_dat/scan001.pose" "$seeds/fuzz_pose/"
  head -n 3 "$data/3dtk_dat/reference_frames_2009/scan001.frames" > "$seeds/fuzz_frames/scan001_head.frames"
  cp "$data/stanford_bunny/bun.conf" "$seeds/fuzz_trajectory/"
fi
# Binary encodings written by our own writer, when a release build is there.
exe=build/release/apps/rescuemap/rescuemap
if [[ -x "$exe" ]]; then
  printf '1 2 3 0.5\n-4 5 6 1\n0.25 -0.5 7 2\n' > "$seeds/tiny.xyz"
  "$exe" convert "$seeds/tiny.xyz" "$seeds/fuzz_ply/be.ply" --encoding binary_be >/dev/null
  "$exe" convert "$seeds/tiny.xyz" "$seeds/fuzz_pcd/lzf.pcd" --encoding compressed >/dev/null
  "$exe" convert "$seeds/tiny.xyz" "$seeds/fuzz_kitti_bin/tiny.bin" >/dev/null
  rm -f "$seeds/tiny.xyz"
fi

run_one() {
  local t="$1" seconds="$2" build="$3"
  local log="$build/crashes/$t/log.txt"
  if "$build/fuzz/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
       -artifact_prefix="$build/crashes/$t/" -print_final_stats=1 \
       "$build/corpus/$t" "$build/seeds/$t" >"$log" 2>&1; then
    echo "fuzz: $t ok ($(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | awk '{print $2}') runs in ${seconds} s)"
  else
    echo "fuzz: $t FAILED, see $log and $build/crashes/$t/"; tail -n 30 "$log"; return 1
  fi
}
export -f run_one
printf '%s\n' "${targets[@]}" | xargs -P "$jobs" -I{} bash -c 'run_one "$@"' _ {} "$seconds" "$build"
echo "fuzz: all ${#targets[@]} targets ran ${seconds} s without a crash"
