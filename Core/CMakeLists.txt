# DarkSheet core: plain C++17 numerics with GLM, no VTK types (the TTK way).
# Snapshot decoding, Lagrangian indexing, tessellation, the Zel'dovich generator and the
# exact reference renderer live here and are unit-tested without VTK or OpenGL.

find_path(GLM_INCLUDE_DIR glm/glm.hpp REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
find_package(Threads REQUIRED)

# ParaView's VTK links Debian's OpenMPI build of HDF5; a second HDF5 in the same process
# would corrupt its global state, so the core must link exactly that one.
set(DARKSHEET_HDF5_ROOT "/usr/lib/x86_64-linux-gnu/hdf5/openmpi" CACHE PATH
  "HDF5 build to link (must be the one ParaView's VTK uses)")
find_library(DARKSHEET_HDF5_LIBRARY hdf5 PATHS "${DARKSHEET_HDF5_ROOT}" NO_DEFAULT_PATH REQUIRED)
find_path(DARKSHEET_HDF5_INCLUDE_DIR hdf5.h PATHS /usr/include/hdf5/openmpi NO_DEFAULT_PATH REQUIRED)
find_package(MPI REQUIRED COMPONENTS C)

set(core_sources
  GadgetLegacyIO.cxx
  GadgetHDF5IO.cxx
  LagrangianGrid.cxx
  PhaseSpaceMesh.cxx
  Cosmology.cxx
  ZeldovichGenerator.cxx
  ReferenceRenderer.cxx
  OverflowGridModel.cxx
  ConvexClip.cxx
  TransferFunctionPresets.cxx
)
# Helpers add their files to the list above as they land; tolerate missing ones while
# the core is being built up.
set(existing_sources)
foreach(src IN LISTS core_sources)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${src}")
    list(APPEND existing_sources "${src}")
  endif()
endforeach()

add_library(DarkSheetCore STATIC ${existing_sources})
set_target_properties(DarkSheetCore PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_features(DarkSheetCore PUBLIC cxx_std_17)
target_include_directories(DarkSheetCore
  PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}" "${GLM_INCLUDE_DIR}"
  PRIVATE "${DARKSHEET_HDF5_INCLUDE_DIR}")
target_link_libraries(DarkSheetCore
  PUBLIC Threads::Threads
  PRIVATE PkgConfig::FFTW3 "${DARKSHEET_HDF5_LIBRARY}" MPI::MPI_C)
target_compile_definitions(DarkSheetCore PUBLIC GLM_FORCE_XYZW_ONLY)
