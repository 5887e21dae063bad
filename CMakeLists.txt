cmake_minimum_required(VERSION 3.16)
# C is needed too: ParaView's FindMPI fails without it.
project(DarkSheet VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  # Our numerics and renderers are built optimised; Debian's ParaView itself is -O0.
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
# Our code builds without warnings at -Wall -Wextra (keep it so).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  add_compile_options(-Wall -Wextra)
endif()

option(DARKSHEET_BUILD_PARAVIEW_PLUGIN "Build the VTK modules and the ParaView plugin" ON)
include(CTest)

# The core must link the HDF5 that ParaView's VTK links, Debian's parallel (OpenMPI) build
# (Core/CMakeLists.txt checks it). ParaView's config finds HDF5 again for VTK::hdf5, and
# would pick the serial one, so it runs first, with the parallel one preferred; the core's
# own search (also without the plugin) prefers it too and finds the same.
set(HDF5_PREFER_PARALLEL ON)
if(DARKSHEET_BUILD_PARAVIEW_PLUGIN)
  find_package(ParaView REQUIRED)
endif()

add_subdirectory(Core)
add_subdirectory(Engine)
add_subdirectory(Headless)
add_subdirectory(Applications/Headless)

if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_subdirectory(Testing/Core)
  add_subdirectory(Testing/Engine)
endif()

if(NOT DARKSHEET_BUILD_PARAVIEW_PLUGIN)
  return()
endif()

# Without this the plugin comes out as a static archive that LoadPlugin cannot load.
option(BUILD_SHARED_LIBS "Build shared libraries" ON)
include(GNUInstallDirs)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")

# DarkSheetGUI: the Qt GUI's part (Plugin/GUI/CMakeLists.txt says why it is separate).
set(darksheet_plugin_files "${CMAKE_CURRENT_SOURCE_DIR}/Plugin/paraview.plugin")
if(PARAVIEW_USE_QT)
  list(APPEND darksheet_plugin_files "${CMAKE_CURRENT_SOURCE_DIR}/Plugin/GUI/paraview.plugin")
endif()
paraview_plugin_scan(
  PLUGIN_FILES ${darksheet_plugin_files}
  ENABLE_BY_DEFAULT ON
  PROVIDES_PLUGINS darksheet_plugins
  REQUIRES_MODULES darksheet_required_modules)
foreach(module IN LISTS darksheet_required_modules)
  if(NOT TARGET "${module}")
    message(FATAL_ERROR "ParaView lacks the module ${module} that DarkSheet needs.")
  endif()
endforeach()
paraview_plugin_build(
  RUNTIME_DESTINATION "${CMAKE_INSTALL_BINDIR}"
  LIBRARY_DESTINATION "${CMAKE_INSTALL_LIBDIR}"
  LIBRARY_SUBDIRECTORY "${PARAVIEW_PLUGIN_SUBDIR}"
  PLUGINS ${darksheet_plugins})
# Where LoadPlugin and PV_PLUGIN_PATH find the plugin in the build tree.
set(DARKSHEET_PLUGIN_DIR
  "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/${PARAVIEW_PLUGIN_SUBDIR}/DarkSheet")

add_subdirectory(Applications)
if(BUILD_TESTING)
  add_subdirectory(Testing)
endif()
