// DarkSheet GL engine: declarations shared by every stage. The engine prepends
// "#version", the extensions and these #defines:
//   DS_LAGRANGIAN        1: tets rebuilt from the Lagrangian particle grid, 0: generic mesh
//   DS_PASS              one of the DS_PASS_* values below (what the geometry stage feeds)
//   DS_INTERLOCK         0: spin lock, 1: GL_ARB_fragment_shader_interlock, 2: NV
//   DS_WRITE_COLUMN      resolve: also write the column density to location 1
//   DS_POSITION_PARTS    storage buffers the Lagrangian positions may be split across
// and every number the C++ side shares with the shaders (Engine/EngineLayout.h, written
// once there): the DS_BINDING_* binding points, DS_IMAGE_UNIT_LOCK, the DS_PASS_* values,
// DS_SETUP_GROUP (work-group size of the set-up pre-pass), DS_TETS_PER_CELL, DS_HIST_BINS
// and DS_SLICE_FLOATS (the overflow grid, below).
//
// Coordinates. The CPU subtracts nothing from the mesh; the geometry shader subtracts the
// eye in double and rotates into the camera frame (right, up, forward), so every float the
// fragment stages see is relative to the eye ("view space"): rays of a perspective camera
// start at the origin, with t the world distance; parallel rays start on the plane w = 0.
// For the parallel column-density pass x and y are in pixel units instead (see tet.geom).

// Camera, same meaning as darksheet::CameraFrame.
uniform ivec2 uImageSize;
uniform vec2 uHalfExtent; // perspective: tan(fov/2) * (aspect, 1); parallel: world half size
uniform int uParallel;

// Tiles (PhaseSpaceGLEngine.cxx, "Tiles"): the engine's raster, per-pixel buffers and
// targets cover the uTileSize rectangle of the image at uTileOrigin (whole image: origin 0,
// size uImageSize). Rays stay those of the whole image, so each pixel keeps its ray.
uniform ivec2 uTileOrigin;
uniform ivec2 uTileSize;

// The pixel-centre coordinates in the whole image of the raster's `fragCoord` (exact:
// integers + 0.5 in float).
vec2 ImageFragCoord(vec2 fragCoord)
{
  return fragCoord + vec2(uTileOrigin);
}

// Index of the raster's pixel in the tile's per-pixel buffers.
uint TilePixel(vec2 fragCoord)
{
  return uint(fragCoord.y) * uint(uTileSize.x) + uint(fragCoord.x);
}

// Buffer binding points: DS_BINDING_* (EngineLayout.h). DS_BINDING_DRAW_LIST (LOD nodes or
// Lagrangian boxes) shares the connectivity's (Lagrangian meshes have none); DS_BINDING_RECORDS / _COMMANDS carry the
// set-up pre-pass (tetsetup.comp -> tetquad.vert); DS_BINDING_POSITIONS_1.. the positions
// split across buffers (tetsetup.glsl).

// One tet set up for the ray passes (tetsetup.comp writes, tetquad.vert reads).
struct TetRecord
{
  vec4 plane[4];   // outward normal, offset relative to corner 0
  vec4 corner0Rho; // corner 0 in view space, density
  vec4 cover[2];   // its coverage polygon (tetsetup.glsl, CoveragePolygon): four corners
                   // (x, y) in tile raster pixels, counter-clockwise, the last repeated
                   // for a triangle: cover[0].xy, cover[0].zw, cover[1].xy, cover[1].zw
  vec4 depth;      // x: a lower bound of its chords' entry depths t (CoverDepth); y: its
                   // draw class in the k-buffer pass (DS_DRAW_*, drawsplit.comp); zw unused
};

// Corner v (0..3) of a record's coverage polygon in tile NDC, at the window depth
// `windowDepth` (CoverDepth).
vec4 CoverCorner(vec4 cover[2], int v, float windowDepth)
{
  vec4 pair = cover[v >> 1];
  vec2 pixel = (v & 1) != 0 ? pair.zw : pair.xy;
  return vec4(pixel / vec2(uTileSize) * 2.0 - 1.0, 2.0 * windowDepth - 1.0, 1.0);
}

// Corner v (0..3: x = v & 1, y = v >> 1) of a coverage rectangle (tetsetup.glsl) in tile NDC.
vec4 CoverageCorner(ivec4 rect, int v)
{
  vec2 ndcLo = vec2(rect.xy) / vec2(uTileSize) * 2.0 - 1.0;
  vec2 ndcHi = vec2(rect.zw) / vec2(uTileSize) * 2.0 - 1.0;
  return vec4((v & 1) != 0 ? ndcHi.x : ndcLo.x, (v >> 1) != 0 ? ndcHi.y : ndcLo.y, 0.0, 1.0);
}

// The ray through the pixel centre `fragCoord` (coordinates in the whole W x H image, so
// ImageFragCoord(gl_FragCoord.xy) = (px + 0.5, py + 0.5)), in view space.
void PixelRay(vec2 fragCoord, out vec3 origin, out vec3 direction)
{
  vec2 ab = (2.0 * fragCoord / vec2(uImageSize) - 1.0) * uHalfExtent;
  if (uParallel != 0)
  {
    origin = vec3(ab, 0.0);
    direction = vec3(0.0, 0.0, 1.0);
  }
  else
  {
    origin = vec3(0.0);
    direction = normalize(vec3(ab, 1.0));
  }
}

// The rank's brick of a distributed render (Core/Render/RayBrick.h, FrameUniforms.cxx):
// uBrickPlanes half-spaces n.p <= w in view space (0: no brick). A face two bricks share
// is the same plane with n and w negated, so both compute the same crossing t bit for bit
// (IEEE negation is exact, and `precise` keeps the compiler from contracting differently).
uniform int uBrickPlanes;
uniform vec4 uBrickPlane[6];

// Cuts the chord [tIn, tOut] to the brick; false when nothing of it is inside. A chord the
// brick does not cut keeps its accurate length; a cut one gets tOut - tIn.
bool ClipToBrick(vec3 origin, vec3 direction, inout float tIn, inout float tOut, inout float chord)
{
  precise float enter = tIn;
  precise float leave = tOut;
  for (int f = 0; f < uBrickPlanes; ++f)
  {
    precise float slope = dot(uBrickPlane[f].xyz, direction);
    precise float room = uBrickPlane[f].w - dot(uBrickPlane[f].xyz, origin);
    if (slope == 0.0)
    {
      if (room < 0.0)
      {
        return false;
      }
      continue;
    }
    precise float s = room / slope;
    if (slope > 0.0)
    {
      leave = min(leave, s);
    }
    else
    {
      enter = max(enter, s);
    }
  }
  if (enter == tIn && leave == tOut)
  {
    return true;
  }
  if (!(enter < leave))
  {
    return false;
  }
  tIn = enter;
  tOut = leave;
  chord = leave - enter;
  return true;
}

// Cyrus-Beck clip of the ray against the tet's four outward planes n.x <= offset (n.w),
// relative to the tet's corner 0 (`corner0`), and to t >= 0. Same rule as the CPU's
// ClipRay, without its tie-break for rays lying exactly in a face plane (such a ray is
// treated as outside).
// Precision: the ray is re-based at tRef, its point nearest corner 0, so each plane
// crossing is solved from a local origin of the tet's size, not of the eye distance t.
// Rounding the re-based origin only moves the whole ray rigidly (by ~eps t), which leaves
// the chord's length accurate to ~eps * tet size; only tIn/tOut themselves carry the
// absolute error eps t (harmless for ordering). Thin dense tets (caustics) depend on this:
// rho * chord would otherwise be off by eps t / thickness.
// `precise` keeps every program computing bit-identical values, so the depth-range pass
// and the k-buffer pass agree on each event.
bool ClipRay(vec4 planes[4], vec3 corner0, vec3 origin, vec3 direction, out float tIn,
  out float tOut, out float chord)
{
  precise float tRef = dot(corner0 - origin, direction);
  precise vec3 local = (origin - corner0) + tRef * direction;
  precise float enter = -tRef; // t >= 0
  precise float leave = 3.0e38;
  // A flag and selects, not an early return inside the loop: llvmpipe runs the loop's
  // divergent exits masked for every fragment (engine.md, "Shader control flow").
  bool outsideParallelFace = false;
  for (int f = 0; f < 4; ++f)
  {
    precise float slope = dot(planes[f].xyz, direction);
    precise float room = planes[f].w - dot(planes[f].xyz, local);
    precise float s = room / slope; // unused where slope == 0
    leave = slope > 0.0 ? min(leave, s) : leave;
    enter = slope < 0.0 ? max(enter, s) : enter;
    outsideParallelFace = outsideParallelFace || (slope == 0.0 && room <= 0.0);
  }
  precise float a = max(tRef + enter, 0.0);
  precise float b = tRef + leave;
  tIn = outsideParallelFace ? 0.0 : a;
  tOut = outsideParallelFace ? 0.0 : b;
  chord = outsideParallelFace ? 0.0 : leave - enter;
  return !outsideParallelFace && enter < leave && a < b &&
    ClipToBrick(origin, direction, tIn, tOut, chord);
}

// Overflow grid: S slices per pixel over its depth range [tmin, tmax], placed where the
// pixel's mass is. The depth-range pass sums the pixel's mass (rho times chord length, in
// fixed point, at least a unit in each bin a chord reaches: depthbins.glsl) in DS_HIST_BINS
// equal bins over the scene's depth range [uHistNear, uHistFar] (the mesh bounds seen from
// the camera); the slab-ends pass (slabends.frag) takes [tmin, tmax] from the first to the
// last bin with mass (bin edges: every chord lies inside) and turns the masses into the
// cumulative distribution C(t) on [tmin, tmax]: a mix,
// uSliceAdapt : 1 - uSliceAdapt, of the mass's distribution (each bin's mass spread evenly
// over its width) and the uniform one, piecewise linear between the bin edges, C(tmin) = 0,
// C(tmax) = 1. Slice s covers C^-1([s/S, (s+1)/S]): equal shares of the mass, so dense
// stretches of the ray (halos, caustics) get thin slabs. uSliceAdapt 0 gives S slices of
// equal width. (Placing by the events' count instead, as before, gave 0.1 to 1.5 dB less
// against the reference: mass follows the density, which the transfer function shows,
// while the count follows it only as the tets' size does.)
// The slab ends C^-1((s+1)/S) are computed once per pixel (slabends.frag) and stored after its
// slices (GridRecord); insertion (kbuffer.frag) and the resolve read the same ends
// (slicemap.glsl), so they agree on every event's slice exactly.
uniform int uSlices;
uniform float uHistNear;
uniform float uHistFar;
uniform float uSliceAdapt;
// The pixel's record in the grid buffer (EngineLayout.h, GridFloatsPerPixel, which sets
// these): DS_SLICE_FLOATS per slice (S0, M, N, S2, M2: kbuffer.frag); at uSliceMapOffset the
// DS_HIST_BINS depth-bin masses, which the slab-ends pass (slabends.frag) replaces by the S
// slab ends; at uSliceFenceOffset the ends' search keys (slicemap.glsl); uGridRecord floats
// in all, a multiple of 4 as both offsets are.
uniform uint uSliceMapOffset;
uniform uint uSliceFenceOffset;
uniform int uSliceFenceLevels;
uniform uint uGridRecord;

// Floats of the slices in a pixel's record.
uint SliceFloats()
{
  return uint(DS_SLICE_FLOATS * uSlices);
}

uint GridRecord()
{
  return uGridRecord;
}

// Event counts for the rejection bound. The depth-range pass also counts each pixel's
// chord events in CountBins() equal bins over [uHistNear, uHistFar] (DS_COUNT_BINS, or
// fewer with few slices), in the first words of its slices (zero until the k-buffer pass
// fills them): a chord adds 2 to its entry's bin when its exit lies in the same bin (the
// thin tets' common case), else 1, so a bin's count never exceeds the events before its
// far edge, at one atomic a chord. The slab-ends pass turns them into a bound B with more
// than K events before it, so the pixel's K-th nearest event lies before B, and zeroes
// them. B is written as the pixel's depth (BoundDepth); each tet's
// coverage polygon is drawn at the depth of a lower bound of its entries (CoverDepth), so
// the depth test sends a tet whose every entry lies beyond B to the k-buffer pass's second
// draw, which has no list and no lock (kbuffer.frag, "Rejected by the depth test").
// Window depth is t / (2 uHistFar), with margins: BoundDepth is 1e-5 relative and 1e-6
// absolute above B's (so no rounding of the polygon's depth through the viewport can put a
// tet that may start before B at or beyond it), and 1 for an unbounded pixel; CoverDepth
// stays below 1, so a pixel without a bound rejects nothing.
uint CountBins()
{
  return min(uint(DS_COUNT_BINS), SliceFloats());
}

int CountBin(float t)
{
  precise float u = (t - uHistNear) / max(uHistFar - uHistNear, 1.0e-30) * float(CountBins());
  return clamp(int(floor(u)), 0, int(CountBins()) - 1);
}

float CoverDepth(float tMin)
{
  return clamp(0.5 * tMin / max(uHistFar, 1.0e-30), 0.0, 1.0 - 1.0 / 16777216.0);
}

float BoundDepth(float bound)
{
  float depth = 0.5 * bound * (1.0 + 1.0e-5) / max(uHistFar, 1.0e-30) + 1.0e-6;
  return isinf(bound) ? 1.0 : min(depth, 1.0);
}

// Bound blocks: the tile's pixels in blocks of DS_BOUND_BLOCK x DS_BOUND_BLOCK, row by row,
// each with the least and greatest of its pixels' bound depths (slabends.frag), by which
// drawsplit.comp gives a set-up record to one of the k-buffer pass's two draws.
uint BoundBlocksPerRow()
{
  return (uint(uTileSize.x) + uint(DS_BOUND_BLOCK) - 1u) / uint(DS_BOUND_BLOCK);
}

// The first of the two words (least, greatest) of the block of the tile raster's pixel
// `pixel`; the buffer's first DS_BOUND_COUNTERS words count the sorted records.
uint BoundBlockWord(ivec2 pixel)
{
  uint block =
    uint(pixel.y / DS_BOUND_BLOCK) * BoundBlocksPerRow() + uint(pixel.x / DS_BOUND_BLOCK);
  return uint(DS_BOUND_COUNTERS) + 2u * block;
}

int HistogramBin(float t)
{
  precise float u = (t - uHistNear) / max(uHistFar - uHistNear, 1.0e-30) * float(DS_HIST_BINS);
  return clamp(int(floor(u)), 0, DS_HIST_BINS - 1);
}

// Bin j's stretch of [tmin, tmax] (the first and last bins reach out to tmin and tmax).
void BinSegment(int j, float tmin, float tmax, out float lo, out float hi)
{
  precise float width = uHistFar - uHistNear;
  precise float edge0 = uHistNear + width * (float(j) / float(DS_HIST_BINS));
  precise float edge1 = uHistNear + width * (float(j + 1) / float(DS_HIST_BINS));
  lo = j == 0 ? tmin : clamp(edge0, tmin, tmax);
  hi = j == DS_HIST_BINS - 1 ? tmax : clamp(edge1, tmin, tmax);
}
