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
node --test --test-concurrency=1 tests/e2e/
