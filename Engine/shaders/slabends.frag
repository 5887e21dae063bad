// Slab-ends pass (after the depth-range pass, before the k-buffer pass): per pixel, turns
// the masses of its DS_HIST_BINS depth bins into the cumulative distribution C of the
// slice placement (common.glsl, "Overflow grid") and writes the S slab ends
// C^-1((s + 1) / S) in place of the masses. A full-screen triangle over the tile's raster.
layout(std430, binding = DS_BINDING_RANGE) readonly buffer Range { uint range[]; };
layout(std430, binding = DS_BINDING_GRID) coherent buffer Grid { uint gridBits[]; };

void main()
{
  uint pixel = TilePixel(gl_FragCoord.xy);
  float tmin = uintBitsToFloat(range[2u * pixel]);
  float tmax = uintBitsToFloat(range[2u * pixel + 1u]);
  uint base = pixel * GridRecord() + SliceFloats();
  if (!(tmax > tmin))
  {
    discard; // no events, or all at one depth: the grid is never used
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
  discard;
}
