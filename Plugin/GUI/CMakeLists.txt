# DarkSheet's part in the Qt GUI, a plugin of its own: ParaView's Qt libraries (pqCore)
# pull Debian's serial HDF5 in, which pvpython and pvbatch must not load beside the
# parallel one (Core.HDF5.OnlyParaViewsHDF5), so the DarkSheet plugin has no Qt code and
# the GUI loads this one too. It reaches the mappers' process-wide state through
# DarkSheet::Rendering's shared library (vtkPhaseSpaceStillFrames).
find_package(Qt5 REQUIRED COMPONENTS Core Widgets)
paraview_plugin_add_auto_start(
  CLASS_NAME pqDarkSheetStillFrameProgress
  STARTUP startup
  SHUTDOWN shutdown
  INTERFACES ui_interfaces
  SOURCES ui_sources)
paraview_add_plugin(DarkSheetGUI
  REQUIRED_ON_CLIENT
  VERSION "${PROJECT_VERSION}"
  UI_INTERFACES ${ui_interfaces}
  SOURCES ${ui_sources} pqDarkSheetStillFrameProgress.cxx pqDarkSheetStillFrameProgress.h)
set_target_properties(DarkSheetGUI PROPERTIES AUTOMOC ON)
target_include_directories(DarkSheetGUI PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(DarkSheetGUI PRIVATE DarkSheet::Rendering)
