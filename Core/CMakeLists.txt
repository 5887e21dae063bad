# DarkSheet core: plain C++17 numerics with GLM, no VTK types (the TTK way), unit-tested
# without VTK or OpenGL (Testing/Core mirrors the folders). One folder per pipeline stage:
#   Common/  the error type and the parallel-for that every module uses
#   IO/      GADGET legacy and HDF5 snapshots read into (and written from) a ParticleSet
#   ICs/     the Zel'dovich generator and its cosmology: synthetic particle sets
#   Mesh/    particles on the Lagrangian grid and their phase-space tessellation
#   Render/  camera, transfer function, the exact reference renderer (the oracle GPU images
#            are judged against) and the CPU model of the GPU engine's overflow grid

find_path(GLM_INCLUDE_DIR glm/glm.hpp REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
find_package(Threads REQUIRED)

# HDF5. ParaView's VTK links Debian's OpenMPI build of HDF5 (libhdf5_openmpi); a second
# HDF5 in the same process would corrupt its global state, so the core links exactly that
# one, with or without the plugin. HDF5_PREFER_PARALLEL (top-level CMakeLists.txt, set before
# ParaView is found, whose config finds HDF5 for VTK::hdf5 -> hdf5::hdf5) makes that search
# and this one pick the parallel build; the checks below make configure fail otherwise.
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(MPI REQUIRED COMPONENTS C) # hdf5.h of the parallel build includes mpi.h
if(NOT TARGET hdf5::hdf5)
  message(FATAL_ERROR "DarkSheet: FindHDF5 made no hdf5::hdf5 target (CMake >= 3.19 does).")
endif()
get_target_property(darksheet_hdf5_library hdf5::hdf5 IMPORTED_LOCATION)
set(darksheet_hdf5_fix
  "If the build directory was configured before DarkSheet asked for the parallel HDF5, its "
  "cache holds the serial one: run cmake -U 'HDF5_*' on it, or use a fresh one.")
if(NOT HDF5_IS_PARALLEL)
  message(FATAL_ERROR "DarkSheet: the HDF5 found, ${darksheet_hdf5_library}, is not the "
    "parallel (MPI) build that ParaView's VTK links; a second HDF5 in ParaView's process "
    "corrupts its state. Install libhdf5-openmpi-dev. " ${darksheet_hdf5_fix})
endif()
# The SONAME of the HDF5 found, and with ParaView the one its VTK libraries were linked
# against (what the loader will put in ParaView's process): they must be the same.
find_program(DARKSHEET_READELF NAMES readelf)
if(DARKSHEET_READELF)
  get_filename_component(resolved "${darksheet_hdf5_library}" REALPATH)
  execute_process(COMMAND "${DARKSHEET_READELF}" -d "${resolved}" OUTPUT_VARIABLE dynamic)
  string(REGEX MATCH "Library soname: \\[([^]]+)\\]" _ "${dynamic}")
  set(DARKSHEET_HDF5_SONAME "${CMAKE_MATCH_1}")
endif()
if(TARGET VTK::hdf5)
  set(vtk_hdf5_user "")
  foreach(candidate IN ITEMS VTK::IOHDF VTK::xdmf2 VTK::h5part VTK::exodusII)
    if(TARGET ${candidate})
      get_target_property(configurations ${candidate} IMPORTED_CONFIGURATIONS)
      list(GET configurations 0 configuration)
      get_target_property(vtk_hdf5_user ${candidate} IMPORTED_LOCATION_${configuration})
      break()
    endif()
  endforeach()
  if(NOT DARKSHEET_READELF OR NOT DARKSHEET_HDF5_SONAME OR NOT vtk_hdf5_user)
    message(FATAL_ERROR "DarkSheet: cannot tell which HDF5 ParaView's VTK links (readelf: "
      "'${DARKSHEET_READELF}', VTK library using HDF5: '${vtk_hdf5_user}', SONAME of "
      "${darksheet_hdf5_library}: '${DARKSHEET_HDF5_SONAME}').")
  endif()
  execute_process(COMMAND "${DARKSHEET_READELF}" -d "${vtk_hdf5_user}" OUTPUT_VARIABLE dynamic)
  string(REGEX MATCHALL "Shared library: \\[libhdf5[^]]*\\]" needed "${dynamic}")
  list(FILTER needed EXCLUDE REGEX "_hl|_cpp|fortran")
  string(REGEX REPLACE "Shared library: \\[([^]]+)\\]" "\\1" needed "${needed}")
  if(NOT needed STREQUAL DARKSHEET_HDF5_SONAME)
    message(FATAL_ERROR "DarkSheet: ParaView's VTK (${vtk_hdf5_user}) is linked against "
      "'${needed}', but the HDF5 found, ${darksheet_hdf5_library}, is "
      "${DARKSHEET_HDF5_SONAME}. " ${darksheet_hdf5_fix})
  endif()
  set(darksheet_hdf5_as " as ParaView's VTK (${vtk_hdf5_user})")
endif()
message(STATUS "DarkSheet: parallel HDF5 ${HDF5_VERSION}, ${darksheet_hdf5_library} "
  "(${DARKSHEET_HDF5_SONAME})${darksheet_hdf5_as}")
# For the tests' check of what the binaries load (Testing/Core).
set(DARKSHEET_HDF5_SONAME "${DARKSHEET_HDF5_SONAME}" PARENT_SCOPE)
# The core's HDF5, also for code that calls HDF5 itself (TestSnapshotIO writes odd files).
add_library(DarkSheetHDF5 INTERFACE)
target_link_libraries(DarkSheetHDF5 INTERFACE hdf5::hdf5 MPI::MPI_C)

# One list per module, in pipeline order; headers are listed so that IDEs show them.
set(common_sources
  Common/Error.h
  Common/Parallel.h)
set(io_sources
  IO/ParticleSet.h
  IO/SnapshotIO.h
  IO/GadgetIOCommon.h
  IO/GadgetLegacyIO.cxx
  IO/GadgetHDF5IO.cxx)
set(ics_sources
  ICs/Cosmology.h
  ICs/Cosmology.cxx
  ICs/ZeldovichGenerator.h
  ICs/ZeldovichGenerator.cxx)
set(mesh_sources
  Mesh/LagrangianGrid.h
  Mesh/LagrangianGrid.cxx
  Mesh/LagrangianBlock.h
  Mesh/LagrangianBlock.cxx
  Mesh/TetMeshView.h
  Mesh/PhaseSpaceMesh.h
  Mesh/PhaseSpaceMesh.cxx
  Mesh/LagrangianLod.h
  Mesh/LagrangianLod.cxx
  Mesh/LagrangianBoxes.h
  Mesh/LagrangianBoxes.cxx
  Mesh/BrickCuts.h
  Mesh/BrickCuts.cxx
  Mesh/LodCell.h
  Mesh/LodCell.cxx
  Mesh/BoxLod.h
  Mesh/BoxLod.cxx)
set(render_sources
  Render/Camera.h
  Render/Camera.cxx
  Render/RayBrick.h
  Render/RayBrick.cxx
  Render/TransferFunction.h
  Render/TransferFunction.cxx
  Render/RenderTypes.h
  Render/LaneMath.h
  Render/LaneMath.cxx
  Render/Compositing.h
  Render/Compositing.cxx
  Render/ImageCompare.h
  Render/ImageCompare.cxx
  Render/TransferFunctionPresets.h
  Render/TransferFunctionPresets.cxx
  Render/ConvexClip.h
  Render/ConvexClip.cxx
  Render/ReferenceRenderer.h
  Render/ReferenceRenderer.cxx
  Render/OverflowGridModel.h
  Render/OverflowGridModel.cxx
  Render/OverflowGridRules.h)

add_library(DarkSheetCore STATIC
  ${common_sources} ${io_sources} ${ics_sources} ${mesh_sources} ${render_sources})
set_target_properties(DarkSheetCore PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_features(DarkSheetCore PUBLIC cxx_std_17)
# The repository root, not Core/: every include names its module, "Core/IO/SnapshotIO.h",
# so that generic names (Error.h, Parallel.h) never land on the include path of ParaView's
# process or of the code around the core.
target_include_directories(DarkSheetCore
  PUBLIC "${PROJECT_SOURCE_DIR}" "${GLM_INCLUDE_DIR}")
target_link_libraries(DarkSheetCore
  PUBLIC Threads::Threads
  PRIVATE PkgConfig::FFTW3 DarkSheetHDF5)
target_compile_definitions(DarkSheetCore PUBLIC GLM_FORCE_XYZW_ONLY)

# glibc's libmvec (2.35 and later) for the compositing's batched expm1
# (Render/LaneMath.h); without it the scalar std::expm1 is used.
include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_LIBRARIES mvec)
check_cxx_source_compiles([=[
#include <emmintrin.h>
extern "C" __m128d _ZGVbN2v_expm1(__m128d);
int main() { double out[2]; _mm_storeu_pd(out, _ZGVbN2v_expm1(_mm_set1_pd(0.5))); return out[0] > 0.0 ? 0 : 1; }
]=] DARKSHEET_HAVE_LIBMVEC)
unset(CMAKE_REQUIRED_LIBRARIES)
if(DARKSHEET_HAVE_LIBMVEC)
  set_source_files_properties(Render/LaneMath.cxx PROPERTIES COMPILE_DEFINITIONS DARKSHEET_HAVE_LIBMVEC=1)
  target_link_libraries(DarkSheetCore PRIVATE mvec)
else()
  message(STATUS "DarkSheet: no libmvec; compositing uses the scalar expm1")
endif()
