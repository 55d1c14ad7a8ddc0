#!/usr/bin/env bash
# One command for a fresh Debian 12 machine (as root): installs the dependencies,
# builds rescuemap in Release, and runs the main job on the built-in default.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build_web.sh   # the browser viewer (web/dist), served by `rescuemap serve`
scripts/build.sh release
mkdir -p out
# Built-in default: a small generated cloud described by `rescuemap info`.
awk 'BEGIN { for (i = 0; i < 2000; ++i) { a = i * 0.00314159; printf "%.4f %.4f %.4f\n", 2*cos(a), 2*sin(a), 0.001*i } }' > out/helix.xyz
build/release/apps/rescuemap/rescuemap info out/helix.xyz
