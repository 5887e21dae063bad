cmake_minimum_required(VERSION 3.16)
# C is needed too: ParaView's FindMPI fails without it.
project(DarkSheet VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  # Our numerics and renderers are built optimised; Debian's ParaView itself is -O0.
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

option(DARKSHEET_BUILD_PARAVIEW_PLUGIN "Build the VTK modules and the ParaView plugin" ON)
include(CTest)

add_subdirectory(Core)

if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_subdirectory(Testing/Core)
endif()

if(NOT DARKSHEET_BUILD_PARAVIEW_PLUGIN)
  return()
endif()

include(ParaViewPluginBuild.cmake OPTIONAL RESULT_VARIABLE _unused)
