paraview_add_plugin(DarkSheet
  REQUIRED_ON_SERVER
  VERSION "${PROJECT_VERSION}"
  MODULES DarkSheet::Filters DarkSheet::Rendering
  MODULE_FILES
    "${PROJECT_SOURCE_DIR}/Filters/vtk.module"
    "${PROJECT_SOURCE_DIR}/Rendering/vtk.module"
  SERVER_MANAGER_XML DarkSheet.xml
  XML_DOCUMENTATION OFF)
