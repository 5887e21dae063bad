# darksheet-render: renders the embedded Zel'dovich default, or a snapshot, with the exact
# CPU reference renderer to a PNG. Needs no display and no OpenGL.
add_executable(darksheet-render darksheet-render.cxx)
target_link_libraries(darksheet-render PRIVATE
  DarkSheet::Filters DarkSheet::Rendering VTK::RenderingCore VTK::CommonDataModel)
# Find the module libraries next to the plugin in the build tree.
set_target_properties(darksheet-render PROPERTIES BUILD_RPATH "${DARKSHEET_PLUGIN_DIR}")
