# Fails when one of FILES ('|'-separated binaries) would load an HDF5 other than SONAME, the
# parallel build that ParaView's VTK links (Core/CMakeLists.txt), or none at all. ldd lists
# what the loader resolves, dependencies of dependencies included.
#   cmake -DSONAME=libhdf5_openmpi.so.103 "-DFILES=a|b" -P CheckHDF5Linkage.cmake
cmake_minimum_required(VERSION 3.16)
string(REGEX REPLACE "\\.so.*$" "" stem "${SONAME}")
string(REPLACE "|" ";" files "${FILES}")
set(failures "")
foreach(file IN LISTS files)
  execute_process(COMMAND ldd "${file}" OUTPUT_VARIABLE out ERROR_VARIABLE out
    RESULT_VARIABLE rc)
  string(REGEX MATCHALL "libhdf5[A-Za-z0-9_]*\\.so[.0-9]*" libraries "${out}")
  list(REMOVE_DUPLICATES libraries)
  message(STATUS "${file}: ${libraries}")
  set(others "${libraries}")
  list(FILTER others EXCLUDE REGEX "^${stem}(_|\\.)")
  if(NOT rc EQUAL 0 OR NOT SONAME IN_LIST libraries OR others)
    string(APPEND failures "\n  ${file}: '${libraries}' (ldd exit ${rc})")
  endif()
endforeach()
if(failures)
  message(FATAL_ERROR "Expected exactly the HDF5 ${SONAME}:${failures}")
endif()
