#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite. Tests that need a
# display (pvpython, ParaView) run under Xvfb with Mesa llvmpipe when there is no DISPLAY.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$here/Utilities/build.sh"
build="${DARKSHEET_BUILD_DIR:-$here/build}"
cd "$build"
# Serial: the GL tests already use both cores through llvmpipe, and parallel X clients on
# one Xvfb occasionally lose their connection ("bad X server connection"). For that X
# hiccup a failing test is retried once; a test that fails twice fails the run.
if [ -n "${DISPLAY:-}" ]; then
  ctest --output-on-failure --repeat until-pass:2 "$@"
else
  xvfb-run -a -s '-screen 0 1280x1024x24 -nolisten tcp' ctest --output-on-failure \
    --repeat until-pass:2 "$@"
fi
