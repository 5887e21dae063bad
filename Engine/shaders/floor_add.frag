// Floor calibration (Passes/FloorCalibration.h), the floor of an additive ray pass: the
// ray passes' exact chord test (ClipRay) and, for a hit, one integer atomic add of a
// constant. Its counters must sum to the k-buffer pass's fragments (the same chords).
flat in vec4 gPlane[4];
flat in vec3 gCorner0;
flat in float gRho;

layout(std430, binding = DS_BINDING_GRID) coherent buffer FloorSums { uint floorSums[]; };

void main()
{
  vec3 origin, direction;
  PixelRay(ImageFragCoord(gl_FragCoord.xy), origin, direction);
  float tIn, tOut, chord;
  if (ClipRay(gPlane, gCorner0, origin, direction, tIn, tOut, chord))
  {
    atomicAdd(floorSums[2u * TilePixel(gl_FragCoord.xy) + 1u], 1u);
  }
}
