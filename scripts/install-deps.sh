#!/usr/bin/env bash
# Installs every Debian package rescuemap needs (as root, on Debian 12).
#   scripts/install-deps.sh          build + run dependencies
#   scripts/install-deps.sh --test   also what the test suite needs (clang for the
#                                    fuzzers, pcl-tools for interoperability, chromium
#                                    for the browser test, wrk for the load test)
#   scripts/install-deps.sh --peers  also the peer libraries the optional peer benchmarks
#                                    (bench_icp_peers: PCL, Open3D) are built against;
#                                    about 460 packages (VTK, Qt, MPI), so opt-in only
#                                    and never in CI (docs/benchmarks.md)
# --test and --peers may be combined.
# Does nothing when everything is installed already, so it is cheap to call twice.
set -euo pipefail

BUILD_PKGS=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libnanoflann-dev libann-dev libflann-dev libtbb-dev
  libcli11-dev libyaml-cpp-dev nlohmann-json3-dev libspdlog-dev libfmt-dev
  libcpp-httplib-dev libboost-dev liblzf-dev libpng-dev liboctomap-dev
  libbz2-dev liblz4-dev libzstd-dev libsqlite3-dev zlib1g-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  nodejs npm
)
TEST_PKGS=(
  clang libclang-rt-14-dev curl python3
  pcl-tools
  chromium
  wrk
  python3-rosbag python3-roslz4 python3-sensor-msgs python3-nav-msgs python3-tf2-msgs
)

PEER_PKGS=(libopen3d-dev libpcl-dev)

test_mode=0
want=("${BUILD_PKGS[@]}")
for arg in "$@"; do
  case "$arg" in
    --test) test_mode=1; want+=("${TEST_PKGS[@]}") ;;
    --peers) want+=("${PEER_PKGS[@]}") ;;
    *) echo "usage: scripts/install-deps.sh [--test] [--peers]" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${want[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# node/npm may come from elsewhere (e.g. a newer Node.js already on the machine).
if command -v node >/dev/null && command -v npm >/dev/null; then
  missing=("${missing[@]/nodejs/}"); missing=("${missing[@]/npm/}")
fi
missing=($(printf '%s\n' "${missing[@]}" | grep -v '^$' || true))
if ((${#missing[@]})); then
  echo "install-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  echo "install-deps: all ${#want[@]} packages present"
fi
# The MCAP reader the bag tests check our MCAP writer with (@mcap/core, tests/bag/fixtures).
if [[ $test_mode == 1 && ! -d "$(dirname "$0")/../tests/bag/fixtures/node_modules/@mcap/core" ]]; then
  (cd "$(dirname "$0")/../tests/bag/fixtures" && npm ci --no-audit --no-fund)
fi
