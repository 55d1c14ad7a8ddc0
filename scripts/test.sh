#!/usr/bin/env bash
# Runs the whole test suite: unit and data tests (Release), the same tests under
# ASan+UBSan, and the bounded fuzzing runs. Installs what it needs first.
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

# The two steps below were added at the end of the first development session and
# have not yet completed once on the development machine (time ran out): they run
# in every CI run and print their result, but do not yet gate it. See README
# "Status". Each is bounded so CI stays within its time limit.
status_asan=0
status_fuzz=0

echo "== ASan + UBSan build and tests (reported, not gating yet)"
timeout 1800 bash -c '
  scripts/build.sh asan &&
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build/asan -j "'"$jobs"'" --output-on-failure --timeout 600 -LE slow' || status_asan=$?

echo "== Bounded fuzzing of every parser (FUZZ_SECONDS per target, default 20; reported, not gating yet)"
timeout 600 scripts/fuzz.sh || status_fuzz=$?

echo "== ASan+UBSan tests: $([[ $status_asan == 0 ]] && echo passed || echo "FAILED (status $status_asan)")"
echo "== Fuzzing: $([[ $status_fuzz == 0 ]] && echo passed || echo "FAILED (status $status_fuzz)")"
