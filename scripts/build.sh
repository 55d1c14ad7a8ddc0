#!/usr/bin/env bash
# Configures and builds one build tree.
#   scripts/build.sh            Release build in build/release
#   scripts/build.sh asan       AddressSanitizer + UBSan build of the tests in build/asan
set -euo pipefail
cd "$(dirname "$0")/.."
kind="${1:-release}"
jobs="${JOBS:-$(nproc)}"
case "$kind" in
  release) cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release ;;
  asan)    cmake -S . -B build/asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRESCUEMAP_SANITIZE=ON \
                 -DRESCUEMAP_BUILD_BENCH=OFF ;;
  *) echo "usage: scripts/build.sh [release|asan]" >&2; exit 2 ;;
esac
cmake --build "build/$kind" -j "$jobs"
