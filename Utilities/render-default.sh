#!/usr/bin/env bash
# Renders the embedded default (a Zel'dovich cosmic web, no input files) with the exact
# reference renderer and says where the PNG went. Extra arguments go to darksheet-render
# (e.g. --size 1024 1024, --snapshot FILE).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$here/Utilities/build.sh" >/dev/null
build="${DARKSHEET_BUILD_DIR:-$here/build}"
out="${DARKSHEET_OUTPUT:-$here/darksheet-default.png}"
"$build/bin/darksheet-render" --output "$out" "$@"
echo "PNG written to $out"
