#!/usr/bin/env bash
# One-shot GPU harness. Two steps:
#
#   Utilities/gpu-harness.sh pack          # here: build and bundle what must travel
#   bash .gpu-bundle/gpu-harness.sh run    # on a GPU machine with only a driver
#
# `pack` builds darksheet-egl-render (Release) and copies it with the shared libraries it
# needs (except libc and the GL/EGL driver stack, which the GPU machine provides; the
# glvnd loaders come as Debian packages in .gpu-bundle/debs) into .gpu-bundle/, checked to
# stay under 64 MiB. `run` then prints its tables, the longest step last:
#   correctness: GPU against the exact CPU reference (Zel'dovich 64^3, K covering the
#                depth complexity), against the CPU model of its overflow grid (K = 16,
#                64 slices), race checks (the same frame 10 times, with the GPU's
#                synchronisation and with the spin lock forced);
#   timing:      median frame time at 1920x1080 for 128^3 and 256^3, still (K = 16, 64
#                slices, full resolution; also with the tets built in the geometry shader
#                instead of the set-up pre-pass, with the k-buffer in one draw (no
#                depth-test split), with the list shifted in the buffer instead of held
#                in registers, and with 192 slices), interactive (K = 4,
#                16 slices, LOD 8 px) and interactive on the on-screen path at half
#                resolution (--reduction 2, what the VTK mapper's interactive frames do);
#   quality:     the still settings' PSNR against the reference at 128^3, 1920x1080.
# Each step has a time limit (DARKSHEET_HARNESS_STEP_SECONDS); with $OUT set, the table,
# the steps' logs and the accuracy checks' images are left there too.
# DARKSHEET_HARNESS_QUICK=1 shrinks everything for a dry run on a CPU (llvmpipe).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"

pack()
{
  local root bundle build
  root="$(cd "$here/.." && pwd)"
  bundle="$root/.gpu-bundle"
  build="${DARKSHEET_BUILD_DIR:-$root/build}"
  bash "$root/Utilities/install-deps.sh"
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build "$build" -j "$(nproc)" --target darksheet-egl-render
  rm -rf "$bundle"
  mkdir -p "$bundle/bin" "$bundle/lib" "$bundle/debs"
  cp "$build/bin/darksheet-egl-render" "$bundle/bin/"
  cp "$here/gpu-harness.sh" "$bundle/"
  # Every resolved library except the C runtime and the GL/EGL stack.
  ldd "$build/bin/darksheet-egl-render" | awk '/=> \// {print $3}' | while read -r lib; do
    case "$(basename "$lib")" in
      libc.so*|libm.so*|libmvec.so*|libdl.so*|libpthread.so*|librt.so*|ld-linux*|libGL*|libEGL*|libGLX*|libGLdispatch*|libOpenGL*) ;;
      *) cp -L "$lib" "$bundle/lib/" ;;
    esac
  done
  (cd "$bundle/debs" && apt-get download libegl1 libglvnd0 libopengl0 libgl1 libglx0 >/dev/null 2>&1) \
    || echo "gpu-harness: could not download the glvnd loader packages; the GPU machine must have them" >&2
  local size
  size=$(du -sm "$bundle" | cut -f1)
  echo "gpu-harness: bundle $bundle is ${size} MiB"
  if [ "$size" -ge 64 ]; then
    echo "gpu-harness: bundle over 64 MiB" >&2
    exit 1
  fi
}

run()
{
  local bundle="$here"
  # The glvnd EGL/GL loaders, unless the machine has them (the NVIDIA driver brings only
  # its vendor libraries).
  if ! ldconfig -p 2>/dev/null | grep -q "libEGL.so.1 "; then
    for deb in "$bundle"/debs/*.deb; do
      [ -e "$deb" ] && dpkg -x "$deb" / 2>/dev/null || true
    done
  fi
  command -v ldconfig >/dev/null && ldconfig 2>/dev/null || true
  if [ -f /usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json ] && [ -z "${__EGL_VENDOR_LIBRARY_FILENAMES:-}" ]; then
    export __EGL_VENDOR_LIBRARY_FILENAMES=/usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json
  fi
  export LD_LIBRARY_PATH="$bundle/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  unset DISPLAY
  local exe="$bundle/bin/darksheet-egl-render" work=/tmp/darksheet-harness
  rm -rf "$work" && mkdir -p "$work"
  local quick="${DARKSHEET_HARNESS_QUICK:-0}"
  # Every step runs under its own time limit, so one that hangs (a driver fault, a k-buffer
  # lock that never frees) costs its row, not the rest of the table or the device session.
  local limit="${DARKSHEET_HARNESS_STEP_SECONDS:-150}"
  step() { timeout --signal=KILL "$limit" "$@"; }
  # budget: GPU memory the engine may use per frame (an H100/H200 has 80+ GiB; the
  # default 512 MiB would tile 1920x1080 at K = 16 into ~6 tiles).
  local cgrid=64 csize="256 256" ck=4096 w=1920 h=1080 grids="128 256" frames=5 budget=16384
  local qgrid=128
  if [ "$quick" = 1 ]; then
    cgrid=16 csize="64 64" ck=512 w=160 h=90 grids="16 32" frames=2 budget=512 qgrid=16
  fi
  tables "$exe" "$work" 2>&1 | tee "$work/harness.md"
  # What comes back from the device machine ($OUT: at most 8 files): the table, every
  # step's log in one file, and the images of the two accuracy checks.
  if [ -n "${OUT:-}" ]; then
    mkdir -p "$OUT" # the device machine makes it; a dry run here may name a new folder
    cp "$work/harness.md" "$work/correctness.png" "$work/quality.png" "$OUT/" 2>/dev/null || true
    for log in "$work"/*.log; do
      [ -e "$log" ] && { echo "==> $(basename "$log")"; cat "$log"; }
    done >"$OUT/harness-logs.txt"
  fi
}

# The harness's tables (run() sets the sizes as locals, which bash's dynamic scoping
# passes on here).
tables()
{
  local exe="$1" out="$2" result
  echo "## DarkSheet GPU harness"
  echo
  step "$exe" --grid 16 --size 8 8 --output "$out/probe.png" 2>&1 | grep "EGL\|GL " | sed 's/^/    /' || true
  echo
  echo "| check | setting | result |"
  echo "|---|---|---|"
  result=$(step "$exe" --grid "$cgrid" --box 100000 --size $csize --k "$ck" --slices 64 --reference \
    --output "$out/correctness.png" 2>"$out/correctness.log" | grep "reference check" || echo "FAILED (see correctness.log)")
  echo "| GPU vs exact reference | Zel'dovich ${cgrid}^3, ${csize/ /x}, K=$ck | ${result#reference check: } |"
  # The still settings against the CPU model of the overflow grid (OverflowGridModel.h):
  # the GPU should follow the model's rules up to float rounding.
  result=$(step "$exe" --grid "$cgrid" --box 100000 --size $csize --k 16 --slices 64 --model \
    --output "$out/model.png" 2>"$out/model.log" | grep "model check" || echo "FAILED (see model.log)")
  echo "| GPU vs CPU model of its grid | Zel'dovich ${cgrid}^3, ${csize/ /x}, K=16, 64 slices | ${result#model check: } |"
  result=$(step "$exe" --grid "$cgrid" --size $csize --k 8 --repeat-check 10 --output "$out/race.png" \
    2>"$out/race.log" | grep "repeat check" || echo "FAILED (see race.log)")
  echo "| race check (K=8, grid in use) | same frame 10x | ${result#repeat check: } |"
  # The same with the atomic spin lock forced (the path of GPUs without interlock).
  result=$(DARKSHEET_GL_SPINLOCK=1 step "$exe" --grid "$cgrid" --size $csize --k 8 --repeat-check 10 \
    --output "$out/race-spin.png" 2>"$out/race-spin.log" | grep "repeat check" || echo "FAILED (see race-spin.log)")
  echo "| race check, spin lock forced | same frame 10x | ${result#repeat check: } |"
  echo
  echo "| particles | image | mode | K | slices | LOD px | reduction | median frame ms |"
  echo "|---|---|---|---|---|---|---|---|"
  for g in $grids; do
    # still-gs: the still frame with the tets built in the geometry shader instead of the
    # set-up compute pre-pass (the default), to see what the pre-pass gains on a GPU.
    # still-192: 192 slices, what 40 dB at 256^3 takes (Documentation/benchmarks.md).
    # still-one-draw: the k-buffer in one draw, without the depth test sending the tets
    # beyond each pixel's bound past the list (GPURenderSettings::DepthTestRejection).
    # still-no-split: both k-buffer draws draw every set-up record, none left to one draw
    # alone (GPURenderSettings::SplitRecordsBetweenDraws; the same image).
    # still-shifted-list: the k-buffer's first draw shifts the list in the buffer instead
    # of holding it in registers (GPURenderSettings::RegisterList; the same image).
    # still-walked-range: the depth-range pass walks the set-up records in compute instead
    # of rasterising them (GPURenderSettings::DepthRange; Automatic walks only on software
    # rasterizers, so this row says whether GPUs should too; the same image).
    for mode in still still-gs still-one-draw still-no-split still-shifted-list still-walked-range still-192 interactive interactive-reduced; do
      local k=16 s=64 lod=0 reduction=0 path=""
      case "$mode" in interactive*) k=4; s=16; lod=8 ;; esac
      [ "$mode" = interactive-reduced ] && reduction=2
      [ "$mode" = still-gs ] && path=--geometry-shader
      [ "$mode" = still-one-draw ] && path=--no-depth-rejection
      [ "$mode" = still-no-split ] && path=--no-record-split
      [ "$mode" = still-shifted-list ] && path=--no-register-list
      [ "$mode" = still-walked-range ] && path="--depth-range walk"
      [ "$mode" = still-192 ] && s=192
      local ms
      ms=$(step "$exe" --grid "$g" --size "$w" "$h" --k "$k" --slices "$s" --lod "$lod" --frames "$frames" \
        --reduction "$reduction" --budget-mib "$budget" $path --output "$out/timing-$g-$mode.png" >/dev/null \
        2>"$out/timing-$g-$mode.log"; sed -n 's/.*median \([0-9.]*\) ms.*/\1/p' "$out/timing-$g-$mode.log")
      echo "| ${g}^3 | ${w}x${h} | $mode | $k | $s | $lod | $reduction | ${ms:-FAILED} |"
    done
  done
  # The passes beside the GPU's floors (darksheet-egl-render --calibrate-floor): bare
  # raster, additive and K-slot passes of the same fragments, and the compute walk of the
  # same records without the rasteriser (is a compute rasteriser worth it on this GPU?).
  echo
  echo "Floor calibration, ${qgrid}^3 at ${w}x${h}, K = 16, 64 slices:"
  echo
  echo '```'
  step "$exe" --grid "$qgrid" --size "$w" "$h" --k 16 --slices 64 --frames 2 --budget-mib "$budget" \
    --calibrate-floor --output "$out/floor.png" 2>"$out/floor.log" | sed -n '/^floor calibration/,/resolve/p' ||
    echo "FAILED (see floor.log)"
  echo '```'
  # Last, as the longest step: the still settings' accuracy at full HD (the 40 dB goal)
  # against the CPU reference on all cores (a minute or two at 128^3; 256^3 would take
  # too long for one session).
  echo
  echo "| check | setting | result |"
  echo "|---|---|---|"
  result=$(limit=$((2 * limit)) step "$exe" --grid "$qgrid" --size "$w" "$h" --k 16 --slices 64 \
    --budget-mib "$budget" --reference --output "$out/quality.png" 2>"$out/quality.log" |
    grep "reference check" || echo "FAILED (see quality.log)")
  echo "| still quality vs reference | Zel'dovich ${qgrid}^3, ${w}x${h}, K=16, 64 slices | ${result#reference check: } |"
}

case "${1:-}" in
  pack) pack ;;
  run) run ;;
  *) echo "usage: $0 pack | run" >&2; exit 2 ;;
esac
