# DarkSheet headless GL: an EGL context (device platform, else Mesa surfaceless) and a host
# framebuffer, for the programs and tests that run the engine with no window system. The
# plugin does not link it (ParaView brings its own context).
find_package(PkgConfig REQUIRED)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
add_library(DarkSheetHeadless STATIC HeadlessEGLContext.cxx HostFramebuffer.cxx)
set_target_properties(DarkSheetHeadless PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(DarkSheetHeadless PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(DarkSheetHeadless
  PUBLIC DarkSheetCore
  PRIVATE PkgConfig::EPOXY PkgConfig::EGL)
