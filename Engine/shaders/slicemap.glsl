// The slice map of one pixel (common.glsl, "Overflow grid"): pasted by the engine where a
// shader says `#pragma darksheet include slicemap.glsl`, after its declaration of the grid
// buffer and of `float GridFloat(uint i)`, the grid's word i as a float (the k-buffer
// pass holds the grid as uint words, for its compare-and-swap float adds). The slab ends are in the pixel's record (slabends.frag), so both the
// insertion and the resolve read the same numbers: slice s holds the events with
// end[s-1] <= t < end[s] (the last slice also t = tmax), exactly.
uint gMapEnds = 0u; // index of the pixel's first slab end in `grid`

void UseSliceMap(uint pixel)
{
  gMapEnds = pixel * GridRecord() + SliceFloats();
}

float SliceEnd(int s)
{
  return GridFloat(gMapEnds + uint(s));
}

// The first slice whose end lies beyond t, or the last slice (the ends are non-decreasing).
// A binary search with a trip count that depends on uSlices alone and a select in place of
// a branch: the candidates are [base, base + count), and each step keeps the half that
// holds the answer (llvmpipe runs a divergent branch or loop exit masked, both ways).
int SliceOf(float t)
{
  int base = 0;
  for (int count = uSlices; count > 1;)
  {
    int lower = count / 2;
    base = SliceEnd(base + lower - 1) > t ? base : base + lower;
    count -= lower;
  }
  return base;
}
