// DarkSheet GL engine: see DepthRangePass.h.
#include "DepthRangePass.h"

#include "GL/ShaderLibrary.h"
#include "RayBuffers.h"

namespace darksheet
{

void DrawDepthRangePass(
  const PassFrame& frame, const ShaderLibrary& shaders, const RayBuffers& rays)
{
  const ShaderProgram& program = frame.Rasterizer.Program(layout::TetPass::DepthRange, frame.Draw);
  program.Use();
  SetTetPassUniforms(program, frame);
  // MIN of (tIn, -tOut): exact, so in any order the nearest entry and the farthest exit.
  rays.BindRangeRaster();
  glEnable(GL_BLEND);
  glBlendEquation(GL_MIN);
  frame.Rasterizer.Draw(layout::TetPass::DepthRange, frame.Draw, frame.Camera, frame.Area, false);
  glDisable(GL_BLEND);
  glBlendEquation(GL_FUNC_ADD);
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
  // Depth-bin masses -> slab ends, event counts -> the rejection bound as the pixel's depth.
  // (The range target is read as a texture once its framebuffer is unbound: rendering
  // before sampling needs no barrier.)
  rays.BindForTetPasses();
  const ShaderProgram& slabEnds = shaders.Get(ProgramKind::SlabEnds);
  slabEnds.Use();
  glUniform1i(slabEnds.Uniform("uRangeTarget"), 0);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, rays.RangeTexture());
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
  glBindTexture(GL_TEXTURE_2D, 0);
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
}

} // namespace darksheet
