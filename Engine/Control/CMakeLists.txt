# DarkSheet engine control: plain C++17 policies around the GL engine (no VTK, no GL), so
# they are unit-tested without a context (Testing/Engine). A static PIC library, so it can
# go into the VTK mapper's shared module. StillFrameJob's process-wide registry lives in
# that module only (a GUI reaches it through vtkPhaseSpaceStillFrames), never link this
# library into a second shared object of the same process.
add_library(DarkSheetEngineControl STATIC
  InteractiveCoarsening.cxx
  StillFrameJob.cxx)
set_target_properties(DarkSheetEngineControl PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_features(DarkSheetEngineControl PUBLIC cxx_std_17)
target_include_directories(DarkSheetEngineControl PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
find_package(Threads REQUIRED)
target_link_libraries(DarkSheetEngineControl PUBLIC Threads::Threads)
