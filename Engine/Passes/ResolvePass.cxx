// DarkSheet GL engine: see ResolvePass.h.
#include "ResolvePass.h"

#include "GL/GLDebug.h"
#include "GL/ShaderLibrary.h"
#include "RayBuffers.h"

#include <glm/gtc/matrix_inverse.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec4.hpp>

#include <algorithm>
#include <string>
#include <vector>

namespace darksheet
{

ResolvePass::ResolvePass(EngineContext& context)
  : Context(context)
  , Tables(context.Registry)
{
}

bool ResolvePass::SetTransferFunction(const TransferFunction& transferFunction, std::string& error)
{
  const std::size_t colors = transferFunction.Colors.size();
  const std::size_t opacities = transferFunction.Opacities.size();
  const std::size_t width = std::max<std::size_t>(std::max(colors, opacities), 1);
  GLint maxSize = 0;
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &maxSize);
  if (width > static_cast<std::size_t>(maxSize))
  {
    this->Tables.Release();
    error = "PhaseSpaceGLEngine: the transfer function has " + std::to_string(width) +
      " entries, more than GL_MAX_TEXTURE_SIZE (" + std::to_string(maxSize) +
      ") of its table texture; sample it more coarsely";
    return false;
  }
  std::vector<glm::vec4> table(2 * width, glm::vec4(0.0f));
  for (std::size_t i = 0; i < colors; ++i)
  {
    table[i] = glm::vec4(transferFunction.Colors[i], 0.0f);
  }
  for (std::size_t i = 0; i < opacities; ++i)
  {
    table[width + i].x = transferFunction.Opacities[i];
  }
  // Called outside a frame (no GLStateGuard): what the upload changes of the host's state
  // is put back, the active unit and its binding among it, so that VTK's cache of that
  // state stays true (else "Error in cache state for GL_ACTIVE_TEXTURE").
  GLint unpack = 0, alignment = 0, active = 0, bound = 0;
  glGetIntegerv(GL_PIXEL_UNPACK_BUFFER_BINDING, &unpack);
  glGetIntegerv(GL_UNPACK_ALIGNMENT, &alignment);
  glGetIntegerv(GL_ACTIVE_TEXTURE, &active);
  glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  glActiveTexture(GL_TEXTURE0 + layout::TextureUnitTransfer);
  glGetIntegerv(GL_TEXTURE_BINDING_2D, &bound);
  if (static_cast<GLuint>(bound) == this->Tables.Name())
  {
    bound = 0; // the old table, which Allocate deletes
  }
  const GLenum code = this->Tables.Allocate(GL_RGBA32F, GL_RGBA, GL_FLOAT,
    static_cast<int>(width), 2, table.data(), sizeof(glm::vec4));
  glBindTexture(GL_TEXTURE_2D, static_cast<GLuint>(bound));
  glActiveTexture(static_cast<GLenum>(active));
  glPixelStorei(GL_UNPACK_ALIGNMENT, alignment);
  glBindBuffer(GL_PIXEL_UNPACK_BUFFER, static_cast<GLuint>(unpack));
  if (code != GL_NO_ERROR)
  {
    this->Tables.Release();
    error = std::string("PhaseSpaceGLEngine: allocating the transfer-function table failed: ") +
      GLErrorName(code);
    return false;
  }
  return true;
}

void ResolvePass::SetTransferUniforms(
  const ShaderProgram& program, const TransferFunction& tf) const
{
  glUniform1f(program.Uniform("uRangeMin"), static_cast<float>(tf.RangeMin));
  glUniform1f(program.Uniform("uRangeMax"), static_cast<float>(tf.RangeMax));
  glUniform1i(program.Uniform("uLog10"), tf.Scale == ScalarScale::Log10 ? 1 : 0);
  glUniform1i(program.Uniform("uNumColors"), static_cast<GLint>(tf.Colors.size()));
  glUniform1i(program.Uniform("uNumOpacities"), static_cast<GLint>(tf.Opacities.size()));
  glUniform1f(program.Uniform("uUnitDistance"), static_cast<float>(tf.ScalarOpacityUnitDistance));
  glUniform1i(program.Uniform("uTransferTable"), layout::TextureUnitTransfer);
  glActiveTexture(GL_TEXTURE0 + layout::TextureUnitTransfer);
  glBindTexture(GL_TEXTURE_2D, this->Tables.Name());
  glActiveTexture(GL_TEXTURE0);
}

/// Opaque depth: window depth d -> NDC (x, y, 2d - 1) -> eye-relative world point through
/// inverse(OpaqueViewProjection), composed with the eye translation in double -> t along
/// the pixel ray (resolve.frag). Binds the opaque depth to unit 0.
void ResolvePass::SetOpaqueUniforms(
  const ShaderProgram& program, const PassFrame& frame, const ResolveTarget& target) const
{
  const GPURenderSettings& settings = frame.Settings;
  const bool opaque =
    settings.OpaqueDepthTexture != 0 && settings.Mode == RenderMode::EmissionAbsorption;
  glUniform1i(program.Uniform("uHasOpaque"), opaque ? 1 : 0);
  glUniform1f(program.Uniform("uOpaqueScale"), target.OpaqueScale);
  glUniform2f(program.Uniform("uOpaqueOffset"), target.OpaqueOffset.x, target.OpaqueOffset.y);
  glUniform2i(program.Uniform("uOpaqueSize"),
    target.OpaqueSize.x > 0 ? target.OpaqueSize.x : settings.Width,
    target.OpaqueSize.y > 0 ? target.OpaqueSize.y : settings.Height);
  glUniform1i(program.Uniform("uOpaqueDepth"), 0);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, opaque ? settings.OpaqueDepthTexture : 0);
  if (opaque)
  {
    const glm::dmat4 inverse = glm::inverse(settings.OpaqueViewProjection);
    glm::dmat4 translate(1.0);
    translate[3] = glm::dvec4(-frame.Camera.Eye, 1.0);
    const glm::mat4 relative(translate * inverse);
    glUniformMatrix4fv(program.Uniform("uOpaqueInverse"), 1, GL_FALSE, &relative[0][0]);
  }
}

void ResolvePass::Draw(const PassFrame& frame, const TransferFunction& transfer,
  const ResolveTarget& target, const RayBuffers& rays, GLuint columnTexture) const
{
  const GPURenderSettings& settings = frame.Settings;
  const bool column = settings.Mode == RenderMode::ColumnDensity;
  const ShaderProgram& program = this->Context.Shaders.Get(
    target.Offscreen ? ProgramKind::ResolveWithColumn : ProgramKind::Resolve);
  program.Use();
  SetCameraUniforms(program, frame.Camera, frame.Area);
  glUniform1i(program.Uniform("uMode"), column ? 1 : 0);
  glUniform1i(program.Uniform("uColumnFromEvents"), settings.ColumnFromEvents ? 1 : 0);
  glUniform1i(program.Uniform("uK"), settings.K);
  SetSliceUniforms(program, settings.GridSlices, frame.Camera, frame.Scene);
  glUniform2i(program.Uniform("uViewportOrigin"), target.ViewportX, target.ViewportY);
  this->SetTransferUniforms(program, transfer);
  const glm::vec3 rightF(frame.Camera.Right), upF(frame.Camera.Up), forwardF(frame.Camera.Forward);
  glUniform3f(program.Uniform("uRightF"), rightF.x, rightF.y, rightF.z);
  glUniform3f(program.Uniform("uUpF"), upF.x, upF.y, upF.z);
  glUniform3f(program.Uniform("uForwardF"), forwardF.x, forwardF.y, forwardF.z);
  glUniform1i(program.Uniform("uColumnTexture"), 1);
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, columnTexture);
  this->SetOpaqueUniforms(program, frame, target);
  if (!column)
  {
    rays.BindForResolve();
  }
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, target.Framebuffer);
  glViewport(target.ViewportX, target.ViewportY, frame.Area.Width, frame.Area.Height);
  glEnable(GL_BLEND);
  glBlendEquation(GL_FUNC_ADD);
  glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  glDrawArrays(GL_TRIANGLES, 0, 3);
}

} // namespace darksheet
