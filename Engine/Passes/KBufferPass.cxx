// DarkSheet GL engine: see KBufferPass.h.
#include "KBufferPass.h"

#include "GL/ShaderLibrary.h"
#include "RayBuffers.h"

namespace darksheet
{

std::size_t DrawKBufferPass(const PassFrame& frame, const RayBuffers& rays, bool count)
{
  std::size_t throughList = 0;
  // The depth buffer holds the bounds (slabends.frag); the draws only test against it.
  glEnable(GL_DEPTH_TEST);
  glDepthMask(GL_FALSE);
  // Each chord's rho * chord into its pixel's column, summed in primitive order.
  rays.DrawColumn(true);
  glEnable(GL_BLEND);
  glBlendEquation(GL_FUNC_ADD);
  glBlendFunc(GL_ONE, GL_ONE);
  const struct
  {
    layout::TetPass Pass;
    GLenum DepthFunction;
  } draws[2] = { { layout::TetPass::KBuffer, GL_LESS },
    { layout::TetPass::KBufferReject, GL_GEQUAL } };
  for (const auto& draw : draws)
  {
    if (draw.Pass == layout::TetPass::KBufferReject && !frame.Settings.DepthTestRejection)
    {
      break; // every bound is +inf: the first draw had them all
    }
    const ShaderProgram& program = frame.Rasterizer.Program(draw.Pass, frame.Draw);
    program.Use();
    SetTetPassUniforms(program, frame);
    glDepthFunc(draw.DepthFunction);
    frame.Rasterizer.Draw(draw.Pass, frame.Draw, frame.Camera, frame.Area, true);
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
