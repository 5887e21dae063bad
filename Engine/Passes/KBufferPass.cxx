// DarkSheet GL engine: see KBufferPass.h.
#include "KBufferPass.h"

#include "GL/ShaderLibrary.h"

namespace darksheet
{

void DrawKBufferPass(const PassFrame& frame)
{
  const ShaderProgram& program = frame.Rasterizer.Program(layout::TetPass::KBuffer, frame.Draw);
  program.Use();
  SetTetPassUniforms(program, frame);
  frame.Rasterizer.Draw(layout::TetPass::KBuffer, frame.Draw, frame.Camera, frame.Area, true);
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
}

} // namespace darksheet
