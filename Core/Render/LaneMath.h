// DarkSheet core: the elementary functions of exact compositing, one value at a time or in
// batches: the segment opacity -expm1(x) (x = length times ln(1 - o) / unit distance,
// Compositing.h), log10 of a density (TransferFunction.h) and log1p (ln(1 - o)).
//
// With glibc's libmvec (2.35 and later: Debian 12) the batches go through its two-lane
// SSE2 functions, two to four times the throughput of the scalar ones, which together made
// up a fifth of an exact frame; a single value takes the same two-lane call, so a value
// gets the same bits alone or in a batch, at any position in it (the lanes are computed
// independently). libmvec's results are within a few units in the last place of the
// scalar functions', which is what the exact renderer promises: exact up to double
// rounding. Without libmvec (a configure check) every function is the scalar std:: one.
#pragma once

#include <cstddef>

namespace darksheet
{

/// -expm1(x).
double SegmentOpacity(double x);
/// out[i] = SegmentOpacity(x[i]) for i < count, the same bits as one at a time.
void SegmentOpacities(const double* x, double* out, std::size_t count);

/// log10(x), and a batch of them with the same bits.
double LaneLog10(double x);
void LaneLog10(const double* x, double* out, std::size_t count);

/// log1p(x), and a batch of them with the same bits.
double LaneLog1p(double x);
void LaneLog1p(const double* x, double* out, std::size_t count);

/// Whether the functions run on libmvec (for the benchmark's notes).
bool LaneMathIsVectorized();

} // namespace darksheet
