// DarkSheet GL engine: the GL-state contract. Render() and RenderToImage() save and
// restore everything they change (GLStateGuard); SetPassState() puts the state the
// engine's own passes assume. Documentation/engine.md lists what is and is not touched.
#pragma once

#include "EngineLayout.h"

#include <epoxy/gl.h>

namespace darksheet
{

/// Everything Render()/RenderToImage() change, restored by the destructor.
class GLStateGuard
{
public:
  GLStateGuard();
  ~GLStateGuard();
  GLStateGuard(const GLStateGuard&) = delete;
  GLStateGuard& operator=(const GLStateGuard&) = delete;

  /// The draw framebuffer bound when the frame began (where Render() draws).
  GLuint DrawFramebuffer() const { return static_cast<GLuint>(this->DrawFBO); }

private:
  GLboolean Blend, DepthTest, CullFace, Scissor, Stencil, Discard, DepthClamp;
  GLboolean ClipDistance[8];
  GLint ClipDistances = 0;
  GLint BlendSrcRGB, BlendDstRGB, BlendSrcAlpha, BlendDstAlpha, BlendEqRGB, BlendEqAlpha;
  GLboolean DepthMask;
  GLint DepthFunc = GL_LESS;
  GLboolean ColorMask[4];
  GLint PolygonMode[2];
  GLint Viewport[4];
  GLint Program, VAO, DrawFBO, ReadFBO;
  GLint GenericSSBO, DrawIndirect;
  GLint Bindings = layout::SavedBindings; // those of 0..SavedBindings-1 the GL has
  GLint SSBO[layout::SavedBindings];
  GLint64 SSBOStart[layout::SavedBindings], SSBOSize[layout::SavedBindings];
  GLint ImageName, ImageLevel, ImageLayered, ImageLayer, ImageAccess, ImageFormat;
  GLint ActiveTexture;
  GLint Texture2D[layout::SavedTextureUnits];
  GLint PackBuffer, PackAlignment;
};

/// The engine's state for its own passes.
void SetPassState();

} // namespace darksheet
