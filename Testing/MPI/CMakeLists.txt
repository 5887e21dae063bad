# Tests on several MPI ranks: pvbatch under mpiexec (OpenMPI 4.1), each test at 1, 2 and 3
# ranks where it compares ranks. They run under the ctest driver's display (one Xvfb for
# all ranks) with LP_NUM_THREADS=1, so that llvmpipe does not start 2 threads per rank on
# this 2-core machine. --oversubscribe allows more ranks than cores; root needs
# --allow-run-as-root (containers, CI).
find_program(MPIEXEC_PROGRAM NAMES mpiexec REQUIRED)
find_program(PVBATCH_EXECUTABLE NAMES pvbatch REQUIRED)
set(darksheet_mpiexec_flags --oversubscribe)
execute_process(COMMAND id -u OUTPUT_VARIABLE darksheet_uid OUTPUT_STRIP_TRAILING_WHITESPACE)
if(darksheet_uid STREQUAL "0")
  list(APPEND darksheet_mpiexec_flags --allow-run-as-root)
endif()

# darksheet_add_mpi_test(NAME <name> SCRIPT <file.py> RANKS <n> [ARGS ...] [PASS <regex>]
#                        [TIMEOUT <s>])
# Runs `mpiexec -np <n> pvbatch --symmetric <script> <args>` with DARKSHEET_PLUGIN,
# DARKSHEET_DATA, DARKSHEET_OUTPUT (a directory per test) and DARKSHEET_RANKS in the
# environment. A Python traceback, an AssertionError or a line starting FAIL fails it.
function(darksheet_add_mpi_test)
  cmake_parse_arguments(T "" "NAME;SCRIPT;RANKS;PASS;TIMEOUT" "ARGS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 600)
  endif()
  set(out "${DARKSHEET_TEST_OUTPUT_DIR}/${T_NAME}")
  file(MAKE_DIRECTORY "${out}")
  add_test(NAME "MPI.${T_NAME}"
    COMMAND "${MPIEXEC_PROGRAM}" ${darksheet_mpiexec_flags} -np ${T_RANKS}
      "${PVBATCH_EXECUTABLE}" --symmetric --force-offscreen-rendering
      "${CMAKE_CURRENT_SOURCE_DIR}/${T_SCRIPT}" ${T_ARGS})
  set(props
    ENVIRONMENT "DARKSHEET_PLUGIN=$<TARGET_FILE:DarkSheet>;DARKSHEET_DATA=${DARKSHEET_TEST_DATA_DIR};DARKSHEET_OUTPUT=${out};DARKSHEET_RANKS=${T_RANKS};LP_NUM_THREADS=1;OMPI_MCA_rmaps_base_oversubscribe=1"
    FAIL_REGULAR_EXPRESSION "Traceback|AssertionError|(^|\n)FAIL"
    LABELS "mpi;python" TIMEOUT ${T_TIMEOUT} PROCESSORS ${T_RANKS})
  if(T_PASS)
    list(APPEND props PASS_REGULAR_EXPRESSION "${T_PASS}")
  endif()
  set_tests_properties("MPI.${T_NAME}" PROPERTIES ${props})
endfunction()

# ---- the parallel reader (pieces, Lagrangian blocks, ghosts) ----



# ---- mass maps summed across ranks ----
# The GPU mass map and the exact reference in Column Density mode on 1, 2 and 3 ranks
# (TestMassMapRanks.py says what is checked). The 1-rank run writes the single-rank images
# that the 2- and 3-rank runs must reproduce, hence the fixture.
set(darksheet_mass_serial "${DARKSHEET_TEST_OUTPUT_DIR}/MassMapRanks1")
# darksheet_add_mpi_test passes its ENVIRONMENT list through ${props}, which splits it: only
# DARKSHEET_PLUGIN arrives, and its FAIL regex's "\n" breaks CTestTestfile.cmake. Until the
# function is fixed, these tests set both themselves (FAIL lines name their rank).
function(darksheet_mass_test_properties ranks)
  set_tests_properties(MPI.MassMapRanks${ranks} PROPERTIES
    ENVIRONMENT "DARKSHEET_PLUGIN=$<TARGET_FILE:DarkSheet>;DARKSHEET_DATA=${DARKSHEET_TEST_DATA_DIR};DARKSHEET_OUTPUT=${DARKSHEET_TEST_OUTPUT_DIR}/MassMapRanks${ranks};DARKSHEET_RANKS=${ranks};LP_NUM_THREADS=1;OMPI_MCA_rmaps_base_oversubscribe=1"
    FAIL_REGULAR_EXPRESSION "Traceback|AssertionError|FAIL \\[rank" LABELS "mpi;python")
endfunction()
darksheet_add_mpi_test(NAME MassMapRanks1 SCRIPT TestMassMapRanks.py RANKS 1
  ARGS --write-serial "${darksheet_mass_serial}")
darksheet_mass_test_properties(1)
set_tests_properties(MPI.MassMapRanks1 PROPERTIES FIXTURES_SETUP DarkSheetMassMapSerial)
foreach(ranks 2 3)
  darksheet_add_mpi_test(NAME MassMapRanks${ranks} SCRIPT TestMassMapRanks.py RANKS ${ranks}
    ARGS --serial "${darksheet_mass_serial}")
  darksheet_mass_test_properties(${ranks})
  set_tests_properties(MPI.MassMapRanks${ranks} PROPERTIES
    FIXTURES_REQUIRED DarkSheetMassMapSerial)
endforeach()



# ---- emission-absorption across ranks (ordered compositing, brick clip) ----



# ---- client-server (pvserver with a reverse connection) ----



