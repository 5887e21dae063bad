# pvpython tests of the plugin: LoadPlugin, OpenDataFile on real snapshots, time series,
# the Zel'dovich source and the writer. They run under the ctest driver's display (the
# README's test command provides Xvfb when there is none).
find_program(PVPYTHON_EXECUTABLE NAMES pvpython REQUIRED)
foreach(script IN ITEMS TestPluginPvpython)
  add_test(NAME "Python.${script}"
    COMMAND "${PVPYTHON_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/${script}.py"
      --plugin "$<TARGET_FILE:DarkSheet>"
      --data "${DARKSHEET_TEST_DATA_DIR}"
      --output "${DARKSHEET_TEST_OUTPUT_DIR}")
  set_tests_properties("Python.${script}" PROPERTIES LABELS python TIMEOUT 600)
endforeach()

# The plugin loads and renders in each ParaView client: pvpython, pvbatch and the Qt GUI
# (paraview --script ... --exit, under the test driver's display).
find_program(PVBATCH_EXECUTABLE NAMES pvbatch REQUIRED)
find_program(PARAVIEW_EXECUTABLE NAMES paraview REQUIRED)
set(smoke_env
  "DARKSHEET_PLUGIN=$<TARGET_FILE:DarkSheet>"
  "DARKSHEET_DATA=${DARKSHEET_TEST_DATA_DIR}")
set(smoke_script "${CMAKE_CURRENT_SOURCE_DIR}/TestPluginLoads.py")
add_test(NAME Python.PluginLoads.pvpython COMMAND "${PVPYTHON_EXECUTABLE}" "${smoke_script}")
add_test(NAME Python.PluginLoads.pvbatch COMMAND "${PVBATCH_EXECUTABLE}" "${smoke_script}")
add_test(NAME GUI.PluginLoads
  COMMAND "${PARAVIEW_EXECUTABLE}" "--script=${smoke_script}" --exit)
foreach(client IN ITEMS pvpython pvbatch gui)
  if(client STREQUAL "gui")
    set(test_name GUI.PluginLoads)
    set(labels python gui)
  else()
    set(test_name Python.PluginLoads.${client})
    set(labels python)
  endif()
  set_tests_properties(${test_name} PROPERTIES
    ENVIRONMENT "${smoke_env};DARKSHEET_OUTPUT=${DARKSHEET_TEST_OUTPUT_DIR}/PluginLoads-${client}.png"
    # The GUI exits 0 even when a --script fails, so success is what the script prints.
    PASS_REGULAR_EXPRESSION "DarkSheet plugin loaded, 196608 tetrahedra"
    FAIL_REGULAR_EXPRESSION "Traceback|AssertionError"
    LABELS "${labels}" TIMEOUT 300)
endforeach()

# The GPU mass map in pvpython next to a render view, and a clean exit (issue 12: the
# script ended with "X Error of failed request: GLXBadContext").
add_test(NAME Python.MassMapExitsCleanly
  COMMAND "${PVPYTHON_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/TestMassMapExit.py")
set_tests_properties(Python.MassMapExitsCleanly PROPERTIES
  ENVIRONMENT "${smoke_env}"
  FAIL_REGULAR_EXPRESSION "X Error|GLXBadContext|BadContext|Traceback|FAIL"
  LABELS python TIMEOUT 300)

# Two render views with the GPU engine: each releases its GL objects in its own context
# (at exit ParaView releases them with another view's current), and a clean exit.
add_test(NAME Python.TwoGPUViewsExitCleanly
  COMMAND "${PVPYTHON_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/TestTwoViewsExit.py")
set_tests_properties(Python.TwoGPUViewsExitCleanly PROPERTIES
  ENVIRONMENT "${smoke_env};DARKSHEET_OUTPUT=${DARKSHEET_TEST_OUTPUT_DIR}"
  FAIL_REGULAR_EXPRESSION "OpenGL errors detected|GL_INVALID|X Error|BadContext|Traceback|FAIL"
  LABELS python TIMEOUT 300)

# The "Phase Space Volume" representation in pvpython, compared with the exact reference.
add_test(NAME Python.PhaseSpaceRepresentation
  COMMAND "${PVPYTHON_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/TestPhaseSpaceRepresentation.py")
set_tests_properties(Python.PhaseSpaceRepresentation PROPERTIES
  ENVIRONMENT "${smoke_env};DARKSHEET_OUTPUT=${DARKSHEET_TEST_OUTPUT_DIR}"
  LABELS python TIMEOUT 600)

# A screenshot larger than the view (rendered in tiles) shows the view, with both engines.
add_test(NAME Python.MagnifiedScreenshot
  COMMAND "${PVPYTHON_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/TestMagnifiedScreenshot.py")
set_tests_properties(Python.MagnifiedScreenshot PROPERTIES
  ENVIRONMENT "${smoke_env};DARKSHEET_OUTPUT=${DARKSHEET_TEST_OUTPUT_DIR}"
  PASS_REGULAR_EXPRESSION "magnified screenshots match the view"
  FAIL_REGULAR_EXPRESSION "Traceback|AssertionError|FAIL"
  LABELS python TIMEOUT 600)

# The same representation check inside the real Qt GUI (paraview --script, under the test
# driver's display). The GUI exits 0 even when a script fails, so success is what it prints.
add_test(NAME GUI.PhaseSpaceRepresentation
  COMMAND "${PARAVIEW_EXECUTABLE}"
    "--script=${CMAKE_CURRENT_SOURCE_DIR}/TestPhaseSpaceRepresentation.py" --exit)
set_tests_properties(GUI.PhaseSpaceRepresentation PROPERTIES
  ENVIRONMENT "${smoke_env};DARKSHEET_OUTPUT=${DARKSHEET_TEST_OUTPUT_DIR}/gui"
  PASS_REGULAR_EXPRESSION "DarkSheet representation matches the reference"
  FAIL_REGULAR_EXPRESSION "Traceback|AssertionError|FAIL"
  LABELS "python;gui" TIMEOUT 600)

# Every fenced code block of README.md runs (TestReadmeExamples.py explains how: python
# blocks in pvpython, sh blocks in bash, cpp blocks compiled as ReadmeExample below, all
# from a scratch directory that looks like the repository root with the build in ./build;
# blocks marked <!-- readme-test: skip (reason) --> are listed, not run).
# ReadmeExample: its source is the README's C++ example, which the test writes into the
# build tree before it builds this target; it is not part of `all`.
set(readme_cpp "${CMAKE_CURRENT_BINARY_DIR}/ReadmeExample.cxx")
if(NOT EXISTS "${readme_cpp}")
  file(WRITE "${readme_cpp}" "// Replaced by the README's C++ example when Python.ReadmeExamples runs.\nint main() { return 0; }\n")
endif()
add_executable(ReadmeExample EXCLUDE_FROM_ALL "${readme_cpp}")
# What the README tells a C++ user to link.
target_link_libraries(ReadmeExample PRIVATE
  DarkSheet::Filters DarkSheet::Rendering
  VTK::CommonCore VTK::CommonDataModel VTK::RenderingCore)
set_target_properties(ReadmeExample PROPERTIES BUILD_RPATH "${DARKSHEET_PLUGIN_DIR}")
add_test(NAME Python.ReadmeExamples
  COMMAND "${PVPYTHON_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/TestReadmeExamples.py"
    --source "${PROJECT_SOURCE_DIR}"
    --build "${CMAKE_BINARY_DIR}"
    --pvpython "${PVPYTHON_EXECUTABLE}"
    --cmake "${CMAKE_COMMAND}"
    --cpp-source "${readme_cpp}"
    --cpp-target ReadmeExample
    --cpp-executable "$<TARGET_FILE:ReadmeExample>")
set_tests_properties(Python.ReadmeExamples PROPERTIES LABELS python TIMEOUT 900)
