#!/usr/bin/env bash
# Builds the browser viewer into web/dist (three.js bundled with esbuild, so nothing is
# loaded from the network at run time). Installs the npm packages from
# web/package-lock.json first (npm ci), unless node_modules already matches the lock.
set -euo pipefail
cd "$(dirname "$0")/../web"
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "build_web: node and npm are needed (scripts/install-deps.sh installs them)" >&2
  exit 2
fi
stamp=node_modules/.rescuemap-lock.sha256
if [[ -f package-lock.json ]]; then
  want="$(sha256sum package-lock.json | cut -d' ' -f1)"
  if [[ ! -f "$stamp" || "$(cat "$stamp")" != "$want" ]]; then
    npm ci --no-audit --no-fund
    echo "$want" > "$stamp"
  fi
else
  npm install --no-audit --no-fund
fi
node build.mjs
