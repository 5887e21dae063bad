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

# ParaView's VTK links Debian's OpenMPI build of HDF5; a second HDF5 in the same process
# would corrupt its global state, so the core must link exactly that one.
set(DARKSHEET_HDF5_ROOT "/usr/lib/x86_64-linux-gnu/hdf5/openmpi" CACHE PATH
  "HDF5 build to link (must be the one ParaView's VTK uses)")
find_library(DARKSHEET_HDF5_LIBRARY hdf5 PATHS "${DARKSHEET_HDF5_ROOT}" NO_DEFAULT_PATH REQUIRED)
find_path(DARKSHEET_HDF5_INCLUDE_DIR hdf5.h PATHS /usr/include/hdf5/openmpi NO_DEFAULT_PATH REQUIRED)
find_package(MPI REQUIRED COMPONENTS C)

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
  Mesh/TetMeshView.h
  Mesh/PhaseSpaceMesh.h
  Mesh/PhaseSpaceMesh.cxx)
set(render_sources
  Render/Camera.h
  Render/Camera.cxx
  Render/TransferFunction.h
  Render/TransferFunction.cxx
  Render/RenderTypes.h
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
  Render/OverflowGridModel.cxx)

add_library(DarkSheetCore STATIC
  ${common_sources} ${io_sources} ${ics_sources} ${mesh_sources} ${render_sources})
set_target_properties(DarkSheetCore PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_features(DarkSheetCore PUBLIC cxx_std_17)
# The repository root, not Core/: every include names its module, "Core/IO/SnapshotIO.h",
# so that generic names (Error.h, Parallel.h) never land on the include path of ParaView's
# process or of the code around the core.
target_include_directories(DarkSheetCore
  PUBLIC "${PROJECT_SOURCE_DIR}" "${GLM_INCLUDE_DIR}"
  PRIVATE "${DARKSHEET_HDF5_INCLUDE_DIR}")
target_link_libraries(DarkSheetCore
  PUBLIC Threads::Threads
  PRIVATE PkgConfig::FFTW3 "${DARKSHEET_HDF5_LIBRARY}" MPI::MPI_C)
target_compile_definitions(DarkSheetCore PUBLIC GLM_FORCE_XYZW_ONLY)
