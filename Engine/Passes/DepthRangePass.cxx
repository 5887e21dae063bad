// DarkSheet GL engine: see DepthRangePass.h.
#include "DepthRangePass.h"

#include "GL/ShaderLibrary.h"

namespace darksheet
{

void DrawDepthRangePass(const PassFrame& frame, const ShaderLibrary& shaders)
{
  const ShaderProgram& program = frame.Rasterizer.Program(layout::TetPass::DepthRange, frame.Draw);
  program.Use();
  SetTetPassUniforms(program, frame);
  frame.Rasterizer.Draw(layout::TetPass::DepthRange, frame.Draw, frame.Camera, frame.Area, false);
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
  // Depth-bin masses -> slab ends, per pixel.
  const ShaderProgram& slabEnds = shaders.Get(ProgramKind::SlabEnds);
  slabEnds.Use();
  SetCameraUniforms(slabEnds, frame.Camera, frame.Area);
  SetSliceUniforms(slabEnds, frame.Settings.GridSlices, frame.Camera, frame.Scene);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
}

} // namespace darksheet
