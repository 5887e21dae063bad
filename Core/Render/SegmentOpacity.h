// DarkSheet core: the opacity of a composited segment, -expm1(x) with x = length times
// ln(1 - o) / unit distance (Compositing.h), for one segment or a batch of them.
//
// With glibc's libmvec (2.35 and later: Debian 12) the batch goes through its two-lane SSE2
// expm1, four times the throughput of the scalar one, which made up a tenth of an exact
// frame; a single segment takes the same two-lane call, so a value gets the same bits
// whether it is composited alone or in a batch, at any position in it (the lanes are
// computed independently). libmvec's expm1 is within a few units in the last place of
// std::expm1 (at most 2.5e-16 relative over the segments of a frame), which is what the
// exact renderer promises: exact up to double rounding. Without libmvec both use
// std::expm1.
#pragma once

#include <cstddef>

namespace darksheet
{

/// -expm1(x).
double SegmentOpacity(double x);

/// out[i] = SegmentOpacity(x[i]) for i < count, the same bits as one at a time.
void SegmentOpacities(const double* x, double* out, std::size_t count);

/// Whether the batch runs on libmvec (for the benchmark's notes).
bool SegmentOpacityIsVectorized();

} // namespace darksheet
