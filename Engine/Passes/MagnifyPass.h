// DarkSheet GL engine, interactive frames (GPURenderSettings::ImageReduction r > 1): the
// frame is rendered at ceil(W/r) x ceil(H/r) into this pass's target, then magnified
// bilinearly over the output viewport (magnify.frag), blended (ONE, ONE_MINUS_SRC_ALPHA).
#pragma once

#include "EngineContext.h"

#include <glm/vec2.hpp>

#include <string>

namespace darksheet
{

class MagnifyPass
{
public:
  explicit MagnifyPass(EngineContext& context);

  /// Sizes the reduced frame's target and clears it; its framebuffer is then where the
  /// reduced frame's tiles resolve.
  bool Prepare(int width, int height, std::string& error);
  GLuint Framebuffer() const { return this->Target.Framebuffer(); }
  std::size_t Bytes() const { return this->Target.Bytes(); }
  void Release() { this->Target.Release(); }

  /// Magnifies the reduced frame (each pixel r x r output pixels, offset by the overhang)
  /// over `output` at the viewport.
  void Draw(GLuint output, int viewportX, int viewportY, int width, int height, int reduction,
    const glm::vec2& overhang, int reducedWidth, int reducedHeight) const;

private:
  EngineContext& Context;
  ColorTarget Target;
};

} // namespace darksheet
