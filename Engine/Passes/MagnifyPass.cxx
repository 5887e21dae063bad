// DarkSheet GL engine: see MagnifyPass.h.
#include "MagnifyPass.h"

namespace darksheet
{

MagnifyPass::MagnifyPass(EngineContext& context)
  : Context(context)
  , Target(context.Registry)
{
}

bool MagnifyPass::Prepare(int width, int height, std::string& error)
{
  if (!this->Target.Ensure(width, height, { GL_RGBA16F }, true, "reduced-resolution", error))
  {
    return false;
  }
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, this->Target.Framebuffer());
  const GLfloat zero[4] = { 0, 0, 0, 0 };
  glClearBufferfv(GL_COLOR, 0, zero);
  return true;
}

void MagnifyPass::Draw(GLuint output, int viewportX, int viewportY, int width, int height,
  int reduction, const glm::vec2& overhang, int reducedWidth, int reducedHeight) const
{
  const ShaderProgram& program = this->Context.Shaders.Get(ProgramKind::Magnify);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, output);
  glViewport(viewportX, viewportY, width, height);
  program.Use();
  glUniform1i(program.Uniform("uReduced"), 0);
  glUniform2i(program.Uniform("uViewportOrigin"), viewportX, viewportY);
  glUniform2f(program.Uniform("uOffset"), overhang.x, overhang.y);
  glUniform1f(program.Uniform("uReduction"), static_cast<float>(reduction));
  glUniform2i(program.Uniform("uReducedSize"), reducedWidth, reducedHeight);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, this->Target.Texture(0));
  glEnable(GL_BLEND);
  glBlendEquation(GL_FUNC_ADD);
  glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  glDrawArrays(GL_TRIANGLES, 0, 3);
}

} // namespace darksheet
