#!/usr/bin/env bash
# One command for a fresh Debian 12 machine (as root): installs the dependencies,
# builds rescuemap in Release, and runs the main job on the built-in default.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build_web.sh   # the browser viewer (web/dist), served by `rescuemap serve`
scripts/build.sh release
mkdir -p out
# Built-in default: simulate the thesis's rescue arena with ground truth, map it with
# odometry, pairwise and metascan, and print their trajectory errors (docs/simulator.md).
build/release/apps/rescuemap/rescuemap demo --out out/demo --report out/demo/report.json
