#!/usr/bin/env bash
# Benchmark (not a test): DarkSheet's GPU mapper (K = 4, 8, 16, 32), the same mapper with
# its exact CPU engine and that engine alone (with its events per second per core) against
# VTK's vtkProjectedTetrahedraMapper, vtkUnstructuredGridVolumeRayCastMapper (Bunyk) and the
# resample-to-image + vtkSmartVolumeMapper route on Zel'dovich meshes of 32^3 and 64^3
# particles: median still-frame time and PSNR against the exact CPU reference; prints one
# markdown table (issue 3). Arguments go to darksheet-benchmark-mappers (--size 512
# --frames 5 --grids 32,64 --timeout 120 ...; --help lists them). Runs under xvfb-run when
# DISPLAY is unset.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${DARKSHEET_BUILD_DIR:-$here/build}"
cmake --build "$build" -j "${DARKSHEET_BUILD_JOBS:-2}" --target darksheet-benchmark-mappers >&2
program="$build/bin/darksheet-benchmark-mappers"
if [ -z "${DISPLAY:-}" ]; then
  # -noreset: Utilities/run-tests.sh says why (clients that reconnect lose to a server reset).
  exec xvfb-run -a -s '-screen 0 1280x1024x24 -noreset' "$program" "$@"
fi
exec "$program" "$@"
