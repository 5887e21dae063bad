# Unit tests of the VTK-free core (GoogleTest). Each TestX.cxx is one executable; every
# test case is registered with ctest.
include(GoogleTest)

set(DARKSHEET_TEST_DATA_DIR "${PROJECT_SOURCE_DIR}/Testing/Data")

file(GLOB core_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/Test*.cxx")
foreach(test_source IN LISTS core_tests)
  get_filename_component(test_name "${test_source}" NAME_WE)
  add_executable(${test_name} "${test_source}")
  target_link_libraries(${test_name} PRIVATE DarkSheetCore GTest::gtest GTest::gtest_main)
  target_compile_definitions(${test_name} PRIVATE
    DARKSHEET_TEST_DATA_DIR="${DARKSHEET_TEST_DATA_DIR}")
  gtest_discover_tests(${test_name} TEST_PREFIX "Core." DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS core)
endforeach()
