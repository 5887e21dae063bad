paraview_add_plugin(DarkSheet
  REQUIRED_ON_SERVER
  VERSION "${PROJECT_VERSION}"
  MODULES DarkSheet::Filters DarkSheet::Rendering DarkSheet::Representation
  MODULE_FILES
    "${PROJECT_SOURCE_DIR}/Filters/vtk.module"
    "${PROJECT_SOURCE_DIR}/Rendering/vtk.module"
    "${CMAKE_CURRENT_SOURCE_DIR}/Representation/vtk.module"
  SERVER_MANAGER_XML DarkSheet.xml
  XML_DOCUMENTATION OFF)
