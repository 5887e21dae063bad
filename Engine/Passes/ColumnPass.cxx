// DarkSheet GL engine: see ColumnPass.h.
#include "ColumnPass.h"

#include "GL/ShaderLibrary.h"
#include "TetGeometry.h"

#include <algorithm>

namespace darksheet
{

ColumnPass::ColumnPass(EngineContext& context)
  : Context(context)
  , Target(context.Registry)
  , Sums(context.Registry)
  , Bound(context.Registry)
{
}

void ColumnPass::Release()
{
  this->Target.Release();
  this->Sums.Release();
  this->Bound.Release();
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
  if (!frame.Camera.Parallel)
  {
    this->DrawRays(frame);
    return true;
  }
  return this->DepositMasses(frame, error);
}

/// Perspective: rho times the chord of the ray through each pixel centre, blended.
void ColumnPass::DrawRays(const PassFrame& frame)
{
  const ShaderProgram& program = frame.Rasterizer.Program(layout::TetPass::ColumnRay, frame.Draw);
  program.Use();
  SetCameraUniforms(program, frame.Camera, frame.Area);
  frame.Geometry.SetUniforms(program);
  glUniform1i(program.Uniform("uRectCoverage"), frame.Settings.RectangleCoverage ? 1 : 0);
  glEnable(GL_BLEND);
  glBlendEquation(GL_FUNC_ADD);
  glBlendFunc(GL_ONE, GL_ONE);
  frame.Rasterizer.Draw(layout::TetPass::ColumnRay, frame.Draw, frame.Camera, frame.Area, false);
  glDisable(GL_BLEND);
}

namespace
{

/// Runs `stage` of columnmass.comp over tets [0, count), in dispatches of at most
/// layout::ColumnDispatchTets (the work-group count stays under every GL's limit).
void DispatchTets(const ShaderProgram& program, int stage, std::size_t count)
{
  glUniform1i(program.Uniform("uColumnStage"), stage);
  for (std::size_t first = 0; first < count; first += layout::ColumnDispatchTets)
  {
    const std::size_t tets = std::min(layout::ColumnDispatchTets, count - first);
    glUniform1ui(program.Uniform("uFirstTet"), static_cast<GLuint>(first));
    glUniform1ui(program.Uniform("uTetCount"), static_cast<GLuint>(tets));
    glDispatchCompute(
      static_cast<GLuint>((tets + layout::ColumnGroup - 1) / layout::ColumnGroup), 1, 1);
  }
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
}

} // namespace

/// Parallel: the exact mass of every tet in every pixel column (columnmass.comp explains
/// the method), summed in fixed point, then written into the target as floats.
bool ColumnPass::DepositMasses(const PassFrame& frame, std::string& error)
{
  const std::size_t pixels =
    static_cast<std::size_t>(frame.Area.BufferWidth) * frame.Area.BufferHeight;
  const std::size_t bytes = pixels * layout::ColumnSumBytesPerPixel;
  if (this->Sums.Bytes() != std::max<std::size_t>(bytes, 16) &&
    !this->Sums.Allocate(bytes, nullptr, GL_DYNAMIC_COPY, "column-density sums", error))
  {
    return false;
  }
  if (this->Bound.Bytes() == 0 &&
    !this->Bound.Allocate(
      layout::ColumnBoundBytes, nullptr, GL_DYNAMIC_COPY, "column-density mass bound", error))
  {
    return false;
  }
  const GLuint zero = 0;
  GLint previous = 0;
  glGetIntegerv(GL_SHADER_STORAGE_BUFFER_BINDING, &previous);
  for (const GLBuffer* buffer : { &this->Sums, &this->Bound })
  {
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffer->Name());
    glClearBufferData(GL_SHADER_STORAGE_BUFFER, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
  }
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, static_cast<GLuint>(previous));
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, layout::BindingColumnSums, this->Sums.Name());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, layout::BindingColumnBound, this->Bound.Name());

  const MeshKind mesh = frame.Geometry.Lagrangian() ? MeshKind::Lagrangian : MeshKind::Generic;
  const ShaderProgram& masses = this->Context.Shaders.Get(ProgramKind::ColumnMass, mesh);
  masses.Use();
  SetCameraUniforms(masses, frame.Camera, frame.Area);
  frame.Geometry.SetUniforms(masses);
  // The pixel grid in double: float's would move the cut lines by ~1e-5 pixel.
  glUniform1d(
    masses.Uniform("uColumnPixelSize"), 2.0 * frame.Camera.HalfHeight / frame.Camera.Height);
  glUniform2d(masses.Uniform("uColumnHalfExtent"), frame.Camera.HalfWidth, frame.Camera.HalfHeight);
  glUniform1ui(masses.Uniform("uMeshTets"), static_cast<GLuint>(frame.Geometry.NumberOfTets()));
  // The fixed-point unit: from the whole mesh (so every tile, and every LOD level, uses the
  // same one); generic meshes first find their largest tet mass.
  if (!frame.Geometry.Lagrangian())
  {
    frame.Rasterizer.BindTetList(masses, TileDraw());
    DispatchTets(masses, 0, frame.Geometry.NumberOfTets());
  }
  DispatchTets(masses, 1, 1);
  frame.Rasterizer.BindTetList(masses, frame.Draw);
  DispatchTets(masses, 2, frame.Draw.Tets);

  const ShaderProgram& fixed = this->Context.Shaders.Get(ProgramKind::ColumnFixed);
  fixed.Use();
  SetCameraUniforms(fixed, frame.Camera, frame.Area);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  return true;
}

} // namespace darksheet
