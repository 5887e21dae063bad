// DarkSheet GL engine, pass 1 of emission-absorption (depthrange.frag, then
// slabends.frag): per pixel the nearest entry and farthest exit of any tet (the chord ends
// blended by MIN into the range target, RayBuffers.h) and the pixel's mass in the depth
// bins (fixed-point atomic sums, so order independent and bit-identical) and its chord
// events per count bin; then, per pixel, the overflow grid's slab ends placed at equal
// shares of that mass
// (Documentation/engine.md, "Overflow grid"), and the k-buffer's rejection bound written
// into the depth buffer (common.glsl, "Event counts").
#pragma once

#include "PassFrame.h"

namespace darksheet
{

class RayBuffers;

/// Draws the tile's tets into the depth range and bins, then the slab ends. The ray
/// buffers are bound (RayBuffers::BindForTetPasses); so is the raster again at the end.
void DrawDepthRangePass(
  const PassFrame& frame, const ShaderLibrary& shaders, const RayBuffers& rays);

} // namespace darksheet
