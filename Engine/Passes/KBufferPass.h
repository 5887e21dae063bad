// DarkSheet GL engine, pass 2 of emission-absorption (kbuffer.frag): every tet fragment
// computes its exact ray chord and inserts the two events (t_in, +rho), (t_out, -rho) into
// the pixel's sorted list of the K nearest, inside a per-pixel critical section
// (fragment-shader interlock, or an atomic spin lock); events that do not fit, or are
// evicted, go to the pixel's overflow grid slices. The shader holds the proof that the
// kept list is the K nearest events and that every overflowed event lies beyond the final
// K-th depth.
#pragma once

#include "PassFrame.h"

namespace darksheet
{

/// Draws the tile's tets into the k-buffer and grid (the ray buffers bound). With the
/// pre-pass, the depth-range pass's records are drawn again when they hold every tet.
void DrawKBufferPass(const PassFrame& frame);

} // namespace darksheet
