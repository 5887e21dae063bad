# Tests of the VTK modules and the ParaView plugin (the core has its own, Testing/Core).
set(DARKSHEET_TEST_DATA_DIR "${PROJECT_SOURCE_DIR}/Testing/Data")
set(DARKSHEET_TEST_OUTPUT_DIR "${CMAKE_BINARY_DIR}/Testing/Temporary")
file(MAKE_DIRECTORY "${DARKSHEET_TEST_OUTPUT_DIR}" "${DARKSHEET_TEST_OUTPUT_DIR}/gui")

# The MPI programs of the MPI and GUI client-server tests. They run under the ctest
# driver's display (one Xvfb for all ranks); --oversubscribe allows more ranks than cores;
# root needs --allow-run-as-root (containers, CI).
find_program(MPIEXEC_PROGRAM NAMES mpiexec REQUIRED)
find_program(PVSERVER_EXECUTABLE NAMES pvserver REQUIRED)
set(darksheet_mpiexec_flags --oversubscribe)
execute_process(COMMAND id -u OUTPUT_VARIABLE darksheet_uid OUTPUT_STRIP_TRAILING_WHITESPACE)
if(darksheet_uid STREQUAL "0")
  list(APPEND darksheet_mpiexec_flags --allow-run-as-root)
endif()

add_subdirectory(Cxx)
add_subdirectory(Python)
add_subdirectory(GUI)
add_subdirectory(MPI)
