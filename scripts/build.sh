#!/usr/bin/env bash
# Configures and builds one build tree.
#   scripts/build.sh            Release build in build/release
#   scripts/build.sh asan       AddressSanitizer + UBSan build of the tests in build/asan
set -euo pipefail
cd "$(dirname "$0")/.."
kind="${1:-release}"
jobs="${JOBS:-$(nproc)}"
# Unity builds of the tests, the CLI and the io layer (RESCUEMAP_UNITY; the
# libraries whose speed is benchmarked stay one file per unit): measured on this
# code, 18 s instead of 65 s CPU for five CLI test files.
unity=-DRESCUEMAP_UNITY=ON
case "$kind" in
  release) cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release $unity ;;
  # The sanitizer build uses clang: it compiles this Eigen-heavy code about twice as
  # fast as GCC with the sanitizers on (measured: 142 s vs 268 s for one minimiser
  # file under load), which keeps CI within its time. -O1 with line tables only: the
  # data tests need some optimisation to run in reasonable time under ASan, and full
  # -g doubles the compile time. Assertions stay on (no NDEBUG), so Eigen's own
  # bounds checks run as well. Nothing in this tree is timed, so every target is
  # a unity build (CMAKE_UNITY_BUILD): 642 s instead of 1142 s CPU for the tree.
  asan)    cmake -S . -B build/asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
                 -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
                 -DRESCUEMAP_SANITIZE=ON -DRESCUEMAP_BUILD_BENCH=OFF $unity -DCMAKE_UNITY_BUILD=ON ;;
  *) echo "usage: scripts/build.sh [release|asan]" >&2; exit 2 ;;
esac
cmake --build "build/$kind" -j "$jobs"
