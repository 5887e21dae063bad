// DarkSheet GL engine: see KBufferPass.h.
#include "KBufferPass.h"

#include "GL/ShaderLibrary.h"
#include "RayBuffers.h"

namespace darksheet
{

namespace
{

/// The sorter of the records between the two draws (drawsplit.comp), its uniforms set; null
/// when the pass draws once or without the pre-pass's records.
const ShaderProgram* RecordSorter(const PassFrame& frame, const ShaderLibrary& shaders)
{
  if (!frame.Settings.DepthTestRejection || !frame.Settings.SplitRecordsBetweenDraws ||
    !frame.Draw.PrePass)
  {
    return nullptr;
  }
  const ShaderProgram& sorter = shaders.Get(ProgramKind::DrawSplit);
  sorter.Use();
  SetCameraUniforms(sorter, frame.Camera, frame.Area);
  SetSliceUniforms(sorter, frame.Settings.GridSlices, frame.Camera, frame.Scene);
  return &sorter;
}

} // namespace

std::size_t DrawKBufferPass(
  const PassFrame& frame, const ShaderLibrary& shaders, const RayBuffers& rays, bool count)
{
  std::size_t throughList = 0;
  const ShaderProgram* sorter = RecordSorter(frame, shaders);
  // The depth buffer holds the bounds (slabends.frag); the draws only test against it.
  glEnable(GL_DEPTH_TEST);
  glDepthMask(GL_FALSE);
  // Each chord's rho * chord into its pixel's column, summed in primitive order.
  rays.DrawColumn(true);
  glEnable(GL_BLEND);
  glBlendEquation(GL_FUNC_ADD);
  glBlendFunc(GL_ONE, GL_ONE);
  // Each draw leaves out the records the sorter gave to the other alone.
  const struct
  {
    layout::TetPass Pass;
    GLenum DepthFunction;
    layout::DrawClass Skipped;
    RecordSplit Split;
  } draws[2] = { { layout::TetPass::KBuffer, GL_LESS, layout::DrawClass::SecondDrawOnly,
                   { sorter, true } },
    { layout::TetPass::KBufferReject, GL_GEQUAL, layout::DrawClass::FirstDrawOnly,
      { sorter, false } } };
  for (const auto& draw : draws)
  {
    if (draw.Pass == layout::TetPass::KBufferReject && !frame.Settings.DepthTestRejection)
    {
      break; // every bound is +inf: the first draw had them all
    }
    const ShaderProgram& program = frame.Rasterizer.Program(draw.Pass, frame.Draw);
    program.Use();
    SetTetPassUniforms(program, frame);
    glUniform1i(program.Uniform("uSkipClass"),
      static_cast<int>(sorter ? draw.Skipped : layout::DrawClass::BothDraws));
    glDepthFunc(draw.DepthFunction);
    frame.Rasterizer.Draw(draw.Pass, frame.Draw, frame.Camera, frame.Area, true, draw.Split);
    // The second draw needs the first one's lists complete (kbuffer.frag).
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    if (count && draw.Pass == layout::TetPass::KBuffer)
    {
      throughList = rays.CountEvents(frame.Area, frame.Settings.K).Fragments;
    }
  }
  glDisable(GL_BLEND);
  rays.DrawColumn(false);
  glDisable(GL_DEPTH_TEST);
  return throughList;
}

} // namespace darksheet
