// Floor calibration (Passes/FloorCalibration.h), the floor of a K-slot insertion: the
// chord test, then both event depths into the pixel's K sorted slots, lock free: a depth
// that does not beat the last slot is rejected with one read (the slots only decrease);
// otherwise it walks the slots with atomicMin, carrying the displaced depth on (the
// bigger of the slot's old value and the carried one goes to the next slot). No density,
// no overflow grid: the least a k-buffer insertion can cost on this rasterizer.
flat in vec4 gPlane[4];
flat in vec3 gCorner0;
flat in float gRho;

// Scratch: the k-buffer's words (cleared to all ones), K per pixel.
layout(std430, binding = DS_BINDING_EVENTS) coherent buffer FloorSlots { uint floorSlots[]; };

uniform int uK;

void InsertDepth(uint base, uint K, uint key)
{
  if (key >= floorSlots[base + K - 1u])
  {
    return;
  }
  for (uint i = 0u; i < K && key != 0xFFFFFFFFu; ++i)
  {
    key = max(key, atomicMin(floorSlots[base + i], key));
  }
}

void main()
{
  vec3 origin, direction;
  PixelRay(ImageFragCoord(gl_FragCoord.xy), origin, direction);
  float tIn, tOut, chord;
  if (ClipRay(gPlane, gCorner0, origin, direction, tIn, tOut, chord))
  {
    uint K = uint(uK);
    uint base = TilePixel(gl_FragCoord.xy) * K;
    InsertDepth(base, K, floatBitsToUint(tIn));
    InsertDepth(base, K, floatBitsToUint(tOut));
  }
}
