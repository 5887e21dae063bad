# darksheet-render: renders the embedded Zel'dovich default, or a snapshot, with the exact
# CPU reference renderer to a PNG. Needs no display and no OpenGL.
add_executable(darksheet-render darksheet-render.cxx)
target_link_libraries(darksheet-render PRIVATE
  DarkSheet::Filters DarkSheet::Rendering VTK::RenderingCore VTK::CommonDataModel)
# Find the module libraries next to the plugin in the build tree.
set_target_properties(darksheet-render PROPERTIES BUILD_RPATH "${DARKSHEET_PLUGIN_DIR}")

# darksheet-benchmark-read: times reading, meshing and reference rendering of synthetic
# snapshots and prints markdown tables (a benchmark, not a test; see
# Utilities/benchmark-read-mesh.sh).
add_executable(darksheet-benchmark-read darksheet-benchmark-read.cxx)
target_link_libraries(darksheet-benchmark-read PRIVATE
  DarkSheet::Filters DarkSheet::Rendering DarkSheetCore
  VTK::RenderingCore VTK::CommonDataModel VTK::CommonCore)
set_target_properties(darksheet-benchmark-read PROPERTIES BUILD_RPATH "${DARKSHEET_PLUGIN_DIR}")

# darksheet-benchmark-mappers: DarkSheet's GPU mapper against VTK's unstructured-grid volume
# mappers (projected tetrahedra, Bunyk ray casting, resample-to-image + GPU ray casting):
# frame times and PSNR against the exact reference; prints a markdown table (a benchmark,
# not a test; see Utilities/benchmark-mappers.sh, which runs it under xvfb-run).
add_executable(darksheet-benchmark-mappers darksheet-benchmark-mappers.cxx)
target_link_libraries(darksheet-benchmark-mappers PRIVATE
  DarkSheet::Filters DarkSheet::Rendering DarkSheetCore
  VTK::RenderingCore VTK::RenderingOpenGL2 VTK::RenderingVolume VTK::RenderingVolumeOpenGL2
  VTK::FiltersCore VTK::CommonDataModel VTK::CommonCore)
vtk_module_autoinit(TARGETS darksheet-benchmark-mappers
  MODULES VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2)
set_target_properties(darksheet-benchmark-mappers PROPERTIES BUILD_RPATH "${DARKSHEET_PLUGIN_DIR}")
