// DarkSheet GL engine, pass 2 of emission-absorption (kbuffer.frag): every tet fragment
// computes its exact ray chord and inserts the two events (t_in, +rho), (t_out, -rho) into
// the pixel's sorted list of the K nearest, inside a per-pixel critical section
// (fragment-shader interlock, or an atomic spin lock); events that do not fit, or are
// evicted, go to the pixel's overflow grid slices; every chord adds rho * chord to the
// pixel's column through additive blending into the raster's column target. Two draws
// split the tets by the depth test against each pixel's rejection bound (slabends.frag):
// those that may start before it go through the list; the rest, which cannot reach the K
// nearest, go straight to the grid without the list's code or lock. The shader holds the
// proof that the kept list is the K nearest events, that every overflowed event lies beyond
// the final K-th depth, and that the split changes neither.
#pragma once

#include "PassFrame.h"

#include <cstddef>

namespace darksheet
{

/// Draws the tile's tets into the k-buffer and grid (the ray buffers bound, the depth
/// buffer holding the bounds and the bound blocks their least and greatest): the list's
/// draw (depth test LESS), then the rejected draw (GEQUAL). With the pre-pass, both draw
/// the batches of records the depth-range pass left (TetRasterizer::SetSpareSetUpBytes)
/// and set the others up again, and drawsplit.comp first gives each record whose
/// fragments all fall in one draw to that draw alone. With `count`, returns the chords the
/// list's draw took (read back between the draws: a stall), else 0.
std::size_t DrawKBufferPass(const PassFrame& frame, const class ShaderLibrary& shaders,
  const class RayBuffers& rays, bool count);

} // namespace darksheet
