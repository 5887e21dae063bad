# Tests on several MPI ranks: pvbatch under mpiexec (OpenMPI 4.1), each test at 1, 2 and 3
# ranks where it compares ranks. They run under the ctest driver's display (one Xvfb for
# all ranks) with LP_NUM_THREADS=1, so that llvmpipe does not start 2 threads per rank on
# this 2-core machine. MPIEXEC_PROGRAM, PVSERVER_EXECUTABLE and darksheet_mpiexec_flags
# come from Testing/CMakeLists.txt.
find_program(PVBATCH_EXECUTABLE NAMES pvbatch REQUIRED)

# darksheet_add_mpi_test(NAME <name> SCRIPT <file.py> RANKS <n> [ROOT_SCRIPT]
#                        [NO_DISPLAY_ON_LAST_RANK] [ARGS ...] [PASS <regex>] [TIMEOUT <s>])
# Runs `mpiexec -np <n> pvbatch --symmetric <script> <args>` with DARKSHEET_PLUGIN,
# DARKSHEET_DATA, DARKSHEET_OUTPUT (a directory per test) and DARKSHEET_RANKS in the
# environment. ROOT_SCRIPT drops --symmetric: the script runs on rank 0 only and the other
# ranks serve it, as pvserver's do (what paraview.simple scripts that render expect: with
# --symmetric every rank would drive its own view, and a render that one rank skips, e.g.
# inside SaveScreenshot, leaves the others waiting in a collective). NO_DISPLAY_ON_LAST_RANK
# starts the last rank without DISPLAY (an MPMD command line: `env -u DISPLAY` before its
# pvbatch), as a compute node without an X server. A Python traceback, an AssertionError or
# "FAIL:" / "FAIL [" fails it.
function(darksheet_add_mpi_test)
  cmake_parse_arguments(T "ROOT_SCRIPT;NO_DISPLAY_ON_LAST_RANK" "NAME;SCRIPT;RANKS;PASS;TIMEOUT"
    "ARGS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 600)
  endif()
  set(symmetric --symmetric)
  if(T_ROOT_SCRIPT)
    set(symmetric)
  endif()
  set(out "${DARKSHEET_TEST_OUTPUT_DIR}/${T_NAME}")
  file(MAKE_DIRECTORY "${out}")
  set(pvbatch_args "${PVBATCH_EXECUTABLE}" ${symmetric} --force-offscreen-rendering
    "${CMAKE_CURRENT_SOURCE_DIR}/${T_SCRIPT}" ${T_ARGS})
  if(T_NO_DISPLAY_ON_LAST_RANK)
    math(EXPR with_display "${T_RANKS} - 1")
    set(ranks_command -np ${with_display} ${pvbatch_args} : -np 1 env -u DISPLAY ${pvbatch_args})
  else()
    set(ranks_command -np ${T_RANKS} ${pvbatch_args})
  endif()
  add_test(NAME "MPI.${T_NAME}"
    COMMAND "${MPIEXEC_PROGRAM}" ${darksheet_mpiexec_flags} ${ranks_command})
  set_tests_properties("MPI.${T_NAME}" PROPERTIES
    ENVIRONMENT "DARKSHEET_PLUGIN=$<TARGET_FILE:DarkSheet>;DARKSHEET_DATA=${DARKSHEET_TEST_DATA_DIR};DARKSHEET_OUTPUT=${out};DARKSHEET_RANKS=${T_RANKS};LP_NUM_THREADS=1;OMPI_MCA_rmaps_base_oversubscribe=1"
    FAIL_REGULAR_EXPRESSION "Traceback|AssertionError|FAIL[: []"
    LABELS "mpi;python" TIMEOUT ${T_TIMEOUT} PROCESSORS ${T_RANKS})
  if(T_PASS)
    set_tests_properties("MPI.${T_NAME}" PROPERTIES PASS_REGULAR_EXPRESSION "${T_PASS}")
  endif()
endfunction()

# ---- the parallel reader (pieces, Lagrangian blocks, ghosts) ----
# TestParallelReader.py: the union of the ranks' pieces equals the serial mesh (tets by
# particle IDs, bit-equal densities, ghost flags), for each format; bad input fails on
# every rank with one message (a hang would run into the TIMEOUT).
foreach(ranks 1 2 3)
  darksheet_add_mpi_test(NAME ParallelReader.HDF5.${ranks} SCRIPT TestParallelReader.py
    RANKS ${ranks} ARGS hdf5 PASS "union of ${ranks} pieces == serial mesh" TIMEOUT 300)
endforeach()
foreach(ranks 2 3)
  foreach(mode multifile format2)
    darksheet_add_mpi_test(NAME ParallelReader.${mode}.${ranks} SCRIPT TestParallelReader.py
      RANKS ${ranks} ARGS ${mode} PASS "union of ${ranks} pieces == serial mesh" TIMEOUT 300)
  endforeach()
endforeach()
darksheet_add_mpi_test(NAME ParallelReader.TimeSeries.3 SCRIPT TestParallelReader.py
  RANKS 3 ARGS series PASS "a=0.49[0-9]*: union of 3 pieces == serial mesh" TIMEOUT 300)
foreach(ranks 2 3)
  darksheet_add_mpi_test(NAME ParallelReader.Zeldovich.${ranks} SCRIPT TestParallelReader.py
    RANKS ${ranks} ARGS zeldovich PASS "union of ${ranks} pieces == serial mesh" TIMEOUT 300)
endforeach()
darksheet_add_mpi_test(NAME ParallelReader.EmptyPiece.3 SCRIPT TestParallelReader.py
  RANKS 3 ARGS thin PASS "union of 3 pieces == serial mesh" TIMEOUT 300)
foreach(mode truncated duplicate nan)
  darksheet_add_mpi_test(NAME ParallelReader.${mode}.3 SCRIPT TestParallelReader.py
    RANKS 3 ARGS ${mode} PASS "the same error on all 3 ranks" TIMEOUT 120)
endforeach()
# The same with BuildMesh off (--particle-piece): output 0 is the Lagrangian particle piece;
# the union of the ranks' owned particles is the serial particles bit for bit, each ghost
# plane the next slab's first plane, each piece the first points of its tet piece.
foreach(ranks 1 2 3)
  foreach(mode hdf5 multifile format2 zeldovich)
    darksheet_add_mpi_test(NAME ParallelReader.ParticlePiece.${mode}.${ranks}
      SCRIPT TestParallelReader.py RANKS ${ranks} ARGS ${mode} --particle-piece
      PASS "union of ${ranks} particle pieces == serial particles" TIMEOUT 300)
  endforeach()
endforeach()
darksheet_add_mpi_test(NAME ParallelReader.ParticlePiece.TimeSeries.3 SCRIPT TestParallelReader.py
  RANKS 3 ARGS series --particle-piece
  PASS "a=0.49[0-9]*: union of 3 particle pieces == serial particles" TIMEOUT 300)
darksheet_add_mpi_test(NAME ParallelReader.ParticlePiece.EmptyPiece.3 SCRIPT TestParallelReader.py
  RANKS 3 ARGS thin --particle-piece PASS "union of 3 particle pieces == serial particles"
  TIMEOUT 300)
foreach(mode truncated duplicate nan)
  darksheet_add_mpi_test(NAME ParallelReader.ParticlePiece.${mode}.3 SCRIPT TestParallelReader.py
    RANKS 3 ARGS ${mode} --particle-piece PASS "the same error on all 3 ranks" TIMEOUT 120)
endforeach()
# TestParallelReaderMemory.py: output 0's bytes per owned particle on each rank, tets
# against the particle piece (64^3 Zel'dovich; the numbers are printed).
foreach(ranks 1 3)
  darksheet_add_mpi_test(NAME ParallelReader.Memory.${ranks} SCRIPT TestParallelReaderMemory.py
    RANKS ${ranks} PASS "particle piece: every rank of ${ranks} under its bound" TIMEOUT 300)
endforeach()
# TestExchangeBytes.cxx: the byte all-to-all under the reader's exchange (and the
# representation's box exchange), with ScatterV limits that split buffers into many steps.
add_executable(TestExchangeBytes TestExchangeBytes.cxx)
target_link_libraries(TestExchangeBytes PRIVATE DarkSheet::Filters VTK::ParallelMPI)
set_target_properties(TestExchangeBytes PROPERTIES BUILD_RPATH "${DARKSHEET_PLUGIN_DIR}")
foreach(ranks 1 2 3)
  add_test(NAME MPI.ExchangeBytes.${ranks}
    COMMAND "${MPIEXEC_PROGRAM}" ${darksheet_mpiexec_flags} -np ${ranks}
      $<TARGET_FILE:TestExchangeBytes>)
  set_tests_properties(MPI.ExchangeBytes.${ranks} PROPERTIES
    ENVIRONMENT "OMPI_MCA_rmaps_base_oversubscribe=1"
    PASS_REGULAR_EXPRESSION "ExchangeBytes: 19 cases on ${ranks} ranks, every buffer as sent"
    FAIL_REGULAR_EXPRESSION "FAIL"
    LABELS mpi TIMEOUT 60 PROCESSORS ${ranks})
endforeach()



# ---- mass maps summed across ranks ----
# The GPU mass map and the exact reference in Column Density mode on 1, 2 and 3 ranks, from
# tets and from the Lagrangian particle piece (BuildMesh off: each rank's slab as boxes)
# (TestMassMapRanks.py says what is checked). The 1-rank run writes the single-rank tet
# images that the 2- and 3-rank runs and the particle pieces must reproduce, hence the
# fixture; it also checks the particle piece's Emission-Absorption reference against the
# tet mesh's, bit for bit. The PASS line is printed once every check has run.
set(darksheet_mass_serial "${DARKSHEET_TEST_OUTPUT_DIR}/MassMapRanks1")
darksheet_add_mpi_test(NAME MassMapRanks1 SCRIPT TestMassMapRanks.py RANKS 1
  ARGS --write-serial "${darksheet_mass_serial}" PASS "mass maps across 1 ranks: done")
set_tests_properties(MPI.MassMapRanks1 PROPERTIES FIXTURES_SETUP DarkSheetMassMapSerial)
foreach(ranks 2 3)
  darksheet_add_mpi_test(NAME MassMapRanks${ranks} SCRIPT TestMassMapRanks.py RANKS ${ranks}
    ARGS --serial "${darksheet_mass_serial}" PASS "mass maps across ${ranks} ranks: done")
  set_tests_properties(MPI.MassMapRanks${ranks} PROPERTIES
    FIXTURES_REQUIRED DarkSheetMassMapSerial)
endforeach()
# The same on 3 ranks, the last one without an X display (a compute node): its GPU maps run
# in a headless EGL context (Rendering/PhaseSpaceFilterContext.h), where VTK's X window
# aborted the rank ("bad X server connection"), and must give the same images and mass.
darksheet_add_mpi_test(NAME MassMapRanks3.NoDisplayOnRank2 SCRIPT TestMassMapRanks.py RANKS 3
  NO_DISPLAY_ON_LAST_RANK ARGS --serial "${darksheet_mass_serial}"
  PASS "GL context of .*headless EGL: no X display answers.*mass maps across 3 ranks: done")
set_tests_properties(MPI.MassMapRanks3.NoDisplayOnRank2 PROPERTIES
  FIXTURES_REQUIRED DarkSheetMassMapSerial)



# ---- emission-absorption across ranks (ordered compositing, brick clip) ----
# The one-process screenshot and the exact reference are made first (a fixture); each
# P-rank run compares with them, and checks that its negative control fails. These runs
# take ParaView's path for tets (TetPiecesAsBoxes off: the view redistributes the tets);
# DistributedTetBoxes below takes the default for the reader's own tets (drawn as boxes).
foreach(scene IN ITEMS snapshot zeldovich)
  darksheet_add_mpi_test(NAME DistributedVolume.${scene}.baseline SCRIPT TestDistributedVolume.py
    RANKS 1 ROOT_SCRIPT ARGS --scene ${scene} --write-baseline
    --baseline-dir "${DARKSHEET_TEST_OUTPUT_DIR}/DistributedVolume.${scene}")
  set_tests_properties(MPI.DistributedVolume.${scene}.baseline PROPERTIES
    FIXTURES_SETUP DistributedVolume.${scene})
  foreach(ranks IN ITEMS 2 3)
    darksheet_add_mpi_test(NAME DistributedVolume.${scene}.${ranks}ranks
      SCRIPT TestDistributedVolume.py RANKS ${ranks} ROOT_SCRIPT
      ARGS --scene ${scene} --tets redistributed
      --baseline-dir "${DARKSHEET_TEST_OUTPUT_DIR}/DistributedVolume.${scene}"
      PASS "distributed volume on ${ranks} ranks matches one process \\(tets redistributed\\)")
    set_tests_properties(MPI.DistributedVolume.${scene}.${ranks}ranks PROPERTIES
      FIXTURES_REQUIRED DistributedVolume.${scene})
    # The default for the reader's and the source's own tets on several ranks: the
    # representation draws them as Lagrangian boxes from the particles their points start
    # with (no redistributed copy of the tets); the script checks that it did.
    darksheet_add_mpi_test(NAME DistributedTetBoxes.${scene}.${ranks}ranks
      SCRIPT TestDistributedVolume.py RANKS ${ranks} ROOT_SCRIPT
      ARGS --scene ${scene} --tets boxes
      --baseline-dir "${DARKSHEET_TEST_OUTPUT_DIR}/DistributedVolume.${scene}"
      PASS "distributed volume on ${ranks} ranks matches one process \\(tet pieces as Lagrangian boxes\\)")
    set_tests_properties(MPI.DistributedTetBoxes.${scene}.${ranks}ranks PROPERTIES
      FIXTURES_REQUIRED DistributedVolume.${scene})
  endforeach()
endforeach()
# The GPU engine's brick clip behind the representation (on llvmpipe here: slower, exact).
darksheet_add_mpi_test(NAME DistributedVolume.snapshot.gpu.2ranks SCRIPT TestDistributedVolume.py
  RANKS 2 ROOT_SCRIPT ARGS --scene snapshot --engine GPU --tets redistributed
  --baseline-dir "${DARKSHEET_TEST_OUTPUT_DIR}/DistributedVolume.snapshot"
  PASS "distributed volume on 2 ranks matches one process \\(tets redistributed\\)")
set_tests_properties(MPI.DistributedVolume.snapshot.gpu.2ranks PROPERTIES
  FIXTURES_REQUIRED DistributedVolume.snapshot)



# ---- the Lagrangian box path (BuildMesh off: the representation moves boxes, not tets) ----
# TestDistributedVolume.py --build-mesh off: the particle piece rendered as Lagrangian boxes
# on 1, 2 and 3 ranks must match the one-process image of the explicit tets (the
# DistributedVolume fixtures) and the exact reference as closely, its negative control must
# fail; the 1-rank run reports whether the box and tet images are bit-identical. "tiny" (a
# Zel'dovich 2^3 grid on 3 ranks) has a rank without Lagrangian cells: it must render, not hang.
foreach(scene IN ITEMS snapshot zeldovich)
  foreach(ranks IN ITEMS 1 2 3)
    darksheet_add_mpi_test(NAME DistributedBoxes.${scene}.${ranks}ranks
      SCRIPT TestDistributedVolume.py RANKS ${ranks} ROOT_SCRIPT
      ARGS --scene ${scene} --build-mesh off
      --baseline-dir "${DARKSHEET_TEST_OUTPUT_DIR}/DistributedVolume.${scene}"
      PASS "distributed volume on ${ranks} ranks matches one process \\(Lagrangian boxes\\)")
    set_tests_properties(MPI.DistributedBoxes.${scene}.${ranks}ranks PROPERTIES
      FIXTURES_REQUIRED DistributedVolume.${scene})
  endforeach()
endforeach()
darksheet_add_mpi_test(NAME DistributedBoxes.tiny.baseline SCRIPT TestDistributedVolume.py
  RANKS 1 ROOT_SCRIPT ARGS --scene tiny --write-baseline
  --baseline-dir "${DARKSHEET_TEST_OUTPUT_DIR}/DistributedBoxes.tiny")
set_tests_properties(MPI.DistributedBoxes.tiny.baseline PROPERTIES
  FIXTURES_SETUP DistributedBoxes.tiny)
darksheet_add_mpi_test(NAME DistributedBoxes.tiny.3ranks SCRIPT TestDistributedVolume.py
  RANKS 3 ROOT_SCRIPT ARGS --scene tiny --build-mesh off
  --baseline-dir "${DARKSHEET_TEST_OUTPUT_DIR}/DistributedBoxes.tiny"
  PASS "distributed volume on 3 ranks matches one process \\(Lagrangian boxes\\)" TIMEOUT 300)
set_tests_properties(MPI.DistributedBoxes.tiny.3ranks PROPERTIES
  FIXTURES_REQUIRED DistributedBoxes.tiny)
# The same with the source's tets drawn as boxes (BuildMesh on): rank 0's tet piece is empty.
darksheet_add_mpi_test(NAME DistributedTetBoxes.tiny.3ranks SCRIPT TestDistributedVolume.py
  RANKS 3 ROOT_SCRIPT ARGS --scene tiny --tets boxes
  --baseline-dir "${DARKSHEET_TEST_OUTPUT_DIR}/DistributedBoxes.tiny"
  PASS "distributed volume on 3 ranks matches one process \\(tet pieces as Lagrangian boxes\\)"
  TIMEOUT 300)
set_tests_properties(MPI.DistributedTetBoxes.tiny.3ranks PROPERTIES
  FIXTURES_REQUIRED DistributedBoxes.tiny)
# TestDefaultDisplay.py: Show + Phase Space Volume and nothing else, screenshots larger than
# the view (magnified and resized): the particle piece offers ParaView no cell array to
# colour by, and its volume must be drawn all the same, equal to the tets' default image.
foreach(ranks IN ITEMS 1 2 3)
  darksheet_add_mpi_test(NAME DistributedBoxes.default-display.${ranks}ranks
    SCRIPT TestDefaultDisplay.py RANKS ${ranks} ROOT_SCRIPT
    PASS "default display on ${ranks} ranks: the volume is drawn, boxes == tets" TIMEOUT 300)
endforeach()
# TestFXAAWarning.py: FXAA on in a view rendered on several ranks (ParaView's default)
# blurs the composited volume; the representation warns once on rank 0, and not with FXAA
# off or on one process.
foreach(ranks IN ITEMS 1 2)
  if(ranks EQUAL 1)
    set(expected 0)
  else()
    set(expected 1)
  endif()
  darksheet_add_mpi_test(NAME FXAAWarning.${ranks}ranks SCRIPT TestFXAAWarning.py
    RANKS ${ranks} ROOT_SCRIPT
    PASS "ranks ${ranks}: warnings with FXAA ${expected}, without 0" TIMEOUT 300)
endforeach()
# TestDistributedOpaque.py: an opaque sphere inside the volume. ParaView moves its polygons
# to the view's cuts (the kd tree of the tets, or the box path's own bricks) and each rank's
# rays stop at the sphere within its brick: P ranks == one process, the brick-less negative
# control fails. The GPU run with a 16 MiB budget renders each rank's view in tiles (the
# PASS regex asks for the frame log's tile count, 2 or more).
darksheet_add_mpi_test(NAME DistributedOpaque.baseline SCRIPT TestDistributedOpaque.py
  RANKS 1 ROOT_SCRIPT ARGS --write-baseline
  --baseline-dir "${DARKSHEET_TEST_OUTPUT_DIR}/DistributedOpaque")
set_tests_properties(MPI.DistributedOpaque.baseline PROPERTIES
  FIXTURES_SETUP DistributedOpaque)
# The "tets" runs take ParaView's tet redistribution (TetPiecesAsBoxes off), "tetboxes" the
# default for the reader's tets on several ranks (drawn as boxes).
foreach(run IN ITEMS "tets;2;on;redistributed" "tets;3;on;redistributed" "tetboxes;3;on;boxes"
    "boxes;2;off;boxes" "boxes;3;off;boxes")
  list(GET run 0 path)
  list(GET run 1 ranks)
  list(GET run 2 mesh)
  list(GET run 3 tets)
  darksheet_add_mpi_test(NAME DistributedOpaque.${path}.${ranks}ranks
    SCRIPT TestDistributedOpaque.py RANKS ${ranks} ROOT_SCRIPT ARGS --build-mesh ${mesh} --tets ${tets}
    --baseline-dir "${DARKSHEET_TEST_OUTPUT_DIR}/DistributedOpaque"
    PASS "opaque geometry on ${ranks} ranks matches one process" TIMEOUT 300)
  set_tests_properties(MPI.DistributedOpaque.${path}.${ranks}ranks PROPERTIES
    FIXTURES_REQUIRED DistributedOpaque)
endforeach()
darksheet_add_mpi_test(NAME DistributedOpaque.boxes.gpu-tiles.2ranks
  SCRIPT TestDistributedOpaque.py RANKS 2 ROOT_SCRIPT
  ARGS --build-mesh off --engine GPU --budget-mib 24
  --baseline-dir "${DARKSHEET_TEST_OUTPUT_DIR}/DistributedOpaque"
  PASS "DarkSheet GPU frame: [0-9]+x[0-9]+ in ([2-9]|[1-9][0-9]+) tile.*opaque geometry on 2 ranks matches one process"
  TIMEOUT 300)
set_tests_properties(MPI.DistributedOpaque.boxes.gpu-tiles.2ranks PROPERTIES
  FIXTURES_REQUIRED DistributedOpaque)
set_property(TEST MPI.DistributedOpaque.boxes.gpu-tiles.2ranks APPEND PROPERTY
  ENVIRONMENT "PARAVIEW_LOG_RENDERING_VERBOSITY=INFO")
# A bad particle piece on rank 1 of 3 (a point short of its block): the same error on every
# rank (the message, once per rank), an empty image, and no rank left waiting.
darksheet_add_mpi_test(NAME DistributedBoxes.bad-piece.3ranks SCRIPT TestDistributedBoxesError.py
  RANKS 3 ROOT_SCRIPT PASS "the same error on all 3 ranks, an empty image" TIMEOUT 180)
# Engine GPU: the GPU engine draws the boxes from their points (on llvmpipe here: slower,
# exact with the deep k-buffer the script asks for).
darksheet_add_mpi_test(NAME DistributedBoxes.snapshot.gpu.2ranks SCRIPT TestDistributedVolume.py
  RANKS 2 ROOT_SCRIPT ARGS --scene snapshot --build-mesh off --engine GPU
  --baseline-dir "${DARKSHEET_TEST_OUTPUT_DIR}/DistributedVolume.snapshot"
  PASS "distributed volume on 2 ranks matches one process \\(Lagrangian boxes\\)")
set_tests_properties(MPI.DistributedBoxes.snapshot.gpu.2ranks PROPERTIES
  FIXTURES_REQUIRED DistributedVolume.snapshot)
# pvserver with a pvpython client: the box path through the client, then the GPU mass map
# of the particle pieces (each server rank's slab as boxes), whose mass must be the
# particles' (N m), as the tet client-server test checks it; the PASS line needs both (the
# program is found again here, cached, as this section comes before the client-server one).
find_program(PVPYTHON_EXECUTABLE NAMES pvpython REQUIRED)
add_test(NAME MPI.DistributedBoxes.ClientServer.2ranks
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/run_client_server.sh" "${MPIEXEC_PROGRAM}"
    "${darksheet_mpiexec_flags}" "${PVSERVER_EXECUTABLE}" "${PVPYTHON_EXECUTABLE}" 2
    "${CMAKE_CURRENT_SOURCE_DIR}/TestDistributedVolume.py" --scene snapshot --build-mesh off
    --baseline-dir "${DARKSHEET_TEST_OUTPUT_DIR}/DistributedVolume.snapshot")
set_tests_properties(MPI.DistributedBoxes.ClientServer.2ranks PROPERTIES
  ENVIRONMENT "DARKSHEET_PLUGIN=$<TARGET_FILE:DarkSheet>;DARKSHEET_DATA=${DARKSHEET_TEST_DATA_DIR};DARKSHEET_OUTPUT=${DARKSHEET_TEST_OUTPUT_DIR}/DistributedBoxes.ClientServer.2ranks;LP_NUM_THREADS=1;OMPI_MCA_rmaps_base_oversubscribe=1"
  PASS_REGULAR_EXPRESSION "mass map through the client: mass in view.*distributed volume on 2 ranks matches one process \\(Lagrangian boxes\\)"
  FAIL_REGULAR_EXPRESSION "Traceback|AssertionError|FAIL[: []"
  FIXTURES_REQUIRED DistributedVolume.snapshot
  LABELS "mpi;python" TIMEOUT 600 PROCESSORS 2)
# The same with the server started without an X display (compute nodes): ParaView renders on
# the client, from the data it delivers there. The reader's tets (TetPiecesAsBoxes on, the
# default) must reach it as tets and give the one-process image; a particle piece cannot
# (its boxes stay on the server): an error from the server, an empty image. The mass map
# runs on the display-less server in a headless EGL context.
foreach(run IN ITEMS
    "tets;on;mass map through the client: mass in view.*the tets give the one-process image"
    "particles;off;Lagrangian particle piece .*drawn as boxes on the server.*mass map through the client: mass in view.*a particle piece drew nothing")
  list(GET run 0 kind)
  list(GET run 1 mesh)
  list(GET run 2 pass)
  add_test(NAME MPI.ClientRenders.${kind}.2ranks
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/run_client_server.sh" "${MPIEXEC_PROGRAM}"
      "${darksheet_mpiexec_flags}" "${PVSERVER_EXECUTABLE}" "${PVPYTHON_EXECUTABLE}" 2
      "${CMAKE_CURRENT_SOURCE_DIR}/TestDistributedVolume.py" --scene snapshot --build-mesh ${mesh}
      --client-renders --baseline-dir "${DARKSHEET_TEST_OUTPUT_DIR}/DistributedVolume.snapshot")
  set_tests_properties(MPI.ClientRenders.${kind}.2ranks PROPERTIES
    ENVIRONMENT "DARKSHEET_PLUGIN=$<TARGET_FILE:DarkSheet>;DARKSHEET_DATA=${DARKSHEET_TEST_DATA_DIR};DARKSHEET_OUTPUT=${DARKSHEET_TEST_OUTPUT_DIR}/ClientRenders.${kind}.2ranks;LP_NUM_THREADS=1;OMPI_MCA_rmaps_base_oversubscribe=1;DARKSHEET_SERVER_WITHOUT_DISPLAY=1"
    PASS_REGULAR_EXPRESSION "${pass}"
    FAIL_REGULAR_EXPRESSION "Traceback|AssertionError|FAIL[: []"
    FIXTURES_REQUIRED DistributedVolume.snapshot
    LABELS "mpi;python" TIMEOUT 300 PROCESSORS 2)
endforeach()



# ---- box level of detail (the Lagrangian box path at LodPixelError > 0) ----
# TestDistributedBoxLod.py: BuildMesh off, LagrangianBoxEdge 8 (it divides the slabs, so
# every rank count holds the same boxes), LodPixelError 16, the exact CPU engine (and the GPU
# engine on 2 ranks): the P-rank
# LOD image equals the one-process LOD image (fixture), differs from full resolution, and
# rank 0's blocks per level and the frame times of full resolution and LOD are printed
# (every rank's mapper logs its own blocks per level).
foreach(scene IN ITEMS snapshot zeldovich)
  set(darksheet_boxlod_baseline "${DARKSHEET_TEST_OUTPUT_DIR}/DistributedBoxLod.${scene}")
  darksheet_add_mpi_test(NAME DistributedBoxLod.${scene}.baseline SCRIPT TestDistributedBoxLod.py
    RANKS 1 ROOT_SCRIPT ARGS --scene ${scene} --write-baseline
    --baseline-dir "${darksheet_boxlod_baseline}"
    PASS "box level of detail: one-process images written" TIMEOUT 300)
  set_tests_properties(MPI.DistributedBoxLod.${scene}.baseline PROPERTIES
    FIXTURES_SETUP DistributedBoxLod.${scene})
  if(scene STREQUAL "snapshot")
    set(darksheet_boxlod_ranks 2) # 32^3: slabs of 16 planes (8 does not divide 32 / 3)
  else()
    set(darksheet_boxlod_ranks 2 4) # 64^3: slabs of 32 and 16 planes
  endif()
  foreach(ranks IN LISTS darksheet_boxlod_ranks)
    darksheet_add_mpi_test(NAME DistributedBoxLod.${scene}.${ranks}ranks
      SCRIPT TestDistributedBoxLod.py RANKS ${ranks} ROOT_SCRIPT
      ARGS --scene ${scene} --baseline-dir "${darksheet_boxlod_baseline}"
      PASS "box level of detail on ${ranks} ranks matches one process" TIMEOUT 300)
    set_tests_properties(MPI.DistributedBoxLod.${scene}.${ranks}ranks PROPERTIES
      FIXTURES_REQUIRED DistributedBoxLod.${scene})
  endforeach()
endforeach()
# Two 2-rank variants of the snapshot against the one-process CPU LOD images: BuildMesh on
# (the reader's tet pieces drawn as the same boxes, TetPiecesAsBoxes), and the GPU engine's
# box LOD (on llvmpipe here: slower).
foreach(variant IN ITEMS tets gpu)
  if(variant STREQUAL "tets")
    set(darksheet_boxlod_args --build-mesh on)
  else()
    set(darksheet_boxlod_args --engine GPU)
  endif()
  darksheet_add_mpi_test(NAME DistributedBoxLod.snapshot.${variant}.2ranks
    SCRIPT TestDistributedBoxLod.py RANKS 2 ROOT_SCRIPT
    ARGS --scene snapshot ${darksheet_boxlod_args}
    --baseline-dir "${DARKSHEET_TEST_OUTPUT_DIR}/DistributedBoxLod.snapshot"
    PASS "box level of detail on 2 ranks matches one process" TIMEOUT 600)
  set_tests_properties(MPI.DistributedBoxLod.snapshot.${variant}.2ranks PROPERTIES
    FIXTURES_REQUIRED DistributedBoxLod.snapshot)
endforeach()
# TestTetPiecesAsBoxes.py: the reader's tets take the box path only while they are the
# reader's and coloured by their Density (StreamParity, a Transform, TetPiecesAsBoxes off:
# ParaView's tet path), and both paths give the same image.
foreach(ranks IN ITEMS 1 2)
  darksheet_add_mpi_test(NAME TetPiecesAsBoxes.${ranks}ranks SCRIPT TestTetPiecesAsBoxes.py
    RANKS ${ranks} ROOT_SCRIPT
    PASS "tet pieces as boxes on ${ranks} ranks: only the reader's tets coloured by Density"
    TIMEOUT 300)
endforeach()

# ---- BuildMesh Automatic (tets only when a consumer asks for cells) ----
# TestAutomaticMesh.py: the reader on ParaView's default, Automatic, shown as Phase Space
# Volume keeps the particle piece (0 cells) and gives the BuildMesh On image; a Threshold
# on it gets the 6 N tets (no alternation afterwards); the next execution without it is
# the particle piece again; the mass map and the reference render build no tets. 1 and 3
# ranks (the cell request reaches every rank: no hang).
foreach(ranks IN ITEMS 1 3)
  darksheet_add_mpi_test(NAME AutomaticMesh.${ranks}ranks SCRIPT TestAutomaticMesh.py
    RANKS ${ranks} ROOT_SCRIPT
    PASS "automatic mesh on ${ranks} ranks: particle piece for the Phase Space consumers"
    TIMEOUT 300)
endforeach()



# ---- client-server (pvserver with a reverse connection) ----
# pvpython drives `mpiexec -np 2 pvserver -rc` on loopback: open the snapshot (tets), show it as
# Phase Space Volume (the server ranks draw the tet pieces as boxes, the default), screenshot (compared with the one-process image, negative control
# included), then the GPU mass map (all the particles' mass), all through the client.
find_program(PVPYTHON_EXECUTABLE NAMES pvpython REQUIRED)
add_test(NAME MPI.ClientServer.2ranks
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/run_client_server.sh" "${MPIEXEC_PROGRAM}"
    "${darksheet_mpiexec_flags}" "${PVSERVER_EXECUTABLE}" "${PVPYTHON_EXECUTABLE}" 2
    "${CMAKE_CURRENT_SOURCE_DIR}/TestDistributedVolume.py" --scene snapshot
    --baseline-dir "${DARKSHEET_TEST_OUTPUT_DIR}/DistributedVolume.snapshot")
set_tests_properties(MPI.ClientServer.2ranks PROPERTIES
  ENVIRONMENT "DARKSHEET_PLUGIN=$<TARGET_FILE:DarkSheet>;DARKSHEET_DATA=${DARKSHEET_TEST_DATA_DIR};DARKSHEET_OUTPUT=${DARKSHEET_TEST_OUTPUT_DIR}/ClientServer.2ranks;LP_NUM_THREADS=1;OMPI_MCA_rmaps_base_oversubscribe=1"
  PASS_REGULAR_EXPRESSION "distributed volume on 2 ranks matches one process \\(tet pieces as Lagrangian boxes\\)"
  FAIL_REGULAR_EXPRESSION "Traceback|AssertionError|FAIL[: []"
  FIXTURES_REQUIRED DistributedVolume.snapshot
  LABELS "mpi;python" TIMEOUT 600 PROCESSORS 2)



