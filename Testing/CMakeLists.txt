# Tests of the VTK modules and the ParaView plugin (the core has its own, Testing/Core).
set(DARKSHEET_TEST_DATA_DIR "${PROJECT_SOURCE_DIR}/Testing/Data")
set(DARKSHEET_TEST_OUTPUT_DIR "${CMAKE_BINARY_DIR}/Testing/Temporary")
file(MAKE_DIRECTORY "${DARKSHEET_TEST_OUTPUT_DIR}" "${DARKSHEET_TEST_OUTPUT_DIR}/gui")

add_subdirectory(Cxx)
add_subdirectory(Python)
add_subdirectory(GUI)
add_subdirectory(MPI)
