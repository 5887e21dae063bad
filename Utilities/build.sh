#!/usr/bin/env bash
# Installs what is missing, then configures and builds DarkSheet (Release) in ./build.
# Usage: Utilities/build.sh [extra cmake arguments]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$here/Utilities/install-deps.sh"
build="${DARKSHEET_BUILD_DIR:-$here/build}"
mkdir -p "$build"
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release "$@" >"$build/configure.log" 2>&1 \
  || { cat "$build/configure.log"; echo "build.sh: configure failed" >&2; exit 1; }
cmake --build "$build" -j "$(nproc)"
