# The Qt client's part (ParaView's GUI only; pvpython and pvbatch load the same plugin and
# never instantiate its UI interfaces): progressive still frames with ParaView's progress bar.
set(ui_interfaces)
set(ui_sources)
if(PARAVIEW_USE_QT)
  find_package(Qt5 REQUIRED COMPONENTS Core Widgets)
  paraview_plugin_add_auto_start(
    CLASS_NAME pqDarkSheetStillFrameProgress
    STARTUP startup
    SHUTDOWN shutdown
    INTERFACES ui_interfaces
    SOURCES ui_sources)
  list(APPEND ui_sources
    Qt/pqDarkSheetStillFrameProgress.cxx
    Qt/pqDarkSheetStillFrameProgress.h)
endif()

paraview_add_plugin(DarkSheet
  REQUIRED_ON_SERVER
  VERSION "${PROJECT_VERSION}"
  MODULES DarkSheet::Filters DarkSheet::Rendering DarkSheet::Representation
  MODULE_FILES
    "${PROJECT_SOURCE_DIR}/Filters/vtk.module"
    "${PROJECT_SOURCE_DIR}/Rendering/vtk.module"
    "${CMAKE_CURRENT_SOURCE_DIR}/Representation/vtk.module"
  UI_INTERFACES ${ui_interfaces}
  SOURCES ${ui_sources}
  SERVER_MANAGER_XML DarkSheet.xml
  XML_DOCUMENTATION OFF)
if(PARAVIEW_USE_QT)
  # moc for the plugin's Qt classes only (not for the VTK modules built here).
  set_target_properties(DarkSheet PROPERTIES AUTOMOC ON)
  target_include_directories(DarkSheet PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/Qt")
endif()
