# GPU engine tests (GoogleTest). Each TestX.cxx is one executable that makes its own
# headless EGL context (no DISPLAY needed: the EGL device platform, else Mesa surfaceless,
# e.g. llvmpipe on CI); every test case is registered with ctest under the label "gl".
include(GoogleTest)

set(DARKSHEET_TEST_DATA_DIR "${PROJECT_SOURCE_DIR}/Testing/Data")

file(GLOB gl_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/Test*.cxx")
foreach(test_source IN LISTS gl_tests)
  get_filename_component(test_name "${test_source}" NAME_WE)
  add_executable(${test_name} "${test_source}")
  target_link_libraries(${test_name} PRIVATE DarkSheetGLEngine DarkSheetHeadless DarkSheetCore GTest::gtest
    GTest::gtest_main)
  target_include_directories(${test_name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_compile_definitions(${test_name} PRIVATE
    DARKSHEET_TEST_DATA_DIR="${DARKSHEET_TEST_DATA_DIR}")
  # The tests call GL directly too (state checks, depth textures).
  target_link_libraries(${test_name} PRIVATE PkgConfig::EPOXY)
  gtest_discover_tests(${test_name} TEST_PREFIX "GL." DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS gl TIMEOUT 300)
endforeach()

# The headless renderer as a user runs it: no DISPLAY, EGL only. It must render the real
# snapshot and the Zel'dovich default, write a PNG and a column-density file, and fail
# cleanly (exit 1 with a message naming the file) on a bad snapshot.
add_test(NAME GL.HeadlessRenderer.Snapshot
  COMMAND "${CMAKE_COMMAND}" -E env --unset=DISPLAY "$<TARGET_FILE:darksheet-egl-render>"
    --snapshot "${PROJECT_SOURCE_DIR}/Testing/Data/gadget4-n32/hdf5/snapshot_002.hdf5"
    --size 96 80 --k 8 --output "${CMAKE_BINARY_DIR}/Testing/Temporary/egl-snapshot.png"
    --column-output "${CMAKE_BINARY_DIR}/Testing/Temporary/egl-snapshot.f32")
add_test(NAME GL.HeadlessRenderer.Zeldovich
  COMMAND "${CMAKE_COMMAND}" -E env --unset=DISPLAY "$<TARGET_FILE:darksheet-egl-render>"
    --grid 16 --size 64 64 --output "${CMAKE_BINARY_DIR}/Testing/Temporary/egl-zeldovich.png")
add_test(NAME GL.HeadlessRenderer.BadInput
  COMMAND bash -c "unset DISPLAY; out=$(\"$0\" --snapshot \"$1\" --size 32 32 2>&1); rc=$?; echo \"$out\"; [ $rc -eq 1 ] && [[ $out == *README.md* ]]"
    "$<TARGET_FILE:darksheet-egl-render>"
    "${PROJECT_SOURCE_DIR}/Testing/Data/gadget4-n32/README.md")
# --model: the GPU within 1/255 of the CPU model of its overflow grid on >= 95 % of pixels
# (measured 53.4 dB, 0.978), far closer than to the exact image (44.3 dB).
add_test(NAME GL.HeadlessRenderer.Model
  COMMAND "${CMAKE_COMMAND}" -E env --unset=DISPLAY "$<TARGET_FILE:darksheet-egl-render>"
    --snapshot "${PROJECT_SOURCE_DIR}/Testing/Data/gadget4-n32/hdf5/snapshot_002.hdf5"
    --size 48 48 --k 8 --slices 16 --model
    --output "${CMAKE_BINARY_DIR}/Testing/Temporary/egl-model.png")
set_tests_properties(GL.HeadlessRenderer.Model PROPERTIES LABELS gl
  PASS_REGULAR_EXPRESSION "GPU against the model PSNR [0-9.]+ dB \\(0\\.9[5-9]")
set_tests_properties(GL.HeadlessRenderer.Snapshot GL.HeadlessRenderer.Zeldovich PROPERTIES
  LABELS gl PASS_REGULAR_EXPRESSION "wrote .*png")
set_tests_properties(GL.HeadlessRenderer.BadInput PROPERTIES LABELS gl)

# Box level of detail: TestGLBoxLod compares the GPU frame with the CPU engine's box LOD
# mesh (Rendering's VTK-free PhaseSpaceLodMesh.cxx, compiled in).
target_sources(TestGLBoxLod PRIVATE "${PROJECT_SOURCE_DIR}/Rendering/PhaseSpaceLodMesh.cxx")
target_include_directories(TestGLBoxLod PRIVATE "${PROJECT_SOURCE_DIR}/Rendering")
