// Slab-ends pass (after the depth-range pass, before the k-buffer pass): per pixel, takes
// its depth range from its DS_HIST_BINS depth bins (DepthRange) and turns their masses
// into the cumulative distribution C of the slice placement (common.glsl, "Overflow
// grid") and writes the S slab ends
// C^-1((s + 1) / S) in place of the masses; and turns the event counts into the pixel's
// rejection bound, written as its depth (common.glsl, "Event counts"), zeroing them for the
// grid's sums, and into its bound block's least and greatest bound (drawsplit.comp). A
// full-screen triangle over the tile's raster, depth test ALWAYS.
layout(std430, binding = DS_BINDING_GRID) coherent buffer Grid { uint gridBits[]; };
// Per bound block (common.glsl) the least and greatest bound depth, as float bits: depths
// lie in [0, 1], and the bits of non-negative floats order as the floats do.
layout(std430, binding = DS_BINDING_BOUND_BLOCKS) coherent buffer BoundBlocks
{
  uint boundBlocks[];
};

uniform int uK;
uniform int uRejection; // 0: no bounds (GPURenderSettings::DepthTestRejection off)

// The pixel's depth range [tmin, tmax], from its depth bins: the bins its chords reach are
// exactly those with mass (depthbins.glsl), so the range runs from the near edge of the
// first to the far edge of the last (bin 0 from uHistNear, the last bin to uHistFar, the
// mesh's depth range, where the clamped bins end). It holds every chord, as the exact range
// would, and places the slices as well (the CPU model, OverflowGridModel.cxx, follows this
// rule: 45.6 dB against the reference at 64^3 and 40.4 dB at 128^3, 512^2, as with the
// exact nearest entry and farthest exit). False when no chord reaches the pixel.
bool DepthRange(uint base, out float tmin, out float tmax)
{
  int first = DS_HIST_BINS, last = -1;
  for (int j = 0; j < DS_HIST_BINS; ++j)
  {
    bool reached = gridBits[base + uint(j)] != 0u;
    first = reached ? min(first, j) : first;
    last = reached ? j : last;
  }
  precise float width = uHistFar - uHistNear;
  tmin = uHistNear + width * (float(first) / float(DS_HIST_BINS));
  tmax = last == DS_HIST_BINS - 1 ? uHistFar
                                  : uHistNear + width * (float(last + 1) / float(DS_HIST_BINS));
  return last >= 0;
}

// The bound: the far edge of the count bin where the counted events pass K, so more than K
// events, hence the K-th nearest, lie before it (CountBin's rounding at the edge is a few
// float steps of t, far inside BoundDepth's margins); +inf when they pass K only in the
// last bin (which holds the entries clamped from beyond uHistFar). More than K, not K: the
// first draw then counts more than K events in every bounded pixel, the resolve's sign
// that the grid holds some (kbuffer.frag, "Rejected by the depth test").
float RejectionBound(uint record)
{
  uint bins = CountBins();
  uint events = 0u;
  int reached = -1;
  for (uint j = 0u; j < bins; ++j)
  {
    events += gridBits[record + j];
    gridBits[record + j] = 0u;
    if (reached < 0 && events > uint(uK))
    {
      reached = int(j);
    }
  }
  if (uRejection == 0 || reached < 0 || reached + 1 >= int(bins))
  {
    return uintBitsToFloat(0x7F800000u);
  }
  float bound = uHistNear + (uHistFar - uHistNear) * (float(reached + 1) / float(bins));
  return bound > 0.0 ? bound : uintBitsToFloat(0x7F800000u);
}

void main()
{
  uint pixel = TilePixel(gl_FragCoord.xy);
  // The depth buffer (DEPTH_COMPONENT32F) holds this float exactly, as do the blocks.
  float boundDepth = BoundDepth(RejectionBound(pixel * GridRecord()));
  gl_FragDepth = boundDepth;
  uint block = BoundBlockWord(ivec2(gl_FragCoord.xy));
  atomicMin(boundBlocks[block], floatBitsToUint(boundDepth));
  atomicMax(boundBlocks[block + 1u], floatBitsToUint(boundDepth));
  uint base = pixel * GridRecord() + uSliceMapOffset;
  float tmin, tmax;
  if (!DepthRange(base, tmin, tmax) || !(tmax > tmin))
  {
    return; // no events (or a degenerate scene depth range): the grid is never used
  }
  // Each bin's mass spread evenly over its width; the share inside [tmin, tmax].
  float weight[DS_HIST_BINS];
  float share[DS_HIST_BINS];
  float total = 0.0;
  float binWidth = max((uHistFar - uHistNear) / float(DS_HIST_BINS), 1.0e-30);
  for (int j = 0; j < DS_HIST_BINS; ++j)
  {
    float lo, hi;
    BinSegment(j, tmin, tmax, lo, hi);
    share[j] = (hi - lo) / (tmax - tmin);
    weight[j] = float(gridBits[base + uint(j)]) * min((hi - lo) / binWidth, 1.0);
    total += weight[j];
  }
  float adapt = total > 0.0 ? uSliceAdapt : 0.0;
  // knot[j] = C at the end of bin j.
  float knot[DS_HIST_BINS];
  float cumulative = 0.0;
  for (int j = 0; j < DS_HIST_BINS; ++j)
  {
    cumulative += adapt * (total > 0.0 ? weight[j] / total : 0.0) + (1.0 - adapt) * share[j];
    knot[j] = j == DS_HIST_BINS - 1 ? 1.0 : min(cumulative, 1.0);
  }
  // Slab ends, non-decreasing, the last exactly tmax.
  int j = 0;
  float previous = tmin;
  for (int s = 0; s < uSlices; ++s)
  {
    float end = tmax;
    if (s < uSlices - 1)
    {
      float u = float(s + 1) / float(uSlices);
      while (j < DS_HIST_BINS - 1 && knot[j] < u)
      {
        ++j;
      }
      float lo, hi;
      BinSegment(j, tmin, tmax, lo, hi);
      float c0 = j == 0 ? 0.0 : knot[j - 1];
      float f = knot[j] > c0 ? clamp((u - c0) / (knot[j] - c0), 0.0, 1.0) : 1.0;
      end = clamp(lo + (hi - lo) * f, previous, tmax);
    }
    gridBits[base + uint(s)] = floatBitsToUint(end);
    previous = end;
  }
  // The ends' search keys (slicemap.glsl, FindSlice): level l = 1 .. L-1 holds 4^l keys,
  // key j the last end of run j of 4^(L-l) ends, or the last end for runs past it.
  uint level = pixel * GridRecord() + uSliceFenceOffset;
  for (int l = 1; l < uSliceFenceLevels; ++l)
  {
    uint keys = 1u << (2 * l);
    uint run = 1u << (2 * (uSliceFenceLevels - l));
    for (uint j = 0u; j < keys; ++j)
    {
      gridBits[level + j] = gridBits[base + min((j + 1u) * run - 1u, uint(uSlices - 1))];
    }
    level += keys;
  }
}
