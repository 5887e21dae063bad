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

// The same words four at a time: llvmpipe issues each storage-buffer access of a SIMD
// group lane by lane, a 16-byte one at about the cost of a 4-byte one (slicemap.glsl), so
// the pass reads and writes the pixel's bins and ends as quads. A record, its depth bins
// and its slab ends start on a multiple of 4 words (EngineLayout.h, GridFloatsPerPixel).
layout(std430, binding = DS_BINDING_GRID) coherent buffer GridQuads { uvec4 gridQuads[]; };

#if (DS_HIST_BINS % 4) != 0
#error "slabends.frag reads the depth bins four at a time"
#endif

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
  for (int q = 0; q < DS_HIST_BINS / 4; ++q)
  {
    bvec4 reached = notEqual(gridQuads[(base >> 2) + uint(q)], uvec4(0u));
    for (int c = 0; c < 4; ++c)
    {
      first = reached[c] ? min(first, 4 * q + c) : first;
      last = reached[c] ? 4 * q + c : last;
    }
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
  // Quads up to the last count: the words past it in that quad (slice words, or the padding
  // before the depth bins, all zero before the k-buffer pass) are written back as read.
  for (uint q = 0u; 4u * q < bins; ++q)
  {
    uvec4 counts = gridQuads[(record >> 2) + q];
    bvec4 isCount = lessThan(uvec4(4u * q) + uvec4(0u, 1u, 2u, 3u), uvec4(bins));
    for (int c = 0; c < 4; ++c)
    {
      events += isCount[c] ? counts[c] : 0u;
      reached = reached < 0 && events > uint(uK) ? int(4u * q) + c : reached;
    }
    gridQuads[(record >> 2) + q] = counts * uvec4(not(isCount)); // (integer mix needs GLSL 4.50)
  }
  if (uRejection == 0 || reached < 0 || reached + 1 >= int(bins))
  {
    return uintBitsToFloat(0x7F800000u);
  }
  float bound = uHistNear + (uHistFar - uHistNear) * (float(reached + 1) / float(bins));
  return bound > 0.0 ? bound : uintBitsToFloat(0x7F800000u);
}

// Bin j's mass spread evenly over its width, the part inside [tmin, tmax] (a weight of the
// mass's distribution), and the share of [tmin, tmax] it spans (of the uniform one).
void BinWeight(int j, uint mass, float tmin, float tmax, out float weight, out float share)
{
  float binWidth = max((uHistFar - uHistNear) / float(DS_HIST_BINS), 1.0e-30);
  float lo, hi;
  BinSegment(j, tmin, tmax, lo, hi);
  share = (hi - lo) / (tmax - tmin);
  weight = float(mass) * min((hi - lo) / binWidth, 1.0);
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
  // Each bin's mass spread evenly over its width, its part inside [tmin, tmax] (BinWeight),
  // summed; then the knots. Each pass reads the bins again (16-byte loads) rather than
  // keeping them in local arrays, which llvmpipe keeps in memory.
  float total = 0.0;
  for (int q = 0; q < DS_HIST_BINS / 4; ++q)
  {
    uvec4 masses = gridQuads[(base >> 2) + uint(q)];
    for (int c = 0; c < 4; ++c)
    {
      float weight, share;
      BinWeight(4 * q + c, masses[c], tmin, tmax, weight, share);
      total += weight;
    }
  }
  float adapt = total > 0.0 ? uSliceAdapt : 0.0;
  // knot[j] = C at the end of bin j.
  float knot[DS_HIST_BINS];
  float cumulative = 0.0;
  for (int q = 0; q < DS_HIST_BINS / 4; ++q)
  {
    uvec4 masses = gridQuads[(base >> 2) + uint(q)];
    for (int c = 0; c < 4; ++c)
    {
      int j = 4 * q + c;
      float weight, share;
      BinWeight(j, masses[c], tmin, tmax, weight, share);
      cumulative += adapt * (total > 0.0 ? weight / total : 0.0) + (1.0 - adapt) * share;
      knot[j] = j == DS_HIST_BINS - 1 ? 1.0 : min(cumulative, 1.0);
    }
  }
  // Slab ends, non-decreasing, the last exactly tmax; stored a quad at a time (after every
  // mass is read: they take the bins' words), the last quad's words past the last end
  // as tmax, which the search reads as such (slicemap.glsl).
  int j = 0;
  float previous = tmin;
  vec4 ends = vec4(tmax);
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
    ends[s & 3] = end;
    if ((s & 3) == 3 || s == uSlices - 1)
    {
      gridQuads[(base >> 2) + uint(s >> 2)] = floatBitsToUint(ends);
      ends = vec4(tmax);
    }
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
