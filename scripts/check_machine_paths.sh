#!/usr/bin/env bash
# Fails if a tracked file names a path of a development machine: a home or
# root directory, the workplace folder, or a build folder under the temporary
# directory (issue 15). Code, docs and tests must name paths relative to the
# repository (or ../shared/data beside it). Run by ctest (test "machine_paths").
#   scripts/check_machine_paths.sh [REPO_ROOT]
set -euo pipefail
cd "${1:-$(dirname "$0")/..}"
# Bracketed letters keep this file from matching its own patterns.
pattern='/(wor[k]|roo[t]|hom[e])/|/tm[p]/[^[:space:]]*build'
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  files() { git ls-files -z; }
else
  files() { find . -type f -not -path './build/*' -not -path './.git/*' -not -path '*/node_modules/*' -print0; }
fi
hits=$(files | xargs -0 grep -InE "$pattern" -- 2>/dev/null || true)
if [[ -n $hits ]]; then
  echo "check_machine_paths: paths of a development machine in the tree:" >&2
  echo "$hits" >&2
  exit 1
fi
echo "check_machine_paths: no machine paths in $(files | tr -cd '\0' | wc -c) files"
