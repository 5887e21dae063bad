// DarkSheet GL engine, column-density mode (column.frag): one additive pass into an R32F
// target. Perspective: every fragment adds rho times its ray chord. Parallel: the exact
// mass of the tet inside the pixel's column divided by the pixel area (conservatively
// rasterised, clipped per fragment), so the image sums to the mass in view.
#pragma once

#include "GL/GLResources.h"
#include "PassFrame.h"

namespace darksheet
{

class ColumnPass
{
public:
  explicit ColumnPass(EngineContext& context);
  /// Draws the tile's column density into the target (sized for the tile's buffers).
  bool Draw(const PassFrame& frame, std::string& error);
  GLuint Framebuffer() const { return this->Target.Framebuffer(); }
  GLuint Texture() const { return this->Target.Texture(0); }
  std::size_t Bytes() const { return this->Target.Bytes(); }
  void Release() { this->Target.Release(); }

private:
  ColorTarget Target;
};

} // namespace darksheet
