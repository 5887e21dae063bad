// Included (ShaderSources.cxx, ExpandIncludes) by depthrange.frag and depthrange.comp: what
// the depth-range pass adds per chord to its pixel's grid record. The chord's events per
// count bin, for the k-buffer's rejection bound (common.glsl, "Event counts"), and its mass
// per depth bin, for the slice placement and the pixel's depth range (common.glsl,
// "Overflow grid"): rho times its length inside each bin it crosses, in fixed point (units
// of uMassUnit) so that integer atomics sum it in any order to the same bits, and at least
// one unit in each of those bins, so that the bins a pixel's chords reach are exactly its
// bins with mass (slabends.frag: its range runs from the first one's near edge to the last
// one's far edge).
layout(std430, binding = DS_BINDING_GRID) coherent buffer Grid { uint gridBits[]; };

uniform float uMassUnit;

// A mass in whole units, rounded, at least 1 (uMassUnit: 2^-16 of the mean density's
// column over the scene's depth range, about 1000 units in a bin of mean density, so the
// floor of 1 adds under 0.1 % there). One chord adds at most 2^24 units, so a bin wraps only
// after 256 chords each as heavy as 256 such columns; a wrapped sum would only misplace
// slices (the slabs' masses come from the grid, not from these bins), and could read as
// empty only if it wrapped to exactly 0.
uint MassUnits(float mass)
{
  return max(uint(clamp(mass / uMassUnit + 0.5, 0.0, 16777216.0)), 1u);
}

void AddChordToBins(uint pixel, float tIn, float tOut, float chord, float rho)
{
  // Both events in the entry's bin when the exit lies there too, else the entry alone.
  int inBin = CountBin(tIn);
  atomicAdd(gridBits[pixel * GridRecord() + uint(inBin)], inBin == CountBin(tOut) ? 2u : 1u);
  uint bins = pixel * GridRecord() + uSliceMapOffset;
  int first = HistogramBin(tIn);
  int last = HistogramBin(tOut);
  // One atomic in the code (llvmpipe runs both sides of a branch): the whole chord's mass
  // when it lies in one bin, else its stretch in each bin it crosses.
  for (int j = first; j <= last; ++j)
  {
    float mass = rho * chord;
    if (first != last)
    {
      float lo, hi;
      BinSegment(j, tIn, tOut, lo, hi);
      mass = rho * (hi - lo);
    }
    atomicAdd(gridBits[bins + uint(j)], MassUnits(mass));
  }
}
