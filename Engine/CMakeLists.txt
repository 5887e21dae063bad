# DarkSheet GL engine: plain C++17 + OpenGL 4.3 core (libepoxy) + GLM, no VTK, no window
# system (the EGL context of the headless programs is Headless/).
# A static PIC library, so it can go into the VTK mapper's shared module and into the
# headless renderer alike. Shaders live one per file in shaders/ and are embedded at build
# time (darksheet_embed_shaders below), so the library needs no files at run time.
find_package(PkgConfig REQUIRED)
# GLOBAL: the GL tests call GL directly too.
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET GLOBAL epoxy)

# darksheet_embed_shaders(<output .cxx> <output .h> <files...>)
# Turns each file shaders/<name>.<ext> into `extern const char* const <name>_<ext>;` in
# namespace darksheet::shaders, defined as a raw string literal in the generated .cxx. The
# generation runs at build time (cmake -P), so editing a shader rebuilds the library.
function(darksheet_embed_shaders out_cxx out_h)
  set(inputs)
  foreach(file IN LISTS ARGN)
    list(APPEND inputs "${CMAKE_CURRENT_SOURCE_DIR}/${file}")
  endforeach()
  string(REPLACE ";" "|" input_arg "${inputs}")
  add_custom_command(
    OUTPUT "${out_cxx}" "${out_h}"
    COMMAND "${CMAKE_COMMAND}" "-DINPUTS=${input_arg}" "-DOUT_CXX=${out_cxx}"
      "-DOUT_H=${out_h}" -P "${CMAKE_CURRENT_SOURCE_DIR}/cmake/EmbedShaders.cmake"
    DEPENDS ${inputs} "${CMAKE_CURRENT_SOURCE_DIR}/cmake/EmbedShaders.cmake"
    COMMENT "Embedding DarkSheet GL shaders"
    VERBATIM)
endfunction()

set(shader_files
  shaders/common.glsl
  shaders/tet.vert
  shaders/tet.geom
  shaders/depthrange.frag
  shaders/kbuffer.frag
  shaders/column.frag
  shaders/columnmass.comp
  shaders/columnfixed.glsl
  shaders/columnfixed.frag
  shaders/fullscreen.vert
  shaders/resolve.frag
  shaders/magnify.frag
  shaders/slabends.frag
  shaders/slicemap.glsl
  shaders/tetsetup.glsl
  shaders/tetsetup.comp
  shaders/tetquad.vert
  shaders/drawsplit.comp
  shaders/floor_raster.frag
  shaders/floor_add.frag
  shaders/floor_insert.frag
  shaders/floor_walk.comp
  shaders/recordwalk.glsl
  shaders/depthbins.glsl
  shaders/depthrange.comp)
set(generated_dir "${CMAKE_CURRENT_BINARY_DIR}/generated")
darksheet_embed_shaders("${generated_dir}/EngineShaders.cxx" "${generated_dir}/EngineShaders.h"
  ${shader_files})

# Documentation/engine.md maps these files to the method.
add_library(DarkSheetGLEngine STATIC
  PhaseSpaceGLEngine.cxx
  EngineLayout.cxx
  FramePlan.cxx
  FrameUniforms.cxx
  ImageReadback.cxx
  TetGeometry.cxx
  LagrangianBoxTable.cxx
  TetRasterizer.cxx
  GL/GLCapabilityProbe.cxx
  GL/GLDebug.cxx
  GL/GLResources.cxx
  GL/GLStateGuard.cxx
  GL/GLTimers.cxx
  GL/ShaderLibrary.cxx
  GL/ShaderSources.cxx
  Passes/PassFrame.cxx
  Passes/RayBuffers.cxx
  Passes/DepthRangePass.cxx
  Passes/KBufferPass.cxx
  Passes/ColumnPass.cxx
  Passes/ResolvePass.cxx
  Passes/MagnifyPass.cxx
  Passes/FloorCalibration.cxx
  "${generated_dir}/EngineShaders.cxx")
set_target_properties(DarkSheetGLEngine PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(DarkSheetGLEngine
  PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}"
  PRIVATE "${generated_dir}")
target_link_libraries(DarkSheetGLEngine
  PUBLIC DarkSheetCore
  PRIVATE PkgConfig::EPOXY)

# The interactive-coarsening controller: no GL, no VTK (the mapper drives it).
add_subdirectory(Control)
