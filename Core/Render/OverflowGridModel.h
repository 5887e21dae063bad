// DarkSheet core: a CPU model, in double, of what the GPU engine does with a pixel's events
// beyond its k-buffer (PhaseSpaceGLEngine.cxx, common.glsl "Overflow grid", kbuffer.frag,
// slabends.frag, resolve.frag):
//  - the K nearest events are composited exactly;
//  - the pixel's S slices span [tmin, tmax], from the near edge of the depth bin of its
//    nearest event to the far edge of its farthest's (64 bins over the scene's depth
//    range, the first from its near end, the last to its far end), their ends at equal shares of a
//    90 : 10 mix of the mass distribution (rho times chord length in 64 depth bins over
//    the scene's depth range) and the uniform one;
//  - each slice sums, over its events (t, delta) beyond the K-th, delta, delta (b - t),
//    the sign of delta, delta |delta| and delta |delta| (b - t), b its far end;
//  - the resolve composites each slab from the K-th event on as a two-density slab: the
//    background min(rho_in, rho_out, mean) plus a dense part in the middle, from the
//    two-point distribution with the slab's mean density and its mean of sum rho_i^2
//    scaled by the stream factor rho^2 / sum rho_i^2 (the smaller of the slab's two ends',
//    within [1, open tets]).
// The same rules on the exact events let tests check the GPU against them (the GPU differs
// only by float rounding), and let a change to the rules be measured against the exact
// reference in seconds, without a GL (ReferenceRenderSettings::PixelEvents gives the events;
// `darksheet-egl-render --model --frames 0` prints the PSNR).
#pragma once

#include "Core/Render/Compositing.h"
#include "Core/Render/TransferFunction.h"

#include <glm/vec4.hpp>

#include <vector>

namespace darksheet
{

struct OverflowGridSettings
{
  int K = 16;      ///< events kept exactly (GPURenderSettings::K)
  int Slices = 64; ///< GPURenderSettings::GridSlices
  /// The scene's depth range the placement's bins span (BoxDepthRange of the mesh bounds).
  double HistogramNear = 0.0;
  double HistogramFar = 1.0;
};

struct OverflowGridPixel
{
  glm::dvec4 RGBA{ 0.0 }; ///< premultiplied
  double Column = 0.0;    ///< integral of rho through the intervals and slabs (the mass)
};

/// The GPU's approximation of one pixel from its events sorted by t (as CompositeEvents
/// sorts them: ties with the smaller delta first). Throws darksheet::Error for K < 1 or
/// Slices < 1.
OverflowGridPixel CompositeWithOverflowGrid(const std::vector<DensityEvent>& sortedEvents,
  const TransferFunction& transferFunction, const OverflowGridSettings& settings);

} // namespace darksheet
