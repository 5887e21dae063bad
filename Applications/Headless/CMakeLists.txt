# darksheet-egl-render: the GPU engine through EGL, with no X, VTK or ParaView, so that it
# runs on GPU servers where only a driver is installed (issue: headless EGL renderer).
find_package(PNG REQUIRED)
add_executable(darksheet-egl-render darksheet-egl-render.cxx)
target_link_libraries(darksheet-egl-render PRIVATE DarkSheetGLEngine DarkSheetHeadless DarkSheetCore PNG::PNG)
set_target_properties(darksheet-egl-render PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")

# darksheet-benchmark-massmap: the GPU mass map against the exact CPU deposit, one process.
add_executable(darksheet-benchmark-massmap darksheet-benchmark-massmap.cxx)
target_link_libraries(darksheet-benchmark-massmap PRIVATE DarkSheetGLEngine DarkSheetHeadless DarkSheetCore)
set_target_properties(darksheet-benchmark-massmap PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
