// DarkSheet GL engine: see GLStateGuard.h.
#include "GLStateGuard.h"

#include <algorithm>

namespace darksheet
{

GLStateGuard::GLStateGuard()
{
  this->Blend = glIsEnabled(GL_BLEND);
  this->DepthTest = glIsEnabled(GL_DEPTH_TEST);
  this->CullFace = glIsEnabled(GL_CULL_FACE);
  this->Scissor = glIsEnabled(GL_SCISSOR_TEST);
  this->Stencil = glIsEnabled(GL_STENCIL_TEST);
  this->Discard = glIsEnabled(GL_RASTERIZER_DISCARD);
  this->DepthClamp = glIsEnabled(GL_DEPTH_CLAMP);
  glGetIntegerv(GL_MAX_CLIP_DISTANCES, &this->ClipDistances);
  this->ClipDistances = std::min(this->ClipDistances, 8);
  for (int i = 0; i < this->ClipDistances; ++i)
  {
    this->ClipDistance[i] = glIsEnabled(GL_CLIP_DISTANCE0 + i);
  }
  glGetIntegerv(GL_BLEND_SRC_RGB, &this->BlendSrcRGB);
  glGetIntegerv(GL_BLEND_DST_RGB, &this->BlendDstRGB);
  glGetIntegerv(GL_BLEND_SRC_ALPHA, &this->BlendSrcAlpha);
  glGetIntegerv(GL_BLEND_DST_ALPHA, &this->BlendDstAlpha);
  glGetIntegerv(GL_BLEND_EQUATION_RGB, &this->BlendEqRGB);
  glGetIntegerv(GL_BLEND_EQUATION_ALPHA, &this->BlendEqAlpha);
  glGetBooleanv(GL_DEPTH_WRITEMASK, &this->DepthMask);
  glGetIntegerv(GL_DEPTH_FUNC, &this->DepthFunc);
  glGetBooleanv(GL_COLOR_WRITEMASK, this->ColorMask);
  this->PolygonMode[0] = this->PolygonMode[1] = GL_FILL;
  glGetIntegerv(GL_POLYGON_MODE, this->PolygonMode);
  glGetIntegerv(GL_VIEWPORT, this->Viewport);
  glGetIntegerv(GL_CURRENT_PROGRAM, &this->Program);
  glGetIntegerv(GL_VERTEX_ARRAY_BINDING, &this->VAO);
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &this->DrawFBO);
  glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &this->ReadFBO);
  glGetIntegerv(GL_SHADER_STORAGE_BUFFER_BINDING, &this->GenericSSBO);
  glGetIntegerv(GL_DRAW_INDIRECT_BUFFER_BINDING, &this->DrawIndirect);
  GLint bindings = 0;
  glGetIntegerv(GL_MAX_SHADER_STORAGE_BUFFER_BINDINGS, &bindings);
  this->Bindings = std::min<GLint>(bindings, layout::SavedBindings);
  for (GLint i = 0; i < this->Bindings; ++i)
  {
    glGetIntegeri_v(GL_SHADER_STORAGE_BUFFER_BINDING, i, &this->SSBO[i]);
    glGetInteger64i_v(GL_SHADER_STORAGE_BUFFER_START, i, &this->SSBOStart[i]);
    glGetInteger64i_v(GL_SHADER_STORAGE_BUFFER_SIZE, i, &this->SSBOSize[i]);
  }
  glGetIntegeri_v(GL_IMAGE_BINDING_NAME, 0, &this->ImageName);
  glGetIntegeri_v(GL_IMAGE_BINDING_LEVEL, 0, &this->ImageLevel);
  glGetIntegeri_v(GL_IMAGE_BINDING_LAYERED, 0, &this->ImageLayered);
  glGetIntegeri_v(GL_IMAGE_BINDING_LAYER, 0, &this->ImageLayer);
  glGetIntegeri_v(GL_IMAGE_BINDING_ACCESS, 0, &this->ImageAccess);
  glGetIntegeri_v(GL_IMAGE_BINDING_FORMAT, 0, &this->ImageFormat);
  glGetIntegerv(GL_ACTIVE_TEXTURE, &this->ActiveTexture);
  for (int unit = 0; unit < layout::SavedTextureUnits; ++unit)
  {
    glActiveTexture(GL_TEXTURE0 + unit);
    glGetIntegerv(GL_TEXTURE_BINDING_2D, &this->Texture2D[unit]);
  }
  glActiveTexture(this->ActiveTexture);
  glGetIntegerv(GL_PIXEL_PACK_BUFFER_BINDING, &this->PackBuffer);
  glGetIntegerv(GL_PACK_ALIGNMENT, &this->PackAlignment);
}

namespace
{
void Set(GLenum cap, GLboolean on)
{
  if (on)
  {
    glEnable(cap);
  }
  else
  {
    glDisable(cap);
  }
}
} // namespace

GLStateGuard::~GLStateGuard()
{
  Set(GL_BLEND, this->Blend);
  Set(GL_DEPTH_TEST, this->DepthTest);
  Set(GL_CULL_FACE, this->CullFace);
  Set(GL_SCISSOR_TEST, this->Scissor);
  Set(GL_STENCIL_TEST, this->Stencil);
  Set(GL_RASTERIZER_DISCARD, this->Discard);
  Set(GL_DEPTH_CLAMP, this->DepthClamp);
  for (int i = 0; i < this->ClipDistances; ++i)
  {
    Set(GL_CLIP_DISTANCE0 + i, this->ClipDistance[i]);
  }
  glBlendFuncSeparate(
    this->BlendSrcRGB, this->BlendDstRGB, this->BlendSrcAlpha, this->BlendDstAlpha);
  glBlendEquationSeparate(this->BlendEqRGB, this->BlendEqAlpha);
  glDepthMask(this->DepthMask);
  glDepthFunc(static_cast<GLenum>(this->DepthFunc));
  glColorMask(this->ColorMask[0], this->ColorMask[1], this->ColorMask[2], this->ColorMask[3]);
  glPolygonMode(GL_FRONT_AND_BACK, this->PolygonMode[0]);
  glViewport(this->Viewport[0], this->Viewport[1], this->Viewport[2], this->Viewport[3]);
  glUseProgram(this->Program);
  glBindVertexArray(this->VAO);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, this->DrawFBO);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, this->ReadFBO);
  for (GLint i = 0; i < this->Bindings; ++i)
  {
    if (this->SSBO[i] != 0 && this->SSBOSize[i] > 0)
    {
      glBindBufferRange(
        GL_SHADER_STORAGE_BUFFER, i, this->SSBO[i], this->SSBOStart[i], this->SSBOSize[i]);
    }
    else
    {
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, i, this->SSBO[i]);
    }
  }
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, this->GenericSSBO);
  glBindBuffer(GL_DRAW_INDIRECT_BUFFER, this->DrawIndirect);
  glBindImageTexture(0, this->ImageName, this->ImageLevel, this->ImageLayered ? GL_TRUE : GL_FALSE,
    this->ImageLayer, this->ImageAccess, this->ImageName ? this->ImageFormat : GL_R32UI);
  for (int unit = 0; unit < layout::SavedTextureUnits; ++unit)
  {
    glActiveTexture(GL_TEXTURE0 + unit);
    glBindTexture(GL_TEXTURE_2D, this->Texture2D[unit]);
  }
  glActiveTexture(this->ActiveTexture);
  glBindBuffer(GL_PIXEL_PACK_BUFFER, this->PackBuffer);
  glPixelStorei(GL_PACK_ALIGNMENT, this->PackAlignment);
}

void SetPassState()
{
  glDisable(GL_BLEND);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glDisable(GL_SCISSOR_TEST);
  glDisable(GL_STENCIL_TEST);
  glDisable(GL_RASTERIZER_DISCARD);
  glDisable(GL_DEPTH_CLAMP);
  GLint clipDistances = 0;
  glGetIntegerv(GL_MAX_CLIP_DISTANCES, &clipDistances);
  for (int i = 0; i < std::min(clipDistances, 8); ++i)
  {
    glDisable(GL_CLIP_DISTANCE0 + i);
  }
  glDepthMask(GL_FALSE);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
}

} // namespace darksheet
