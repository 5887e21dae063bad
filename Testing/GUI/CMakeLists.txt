# Tests inside the ParaView GUI (paraview --script ... --exit, under the test driver's
# display) that need its Qt event loop: DarkSheet's GUI part (Plugin/GUI) and screenshots.
# darksheet_gui.py runs the loop from the scripts. The GUI exits 0 even when a script
# fails, so success is what the script prints.
#
# The scripts process events, so ParaView's first-start welcome dialog would open (modal)
# and wait for a click: the tests run with their own settings directory, which turns it
# off, instead of the user's.
set(gui_config "${CMAKE_CURRENT_BINARY_DIR}/config")
file(WRITE "${gui_config}/ParaView/ParaView${ParaView_VERSION}.ini"
  "[General]\nGeneralSettings.ShowWelcomeDialog=false\n")
set(gui_env
  "XDG_CONFIG_HOME=${gui_config}"
  "DARKSHEET_PLUGIN=$<TARGET_FILE:DarkSheet>"
  "DARKSHEET_GUI_PLUGIN=$<TARGET_FILE:DarkSheetGUI>"
  "DARKSHEET_DATA=${DARKSHEET_TEST_DATA_DIR}"
  "DARKSHEET_GUI_TESTS=${CMAKE_CURRENT_SOURCE_DIR}")

# Issue 12, section 5: a first picture at once, the full frame in the background with the
# progress bar, then shown (64^3 z = 1 Zel'dovich in the default view; times printed).
set(log "${DARKSHEET_TEST_OUTPUT_DIR}/gui/ProgressiveStillFrame.log")
add_test(NAME GUI.ProgressiveStillFrame
  COMMAND "${PARAVIEW_EXECUTABLE}"
    "--script=${CMAKE_CURRENT_SOURCE_DIR}/TestProgressiveStillFrameGUI.py" --exit)
set_tests_properties(GUI.ProgressiveStillFrame PROPERTIES
  ENVIRONMENT "${gui_env};DARKSHEET_STILL_FRAME_LOG=${log}"
  PASS_REGULAR_EXPRESSION "DarkSheet GUI shows a first picture before the full frame"
  FAIL_REGULAR_EXPRESSION "Traceback|AssertionError|FAIL"
  LABELS "python;gui" TIMEOUT 900)

# Issue 12, section 4 in the GUI: a screenshot at twice the view's size matches a view of
# that size, for both engines, with progressive still frames on.
add_test(NAME GUI.MagnifiedScreenshot
  COMMAND "${PARAVIEW_EXECUTABLE}"
    "--script=${CMAKE_CURRENT_SOURCE_DIR}/TestMagnifiedScreenshotGUI.py" --exit)
set_tests_properties(GUI.MagnifiedScreenshot PROPERTIES
  ENVIRONMENT "${gui_env};DARKSHEET_OUTPUT=${DARKSHEET_TEST_OUTPUT_DIR}/gui"
  PASS_REGULAR_EXPRESSION "GUI magnified screenshots match the view"
  FAIL_REGULAR_EXPRESSION "Traceback|AssertionError|FAIL"
  LABELS "python;gui" TIMEOUT 900)

# Issue 11 in the GUI: the GUI connected to `mpiexec -np 2 pvserver` (loopback), the real
# snapshot as Phase Space Volume with tets and with Lagrangian boxes (the same image, the
# volume drawn), then the GPU mass map of the particle pieces (all the mass).
# (MPIEXEC_PROGRAM, PVSERVER_EXECUTABLE and darksheet_mpiexec_flags: Testing/CMakeLists.txt.)
add_test(NAME GUI.ClientServer.2ranks
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/run_gui_client_server.sh" "${MPIEXEC_PROGRAM}"
    "${darksheet_mpiexec_flags}" "${PVSERVER_EXECUTABLE}" "${PARAVIEW_EXECUTABLE}" 2
    "${CMAKE_CURRENT_SOURCE_DIR}/TestClientServerGUI.py")
set_tests_properties(GUI.ClientServer.2ranks PROPERTIES
  ENVIRONMENT "${gui_env};DARKSHEET_OUTPUT=${DARKSHEET_TEST_OUTPUT_DIR}/gui;LP_NUM_THREADS=1;OMPI_MCA_rmaps_base_oversubscribe=1"
  PASS_REGULAR_EXPRESSION "GUI client of a 2-rank pvserver: volume and mass map as on one process"
  FAIL_REGULAR_EXPRESSION "Traceback|AssertionError|FAIL"
  LABELS "python;gui;mpi" TIMEOUT 600 PROCESSORS 2)

# DarkSheet's GUI part gives a particle piece's display the Lagrangian spacing as its opacity
# unit distance, about what ParaView gives a tet mesh (its default for an input without cells
# is the whole diagonal, which made the Color Map Editor picture faint); with a control
# before the part is loaded.
add_test(NAME GUI.ParticlePieceDefaults
  COMMAND "${PARAVIEW_EXECUTABLE}"
    "--script=${CMAKE_CURRENT_SOURCE_DIR}/TestParticlePieceDefaultsGUI.py" --exit)
set_tests_properties(GUI.ParticlePieceDefaults PROPERTIES
  ENVIRONMENT "${gui_env};DARKSHEET_OUTPUT=${DARKSHEET_TEST_OUTPUT_DIR}/gui"
  PASS_REGULAR_EXPRESSION "GUI particle piece starts with the Lagrangian spacing as its opacity unit distance"
  FAIL_REGULAR_EXPRESSION "Traceback|AssertionError|FAIL"
  LABELS "python;gui" TIMEOUT 600)
