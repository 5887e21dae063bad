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
