// Floor calibration (Passes/FloorCalibration.h), the rasterizer's own rate: every fragment
// of the tets' coverage rectangles, hit or miss, adds 1 to its pixel's raster counter (one
// integer atomic, no ray). The counters sum to the raster fragments of the ray passes.
flat in vec4 gPlane[4];
flat in vec3 gCorner0;
flat in float gRho;

// Scratch: the overflow grid's words, free once the tile is resolved: per pixel p, 2p the
// raster counter, 2p + 1 the hit counter (floor_add.frag).
layout(std430, binding = DS_BINDING_GRID) coherent buffer FloorSums { uint floorSums[]; };

void main()
{
  atomicAdd(floorSums[2u * TilePixel(gl_FragCoord.xy)], 1u);
}
