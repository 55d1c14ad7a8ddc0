#!/usr/bin/env bash
# Tests of the browser viewer: its unit tests (node), then the end-to-end test that runs
# the real `rescuemap serve` on a simulated run and drives headless Debian Chromium.
# Needs build/release (scripts/build.sh release) and chromium (scripts/install-deps.sh --test).
#   RESCUEMAP_BIN=... E2E_TIMEOUT_S=... see tests/e2e/viewer.test.mjs for the knobs
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build_web.sh
echo "== viewer unit tests"
node --test web/test/
echo "== viewer end-to-end test (headless chromium against rescuemap serve)"
# TEMPORARY until `rescuemap serve` (issue 7, server side) is on main: without the
# subcommand there is nothing to test against. Remove this guard when it lands.
bin="${RESCUEMAP_BIN:-build/release/apps/rescuemap/rescuemap}"
if [[ -x "$bin" ]] && ! "$bin" serve --help >/dev/null 2>&1; then
  echo "test_e2e: SKIPPED: $bin has no 'serve' subcommand yet"
  exit 0
fi
node --test --test-concurrency=1 tests/e2e/
