// Depth-range pre-pass: per pixel the nearest chord entry and farthest chord exit, output
// as (tIn, -tOut) into the range target, which blending MIN reduces exactly, in any order
// (RayBuffers.h: llvmpipe blends a vector of fragments at once, where a storage-buffer
// atomic runs lane by lane); and the mass per depth
// bin, for the slice placement (common.glsl, "Overflow grid"): each chord's rho times its
// length inside each bin it crosses, in fixed point (units of uMassUnit) so that integer
// atomics sum it in any order to the same bits; and the chord events per count bin, for
// the k-buffer's rejection bound (common.glsl, "Event counts").
flat in vec4 gPlane[4];
flat in vec3 gCorner0;
flat in float gRho;

layout(location = 0) out vec2 outRange;
// The pixel's grid record: its depth-bin masses follow the slices (common.glsl).
layout(std430, binding = DS_BINDING_GRID) coherent buffer Grid { uint gridBits[]; };

uniform float uMassUnit;

// A mass in whole units, rounded (uMassUnit: 2^-16 of the mean density's column over the
// scene's depth range). One chord adds at most 2^24 units, so a bin wraps only after 256
// chords each as heavy as 256 such columns; a wrapped sum would only misplace slices (the
// slabs' masses come from the grid, not from these bins).
uint MassUnits(float mass)
{
  return uint(clamp(mass / uMassUnit + 0.5, 0.0, 16777216.0));
}

void main()
{
  vec3 origin, direction;
  PixelRay(ImageFragCoord(gl_FragCoord.xy), origin, direction);
  float tIn, tOut, chord;
  if (!ClipRay(gPlane, gCorner0, origin, direction, tIn, tOut, chord))
  {
    discard;
  }
  uint pixel = TilePixel(gl_FragCoord.xy);
  outRange = vec2(tIn, -tOut);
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
    float mass = gRho * chord;
    if (first != last)
    {
      float lo, hi;
      BinSegment(j, tIn, tOut, lo, hi);
      mass = gRho * (hi - lo);
    }
    atomicAdd(gridBits[bins + uint(j)], MassUnits(mass));
  }
}
