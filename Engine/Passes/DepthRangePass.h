// DarkSheet GL engine, pass 1 of emission-absorption (depthrange.comp walking the set-up
// records, or depthrange.frag rasterising the tets, then slabends.frag): per pixel its
// mass in the depth bins, at least a unit in each bin a chord reaches (fixed-point atomic
// sums, so order independent and bit-identical; depthbins.glsl), and its chord events per
// count bin; then, per pixel, the depth range from the bins with mass, the overflow grid's
// slab ends placed at equal shares of that mass (Documentation/engine.md, "Overflow
// grid"), and the k-buffer's rejection bound written into the depth buffer (common.glsl,
// "Event counts").
#pragma once

#include "PassFrame.h"

namespace darksheet
{

class RayBuffers;

/// Adds the tile's chords to the depth bins (walked or drawn: TileDraw::WalkDepthRange),
/// then draws the slab ends. The ray
/// buffers are bound (RayBuffers::BindForTetPasses); so is the raster again at the end.
void DrawDepthRangePass(
  const PassFrame& frame, const ShaderLibrary& shaders, const RayBuffers& rays);

} // namespace darksheet
