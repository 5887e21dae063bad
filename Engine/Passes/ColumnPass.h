// DarkSheet GL engine, column-density mode: the tile's column density in an R32F target.
// Perspective (column.frag): one additive raster pass, every fragment adds rho times its
// ray chord. Parallel (columnmass.comp, columnfixed.frag): a compute pass adds each tet's
// exact mass in every pixel column of its rectangle into 64-bit fixed-point sums with
// integer atomics (order independent: the same image whatever the order, tiled or not),
// then one full-screen pass writes the sums as floats; the image sums to the mass in view.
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
  std::size_t Bytes() const
  {
    return this->Target.Bytes() + this->Sums.Bytes() + this->Bound.Bytes();
  }
  void Release();

private:
  void DrawRays(const PassFrame& frame);
  bool DepositMasses(const PassFrame& frame, std::string& error);

  EngineContext& Context;
  ColorTarget Target;
  GLBuffer Sums;  ///< parallel: per tile pixel a 64-bit fixed-point sum (columnfixed.glsl)
  GLBuffer Bound; ///< parallel: the largest tet mass and the fixed-point unit's exponent
};

} // namespace darksheet
