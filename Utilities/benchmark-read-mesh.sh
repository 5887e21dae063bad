#!/usr/bin/env bash
# Benchmark (not a test): reading + meshing synthetic Zel'dovich snapshots of 64^3, 128^3
# and 256^3 particles, mesh memory, and reference-render times; prints markdown tables
# with the machine and the goals (128^3 read + meshed in <= 3 s, <= 200 bytes per
# particle). Arguments go to darksheet-benchmark-read (--sizes 64,128 --runs 5
# --part read|render --smp STDThread ...; --help lists them). 256^3 needs about 5 GB of
# RAM and a few minutes.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${DARKSHEET_BUILD_DIR:-$here/build}"
cmake --build "$build" -j "${DARKSHEET_BUILD_JOBS:-2}" --target darksheet-benchmark-read >&2
# The executable finds the DarkSheet VTK modules next to the plugin through its build RPATH.
exec "$build/bin/darksheet-benchmark-read" "$@"
