# Unit tests of the engine's GL-free parts (GoogleTest, no context, no display): the frame
# plan and the layout's shader defines (Engine/), the interactive-coarsening controller
# (Engine/Control). Labelled core like Testing/Core's. Each TestX.cxx is one executable;
# every test case is registered with ctest.
include(GoogleTest)

# TestShaderVariants hands the shader variants this GL cannot build to the reference
# compiler, which Utilities/install-deps.sh installs (glslang-tools).
find_program(DARKSHEET_GLSLANG_VALIDATOR glslangValidator)
if(NOT DARKSHEET_GLSLANG_VALIDATOR)
  message(WARNING "glslangValidator not found (Debian: glslang-tools, see "
    "Utilities/install-deps.sh): TestShaderVariants is not built, so the shader variants "
    "this GL cannot build go unchecked")
endif()

file(GLOB engine_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/Test*.cxx")
foreach(test_source IN LISTS engine_tests)
  get_filename_component(test_name "${test_source}" NAME_WE)
  if(test_name STREQUAL "TestShaderVariants" AND NOT DARKSHEET_GLSLANG_VALIDATOR)
    continue()
  endif()
  add_executable(${test_name} "${test_source}")
  target_link_libraries(${test_name} PRIVATE DarkSheetGLEngine DarkSheetEngineControl
    GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${test_name} TEST_PREFIX "Engine." DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS core)
endforeach()
if(DARKSHEET_GLSLANG_VALIDATOR)
  target_compile_definitions(TestShaderVariants
    PRIVATE "DARKSHEET_GLSLANG_VALIDATOR=\"${DARKSHEET_GLSLANG_VALIDATOR}\"")
endif()

# The engine's GL tests (a headless EGL context, label gl).
add_subdirectory(GL)
