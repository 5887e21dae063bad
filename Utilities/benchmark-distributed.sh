#!/bin/sh
# Distributed Phase Space Volume benchmark (issue 11, sections 2, 4 and 6).
#
# For each grid size and rank count: pvbatch under mpiexec (the script on rank 0, the other
# ranks serve it, as pvserver's do), Zel'dovich N^3 (default seed, z = 0) at SIZE^2, with
# ParaView's data-movement and rendering logs at INFO and /usr/bin/time -v around every rank.
# Then the table (Utilities/benchmark_distributed_table.py says what each column is read from).
# It measures whatever main does when it runs: today the source's output sits on rank 0 and
# ParaView moves the explicit tets to the bricks; with a parallel reader the same columns
# show the parallel state.
#
# Usage: Utilities/benchmark-distributed.sh [out-folder]
# Environment: GRIDS ("128"), RANKS ("1 2 4"), SIZE (512), PLUGIN (build's DarkSheet.so),
#              DUPLICATION=1 also runs Utilities/duplication_factor.py (serial) first,
#              PATHS ("tets"): "tets" shows the explicit tet mesh (BuildMesh on,
#              TetPiecesAsBoxes off: ParaView redistributes tets), "boxes" the particle
#              piece (BuildMesh off: the representation moves Lagrangian boxes to its own
#              bricks), "tetboxes" the tets drawn as boxes (BuildMesh on, TetPiecesAsBoxes
#              on, the default: the reader holds tets, the representation moves boxes), any
#              of them together ("tets boxes tetboxes").
#              Box runs go to n<grid>-p<ranks>-boxes (and -tetboxes) and are compared with
#              the tet runs' 1-rank image and exact reference (run "tets" at 1 rank for those).
#              SNAPSHOT=file reads that snapshot with the parallel reader instead of
#              generating Zel'dovich (GRIDS must be its one grid size; make one with
#              Utilities/write_zeldovich_snapshot.py).
#              REFERENCE=0 skips the exact reference of the 1-rank tet run (at 256^3 it
#              takes longer than all the runs together; the PSNR column is then empty).
# Ranks beyond the cores are oversubscribed; LP_NUM_THREADS=1 keeps llvmpipe to one thread.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
out=${1:-$root/build/benchmark-distributed}
GRIDS=${GRIDS:-128}
RANKS=${RANKS:-"1 2 4"}
SIZE=${SIZE:-512}
PATHS=${PATHS:-tets}
PLUGIN=${PLUGIN:-$root/build/lib/paraview-5.11/plugins/DarkSheet/DarkSheet.so}
[ -f "$PLUGIN" ] || { echo "benchmark-distributed: no plugin at $PLUGIN (build first)" >&2; exit 1; }
mkdir -p "$out"

flags="--oversubscribe"
[ "$(id -u)" = 0 ] && flags="$flags --allow-run-as-root"

if [ "${DUPLICATION:-0}" = 1 ]; then
  pvpython "$here/duplication_factor.py" --plugin "$PLUGIN" --zeldovich $GRIDS \
    | tee "$out/duplication.txt"
fi

for grid in $GRIDS; do
  for path in $PATHS; do
  for ranks in $RANKS; do
    case $path in
      tets) run="$out/n$grid-p$ranks"; buildmesh=on; asboxes=off ;;
      boxes) run="$out/n$grid-p$ranks-boxes"; buildmesh=off; asboxes=on ;;
      tetboxes) run="$out/n$grid-p$ranks-tetboxes"; buildmesh=on; asboxes=on ;;
      *) echo "benchmark-distributed: PATHS holds '$path', not tets, boxes or tetboxes" >&2; exit 1 ;;
    esac
    rm -rf "$run" && mkdir -p "$run"
    reference=
    [ "$ranks" = 1 ] && [ "$path" = tets ] && [ "${REFERENCE:-1}" = 1 ] && reference=--reference
    echo "== Zel'dovich $grid^3 on $ranks rank(s), ${SIZE}^2, $path -> $run"
    start=$(date +%s)
    # Each rank under /usr/bin/time -v, its report named by the rank (OpenMPI's variable).
    LP_NUM_THREADS=1 OMPI_MCA_rmaps_base_oversubscribe=1 \
    PARAVIEW_LOG_DATA_MOVEMENT_VERBOSITY=INFO PARAVIEW_LOG_RENDERING_VERBOSITY=INFO \
    BENCH_RUN="$run" \
      xvfb-run -a -s '-screen 0 1280x1024x24 -noreset' \
      mpiexec $flags -np "$ranks" -x BENCH_RUN -x LP_NUM_THREADS \
        -x PARAVIEW_LOG_DATA_MOVEMENT_VERBOSITY -x PARAVIEW_LOG_RENDERING_VERBOSITY \
        sh -c 'exec /usr/bin/time -v -o "$BENCH_RUN/time.${OMPI_COMM_WORLD_RANK:-0}" "$@"' sh \
        pvbatch --force-offscreen-rendering "$here/benchmark_distributed.py" \
        --plugin "$PLUGIN" --grid "$grid" --size "$SIZE" --out "$run" $reference \
        --build-mesh "$buildmesh" --tets-as-boxes "$asboxes" ${SNAPSHOT:+--snapshot "$SNAPSHOT"} \
        > "$run/log.txt" 2>&1 || echo "   run failed (rc $?): see $run/log.txt"
    echo "   $(($(date +%s) - start)) s wall"
  done
  done
done
/usr/bin/python3 "$here/benchmark_distributed_table.py" "$out" | tee "$out/table.md"
