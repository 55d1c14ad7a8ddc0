#!/usr/bin/env bash
# Runs the whole test suite: unit and data tests (Release), the live server's load
# and fault tests, the browser test, the same unit and data tests under ASan+UBSan,
# and the bounded fuzzing runs. Installs what it needs first. Every step gates: the
# first failure stops the run with a non-zero exit.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh --test
jobs="${JOBS:-$(nproc)}"

echo "== Release build and tests"
scripts/build_web.sh
scripts/build.sh release
ctest --test-dir build/release -j "$jobs" --output-on-failure --timeout 900

echo "== Live server: load and fault tests (bounded, loopback only)"
scripts/test_server_load.sh build/release

echo "== Browser viewer tests"
scripts/test_e2e.sh

echo "== ASan + UBSan build (clang) and the same tests under the sanitizers"
scripts/build.sh asan
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build/asan -j "$jobs" --output-on-failure --timeout 900

echo "== Bounded fuzzing of every parser (FUZZ_SECONDS per target, default 30, two at a time)"
FUZZ_SECONDS="${FUZZ_SECONDS:-30}" timeout 900 scripts/fuzz.sh

echo "== All test steps passed"
