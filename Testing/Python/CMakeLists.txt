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
