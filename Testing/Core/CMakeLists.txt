# Unit tests of the VTK-free core (GoogleTest). Each TestX.cxx is one executable; every
# test case is registered with ctest.
include(GoogleTest)

set(DARKSHEET_TEST_DATA_DIR "${PROJECT_SOURCE_DIR}/Testing/Data")

# One folder per core module (Core/IO, ICs, Mesh, Render). The executables stay in this
# folder's build directory; ctest names are Core.<suite>.<case>.
function(darksheet_core_test source)
  get_filename_component(test_name "${source}" NAME_WE)
  add_executable(${test_name} "${source}")
  target_link_libraries(${test_name} PRIVATE DarkSheetCore GTest::gtest GTest::gtest_main)
  target_compile_definitions(${test_name} PRIVATE
    DARKSHEET_TEST_DATA_DIR="${DARKSHEET_TEST_DATA_DIR}")
  gtest_discover_tests(${test_name} TEST_PREFIX "Core." DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS core)
endfunction()

# --- IO: the snapshot readers and writers (Core/IO/GadgetLegacyIO.cxx, GadgetHDF5IO.cxx) ---
darksheet_core_test(IO/TestSnapshotIO.cxx)
# TestSnapshotIO builds odd HDF5 files itself (SWIFT layout, missing groups), so it needs the
# same HDF5 as the core (DarkSheetHDF5: hdf5::hdf5 and MPI, as hdf5.h of the parallel build
# includes mpi.h).
target_link_libraries(TestSnapshotIO PRIVATE DarkSheetHDF5)

# DumpSnapshot writes what our reader sees in a plain binary layout, so that the yt check
# below compares our reader with an independent one.
add_executable(DumpSnapshot IO/DumpSnapshot.cxx)
target_link_libraries(DumpSnapshot PRIVATE DarkSheetCore)
add_test(NAME Reader.AgainstYt
  COMMAND /usr/bin/python3 "${PROJECT_SOURCE_DIR}/Testing/Python/TestReaderAgainstYt.py"
    "$<TARGET_FILE:DumpSnapshot>" "${DARKSHEET_TEST_DATA_DIR}/gadget4-n32")
set_tests_properties(Reader.AgainstYt PROPERTIES LABELS "core;python" TIMEOUT 600)

# --- ICs: the Zel'dovich generator and its cosmology -----------------------------------------
darksheet_core_test(ICs/TestZeldovich.cxx)

# --- Mesh: the Lagrangian grid and the phase-space tessellation -----------------------------
darksheet_core_test(Mesh/TestPhaseSpaceMesh.cxx)
darksheet_core_test(Mesh/TestBlockTessellation.cxx)
darksheet_core_test(Mesh/TestLodTree.cxx)
darksheet_core_test(Mesh/TestLagrangianBoxes.cxx)
darksheet_core_test(Mesh/TestBrickCuts.cxx)
# Box level of detail (Core/Mesh/BoxLod.h) against the grid's LOD mesh: Rendering's VTK-free
# PhaseSpaceLodMesh.cxx, compiled in as the reference.
darksheet_core_test(Mesh/TestBoxLod.cxx)
target_sources(TestBoxLod PRIVATE "${PROJECT_SOURCE_DIR}/Rendering/PhaseSpaceLodMesh.cxx")
target_include_directories(TestBoxLod PRIVATE "${PROJECT_SOURCE_DIR}/Rendering")
# The compact octree (issue 11 §4): its host bytes per cell, and its float bounds conservative.
darksheet_core_test(Mesh/TestCompactLodTree.cxx)

# --- Render: convex clipping, the exact reference renderer, the overflow-grid model ---------
darksheet_core_test(Render/TestConvexClip.cxx)
darksheet_core_test(Render/TestLaneMath.cxx)
darksheet_core_test(Render/TestReferenceRenderer.cxx)
darksheet_core_test(Render/TestRayBrick.cxx)
darksheet_core_test(Render/TestOverflowGridModel.cxx)
darksheet_core_test(Render/TestBoxRendering.cxx)
darksheet_core_test(Render/TestBoxRenderMemory.cxx) # replaces operator new: its own executable
# Box mode against the explicit mesh, time and frame memory (a benchmark, not a test).
add_executable(BenchmarkBoxRendering Render/BenchmarkBoxRendering.cxx)
target_link_libraries(BenchmarkBoxRendering PRIVATE DarkSheetCore)

# What the binaries load: only the parallel HDF5 that ParaView's VTK links, the one the core
# was configured with (Core/CMakeLists.txt), never a second one.
if(DARKSHEET_HDF5_SONAME)
  set(hdf5_users "$<TARGET_FILE:TestSnapshotIO>|$<TARGET_FILE:DumpSnapshot>")
  string(APPEND hdf5_users "|$<TARGET_FILE:darksheet-egl-render>")
  if(DARKSHEET_BUILD_PARAVIEW_PLUGIN)
    string(APPEND hdf5_users "|$<TARGET_FILE:DarkSheet>|$<TARGET_FILE:darksheet-render>")
  endif()
  add_test(NAME Core.HDF5.OnlyParaViewsHDF5
    COMMAND "${CMAKE_COMMAND}" "-DSONAME=${DARKSHEET_HDF5_SONAME}" "-DFILES=${hdf5_users}"
      -P "${CMAKE_CURRENT_SOURCE_DIR}/CheckHDF5Linkage.cmake")
  set_tests_properties(Core.HDF5.OnlyParaViewsHDF5 PROPERTIES LABELS core)
endif()
