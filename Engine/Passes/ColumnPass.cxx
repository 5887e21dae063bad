// DarkSheet GL engine: see ColumnPass.h.
#include "ColumnPass.h"

#include "GL/ShaderLibrary.h"
#include "TetGeometry.h"

namespace darksheet
{

ColumnPass::ColumnPass(EngineContext& context)
  : Target(context.Registry)
{
}

bool ColumnPass::Draw(const PassFrame& frame, std::string& error)
{
  if (!this->Target.Ensure(frame.Area.BufferWidth, frame.Area.BufferHeight, { GL_R32F }, false,
        "column-density", error))
  {
    return false;
  }
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, this->Target.Framebuffer());
  glViewport(0, 0, frame.Area.Width, frame.Area.Height);
  const GLfloat zero[4] = { 0, 0, 0, 0 };
  glClearBufferfv(GL_COLOR, 0, zero);
  if (frame.Geometry.NumberOfTets() == 0)
  {
    return true;
  }
  const layout::TetPass pass =
    frame.Camera.Parallel ? layout::TetPass::ColumnParallel : layout::TetPass::ColumnRay;
  const ShaderProgram& program = frame.Rasterizer.Program(pass, frame.Draw);
  program.Use();
  SetCameraUniforms(program, frame.Camera, frame.Area);
  frame.Geometry.SetUniforms(program);
  glUniform1i(program.Uniform("uRectCoverage"), frame.Settings.RectangleCoverage ? 1 : 0);
  glEnable(GL_BLEND);
  glBlendEquation(GL_FUNC_ADD);
  glBlendFunc(GL_ONE, GL_ONE);
  frame.Rasterizer.Draw(pass, frame.Draw, frame.Camera, frame.Area, false);
  glDisable(GL_BLEND);
  return true;
}

} // namespace darksheet
