#!/usr/bin/env bash
# Installs a built tree's library into a scratch prefix and builds and runs the
# consumer project tests/consumer/ against it (find_package(rescuemap REQUIRED),
# two clouds registered with ICP). Checks that the package is complete: the
# exported targets, the headers, the dependencies its config looks up.
#   scripts/test_consumer.sh [build/release]
set -euo pipefail
cd "$(dirname "$0")/.."
tree="${1:-build/release}"
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
cmake --install "$tree" --prefix "$scratch/prefix" >/dev/null
# A consumer with its own compiler settings: no -march=native, no ccache rules of ours.
cmake -S tests/consumer -B "$scratch/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$scratch/prefix" >/dev/null
cmake --build "$scratch/build"
(cd "$scratch/build" && ./register_two_clouds)
