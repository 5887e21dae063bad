// DarkSheet GL engine: see DepthRangePass.h.
#include "DepthRangePass.h"

#include "GL/ShaderLibrary.h"
#include "RayBuffers.h"

namespace darksheet
{

namespace
{
// The chords' count and mass bins into the grid records (depthbins.glsl): the set-up
// records walked in compute (depthrange.comp) or the tets rasterised (depthrange.frag,
// into the raster with no colour attachment drawn and no depth test), the same sums.
void AddChordsToBins(const PassFrame& frame, const ShaderLibrary& shaders, const RayBuffers& rays)
{
  rays.BindForTetPasses();
  if (frame.Draw.WalkDepthRange)
  {
    const ShaderProgram& walk = shaders.Get(ProgramKind::DepthRangeWalk);
    walk.Use();
    SetTetPassUniforms(walk, frame);
    frame.Rasterizer.WalkRecordsWith(walk, frame.Draw, frame.Camera, frame.Area, false);
    return;
  }
  const ShaderProgram& program = frame.Rasterizer.Program(layout::TetPass::DepthRange, frame.Draw);
  program.Use();
  SetTetPassUniforms(program, frame);
  frame.Rasterizer.Draw(layout::TetPass::DepthRange, frame.Draw, frame.Camera, frame.Area, false);
}
}

void DrawDepthRangePass(
  const PassFrame& frame, const ShaderLibrary& shaders, const RayBuffers& rays)
{
  AddChordsToBins(frame, shaders, rays);
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
  // Depth-bin masses -> depth range and slab ends, event counts -> the rejection bound as the
  // pixel's depth.
  const ShaderProgram& slabEnds = shaders.Get(ProgramKind::SlabEnds);
  slabEnds.Use();
  SetCameraUniforms(slabEnds, frame.Camera, frame.Area);
  SetSliceUniforms(slabEnds, frame.Settings.GridSlices, frame.Camera, frame.Scene);
  glUniform1i(slabEnds.Uniform("uK"), frame.Settings.K);
  glUniform1i(slabEnds.Uniform("uRejection"), frame.Settings.DepthTestRejection ? 1 : 0);
  glEnable(GL_DEPTH_TEST); // depth writes need the test on; ALWAYS writes every pixel
  glDepthFunc(GL_ALWAYS);
  glDepthMask(GL_TRUE);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glDepthMask(GL_FALSE);
  glDisable(GL_DEPTH_TEST);
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
}

} // namespace darksheet
