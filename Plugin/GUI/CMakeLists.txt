# DarkSheet's part in the Qt GUI, a plugin of its own: ParaView's Qt libraries (pqCore)
# pull Debian's serial HDF5 in, which pvpython and pvbatch must not load beside the
# parallel one (Core.HDF5.OnlyParaViewsHDF5), so the DarkSheet plugin has no Qt code and
# the GUI loads this one too. It reaches the mappers' process-wide state through
# DarkSheet::Rendering's shared library (vtkPhaseSpaceStillFrames).
find_package(Qt5 REQUIRED COMPONENTS Core Widgets)
# Each auto-start call sets its own variables (it does not append).
paraview_plugin_add_auto_start(
  CLASS_NAME pqDarkSheetStillFrameProgress
  STARTUP startup
  SHUTDOWN shutdown
  INTERFACES progress_interfaces
  SOURCES progress_sources)
paraview_plugin_add_auto_start(
  CLASS_NAME pqDarkSheetParticlePieceDefaults
  STARTUP startup
  SHUTDOWN shutdown
  INTERFACES defaults_interfaces
  SOURCES defaults_sources)
paraview_add_plugin(DarkSheetGUI
  REQUIRED_ON_CLIENT
  VERSION "${PROJECT_VERSION}"
  UI_INTERFACES ${progress_interfaces} ${defaults_interfaces}
  SOURCES ${progress_sources} ${defaults_sources}
    pqDarkSheetStillFrameProgress.cxx pqDarkSheetStillFrameProgress.h
    pqDarkSheetParticlePieceDefaults.cxx pqDarkSheetParticlePieceDefaults.h)
set_target_properties(DarkSheetGUI PROPERTIES AUTOMOC ON)
target_include_directories(DarkSheetGUI PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
# DarkSheet::Filters: the particle piece's field data and its tet mesh's unit distance.
target_link_libraries(DarkSheetGUI PRIVATE DarkSheet::Rendering DarkSheet::Filters)
