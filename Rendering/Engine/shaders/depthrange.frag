// Depth-range pre-pass: per pixel the nearest chord entry and farthest chord exit, as
// float bits in a uint (t >= 0, and non-negative IEEE floats order like their bit patterns),
// so atomicMin/atomicMax make it order independent and race free; and the number of events
// per depth bin (atomic counts, also order independent), for the slice placement.
flat in vec4 gPlane[4];
flat in vec3 gCorner0;
flat in float gRho;

layout(std430, binding = DS_BINDING_RANGE) coherent buffer Range { uint range[]; };
// The pixel's grid record: its depth-bin counts follow the slices (common.glsl).
layout(std430, binding = DS_BINDING_GRID) coherent buffer Grid { uint gridBits[]; };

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
  atomicMin(range[2u * pixel], floatBitsToUint(tIn));
  atomicMax(range[2u * pixel + 1u], floatBitsToUint(tOut));
  uint bins = pixel * GridRecord() + SliceFloats();
  atomicAdd(gridBits[bins + uint(HistogramBin(tIn))], 1u);
  atomicAdd(gridBits[bins + uint(HistogramBin(tOut))], 1u);
}
