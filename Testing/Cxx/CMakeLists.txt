# GoogleTest executables against the VTK modules (no OpenGL needed).
include(GoogleTest)
file(GLOB vtk_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/Test*.cxx")
foreach(test_source IN LISTS vtk_tests)
  get_filename_component(test_name "${test_source}" NAME_WE)
  add_executable(${test_name} "${test_source}")
  target_link_libraries(${test_name} PRIVATE
    DarkSheet::Filters DarkSheet::Rendering DarkSheetCore
    VTK::CommonCore VTK::CommonDataModel VTK::RenderingCore VTK::IOImage VTK::ImagingCore
    VTK::RenderingOpenGL2 VTK::RenderingVolume VTK::FiltersSources VTK::TestingRendering
    GTest::gtest GTest::gtest_main)
  # Registers the OpenGL render-window factories (a plain vtkRenderWindow::New() needs them).
  vtk_module_autoinit(TARGETS ${test_name} MODULES VTK::RenderingOpenGL2)
  target_compile_definitions(${test_name} PRIVATE
    DARKSHEET_TEST_DATA_DIR="${DARKSHEET_TEST_DATA_DIR}"
    DARKSHEET_TEST_OUTPUT_DIR="${DARKSHEET_TEST_OUTPUT_DIR}")
  set_target_properties(${test_name} PROPERTIES BUILD_RPATH "${DARKSHEET_PLUGIN_DIR}")
  gtest_discover_tests(${test_name} TEST_PREFIX "VTK." DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS vtk)
endforeach()
