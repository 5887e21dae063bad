// Building one tet from the mesh buffers and setting it up for the ray passes: pasted by
// the engine where a shader says `#pragma darksheet include tetsetup.glsl` (the geometry
// shader tet.geom and the set-up compute shader tetsetup.comp), so both run the same
// operations and agree bit for bit.
//
// Rules copied from the CPU (Core/Mesh/PhaseSpaceMesh.cxx, Core/Render/ReferenceRenderer.cxx):
//  - Lagrangian unwrapping: corner c of the cube with base particle b is shifted by
//    s = round((x_b + offset_c * box / dims - x_c) / box) boxes per axis (round half away
//    from zero, as std::round), the shifted position rounded to float like the CPU's
//    periodic copies; tet mass / max(|V|, minimum volume) with V in double, rounded to
//    float, is the density.
//  - Tets with rho <= 0 (or not finite), flat tets (|det| <= 1e-12 * |e1||e2||e3|) and
//    tets entirely behind the eye / the camera plane are dropped.
uniform dvec3 uEye;
uniform dvec3 uRight;
uniform dvec3 uUp;
uniform dvec3 uForward;

#if DS_LAGRANGIAN
// The positions, split across up to 4 storage buffers of uPartParticles particles each when
// one buffer cannot hold them (PhaseSpaceGLEngine.cxx, UploadPositions).
layout(std430, binding = DS_BINDING_POSITIONS) readonly buffer Positions { float positions[]; };
#if DS_POSITION_PARTS > 1
layout(std430, binding = DS_BINDING_POSITIONS_1) readonly buffer Positions1 { float positions1[]; };
layout(std430, binding = DS_BINDING_POSITIONS_2) readonly buffer Positions2 { float positions2[]; };
layout(std430, binding = DS_BINDING_POSITIONS_3) readonly buffer Positions3 { float positions3[]; };
#endif
uniform uint uPartParticles;
uniform ivec3 uDims;
uniform dvec3 uBox;
uniform double uTetMass;      // full resolution
uniform double uMinimumVolume;
// The cells drawn (uDrawList): 0, the whole grid at full resolution (the tet index runs
// over it, the positions are the grid's in Lagrangian order). 1, level of detail
// (Documentation/engine.md, "Level of detail"): the tile's draw list of uDrawItems nodes,
// one after the other: item d is drawList[2d] = (origin, stride = 2^l), drawList[2d+1] =
// (cells per axis at level l, first tet); its cells start at particle origin + stride *
// (ci, cj, ck) and span `stride` particles per axis, and its tets carry 8^l times the
// full-resolution mass. 2, Lagrangian boxes (Core/Mesh/LagrangianBoxes.h): the tile's list
// of uDrawItems boxes, item d is drawList[2d] = (cell origin, first point), drawList[2d+1]
// = (cells per axis, first tet); the positions are the boxes' points, box after box, a
// box's (a+1)(b+1)(c+1) points in their local order (i (b+1) + j) (c+1) + k, so a cell's
// corners are its box's points and nothing wraps inside a box: the grid's periodicity is
// in which particles a box holds, and the corners are unwrapped by the same rule. 3, level
// of detail of Lagrangian boxes (Core/Mesh/BoxLod.h): item d is a node of a box's octree at
// level l, drawList[2d] = (stride = 2^l, the box's cells b and c along y and z, the node's
// first point), drawList[2d+1] = (coarse cells per axis, first tet); its coarse cell
// (ci, cj, ck) has its base at box point first + stride (ci, cj, ck) in the box's point
// order, the corners stride points apart, the tets 8^l times the full-resolution mass.
uniform int uDrawList;
uniform int uDrawItems;
layout(std430, binding = DS_BINDING_DRAW_LIST) readonly buffer DrawList { uvec4 drawList[]; };

dvec3 Position(uint p)
{
#if DS_POSITION_PARTS > 1
  uint part = p / uPartParticles;
  uint i = 3u * (p - part * uPartParticles);
  if (part == 1u)
  {
    return dvec3(positions1[i], positions1[i + 1u], positions1[i + 2u]);
  }
  if (part == 2u)
  {
    return dvec3(positions2[i], positions2[i + 1u], positions2[i + 2u]);
  }
  if (part == 3u)
  {
    return dvec3(positions3[i], positions3[i + 1u], positions3[i + 2u]);
  }
  return dvec3(positions[i], positions[i + 1u], positions[i + 2u]);
#else
  return dvec3(positions[3u * p], positions[3u * p + 1u], positions[3u * p + 2u]);
#endif
}

double RoundHalfAway(double x)
{
  return x < 0.0lf ? -floor(-x + 0.5lf) : floor(x + 0.5lf);
}
#else
layout(std430, binding = DS_BINDING_POSITIONS) readonly buffer Points { float points[]; };
layout(std430, binding = DS_BINDING_CONNECTIVITY) readonly buffer Connectivity { uint connectivity[]; };
layout(std430, binding = DS_BINDING_DENSITY) readonly buffer Density { float density[]; };
#endif

#if DS_LAGRANGIAN
// TetCorners of Core/Mesh/PhaseSpaceMesh.h: the corners (number dx + 2 dy + 4 dz of the cube)
// of the cell's tets 0..5.
const ivec4 kSplit[6] = ivec4[6](ivec4(0, 1, 3, 7), ivec4(0, 5, 1, 7), ivec4(0, 3, 2, 7),
  ivec4(0, 2, 6, 7), ivec4(0, 4, 5, 7), ivec4(0, 6, 4, 7));

// A cell of the level drawn: base particle (i, j, k) of the grid and spacing `stride` in
// particles; in a box (uDrawList 2), its base point `point0` of the box's points and the
// point index steps along the three axes instead.
struct Cell
{
  uvec3 ijk;
  int stride;
  uint point0;
  uvec3 pointStep;
};

// The item of the draw list holding tet `tet`: the last item whose first tet is <= `tet`
// (items are in increasing first-tet order, each a whole number of cells).
int FindDrawItem(uint tet)
{
  int lo = 0, hi = uDrawItems - 1;
  while (lo < hi)
  {
    int mid = (lo + hi + 1) / 2;
    if (drawList[2 * mid + 1].w <= tet)
    {
      lo = mid;
    }
    else
    {
      hi = mid - 1;
    }
  }
  return lo;
}

// Cell `cell` of the whole grid (uDrawList 0), of the LOD draw list (1), of the box list (2)
// or of the box LOD list (3).
Cell FindCell(uint cell)
{
  Cell result;
  uint nz = uint(uDims.z), ny = uint(uDims.y);
  result.stride = 1;
  result.point0 = 0u;
  result.pointStep = uvec3(0u);
  if (uDrawList == 0)
  {
    result.ijk = uvec3(cell / (ny * nz), (cell / nz) % ny, cell % nz);
    return result;
  }
  uint tet = 6u * cell;
  int item = FindDrawItem(tet);
  uvec4 origin = drawList[2 * item];
  uvec4 cells = drawList[2 * item + 1];
  uint local = (tet - cells.w) / 6u;
  uvec3 inItem = uvec3(local / (cells.y * cells.z), (local / cells.z) % cells.y, local % cells.z);
  if (uDrawList == 3)
  {
    result.stride = int(origin.x);
    result.ijk = inItem * origin.x;
    result.pointStep = uvec3((origin.y + 1u) * (origin.z + 1u), origin.z + 1u, 1u);
    result.point0 = origin.w +
      origin.x * (inItem.x * result.pointStep.x + inItem.y * result.pointStep.y + inItem.z);
    return result;
  }
  if (uDrawList == 2)
  {
    result.ijk = inItem;
    result.pointStep = uvec3((cells.y + 1u) * (cells.z + 1u), cells.z + 1u, 1u);
    result.point0 = origin.w + inItem.x * result.pointStep.x + inItem.y * result.pointStep.y + inItem.z;
    return result;
  }
  result.stride = int(origin.w);
  result.ijk = origin.xyz + inItem * origin.w;
  return result;
}

// The position index of the cell's corner at particle offset d (d = 0 or stride per axis).
uint CornerPoint(Cell cell, ivec3 d)
{
  if (uDrawList >= 2)
  {
    uvec3 u = uvec3(d);
    return cell.point0 + u.x * cell.pointStep.x + u.y * cell.pointStep.y + u.z;
  }
  uint nz = uint(uDims.z), ny = uint(uDims.y), nx = uint(uDims.x);
  uvec3 q = (cell.ijk + uvec3(d)) % uvec3(nx, ny, nz);
  return (q.x * ny + q.y) * nz + q.z;
}

// Corner c of the cell, unwrapped next to the base particle (absolute, float-exact, in
// double): the unwrapping rule with the level's spacing stride * box / dims.
dvec3 CellCorner(Cell cell, dvec3 base, int c)
{
  if (c == 0)
  {
    return base;
  }
  ivec3 d = ivec3(c & 1, (c >> 1) & 1, (c >> 2) & 1) * cell.stride;
  dvec3 x = Position(CornerPoint(cell, d));
  for (int a = 0; a < 3; ++a)
  {
    precise double expected = base[a] + double(d[a]) * uBox[a] / double(uDims[a]);
    precise double shift = RoundHalfAway((expected - x[a]) / uBox[a]);
    if (shift != 0.0lf)
    {
      precise double moved = x[a] + shift * uBox[a];
      x[a] = double(float(moved));
    }
  }
  return x;
}

dvec3 CellBase(Cell cell)
{
  return Position(CornerPoint(cell, ivec3(0)));
}

// The tet's density: SignedTetVolume of Core/Mesh/PhaseSpaceMesh.cxx (same operation order),
// tet mass 8^l times the full resolution's.
float TetDensity(dvec3 corners[4], int stride)
{
  precise dvec3 u = corners[1] - corners[0];
  precise dvec3 w1 = corners[2] - corners[0];
  precise dvec3 w2 = corners[3] - corners[0];
  precise double volume = (u.x * (w1.y * w2.z - w1.z * w2.y) - u.y * (w1.x * w2.z - w1.z * w2.x) +
                            u.z * (w1.x * w2.y - w1.y * w2.x)) / 6.0lf;
  double levelMass = double(stride * stride * stride); // 8^l
  return float(uTetMass * levelMass / max(abs(volume), uMinimumVolume * levelMass));
}
#endif

bool UsableDensity(float rho)
{
  return rho > 0.0 && rho < 3.0e38;
}

// Fetches the tet's corners (absolute, float-exact, in double) and density.
bool FetchTet(uint tet, out dvec3 corners[4], out float rho)
{
#if DS_LAGRANGIAN
  uint index = tet / 6u;
  int s = int(tet - 6u * index);
  Cell cell = FindCell(index);
  dvec3 base = CellBase(cell);
  for (int v = 0; v < 4; ++v)
  {
    corners[v] = CellCorner(cell, base, kSplit[s][v]);
  }
  rho = TetDensity(corners, cell.stride);
#else
  for (int v = 0; v < 4; ++v)
  {
    uint p = connectivity[4u * tet + uint(v)];
    corners[v] = dvec3(points[3u * p], points[3u * p + 1u], points[3u * p + 2u]);
  }
  rho = density[tet];
#endif
  return UsableDensity(rho);
}

// A point in view space, in double (then float relative to the eye: full precision for
// big boxes).
dvec3 ToView(dvec3 world)
{
  dvec3 r = world - uEye;
  return dvec3(dot(r, uRight), dot(r, uUp), dot(r, uForward));
}

// det = 6 x the tet's signed volume in view space, wMin its nearest depth. False for flat
// tets (the CPU's IsFlat in Core/Render/ReferenceRenderer.cxx) and tets entirely behind the eye /
// the camera plane.
bool KeepTet(dvec3 view[4], out double det, out double wMin)
{
  dvec3 e1 = view[1] - view[0], e2 = view[2] - view[0], e3 = view[3] - view[0];
  det = dot(e1, cross(e2, e3));
  wMin = min(min(view[0].z, view[1].z), min(view[2].z, view[3].z));
  double wMax = max(max(view[0].z, view[1].z), max(view[2].z, view[3].z));
  return abs(det) > 1.0e-12lf * length(e1) * length(e2) * length(e3) && wMax > 0.0lf;
}

bool ViewTet(dvec3 world[4], out dvec3 view[4], out double det, out double wMin)
{
  for (int v = 0; v < 4; ++v)
  {
    view[v] = ToView(world[v]);
  }
  return KeepTet(view, det, wMin);
}

#if DS_PASS != DS_PASS_COLUMN_PARALLEL
// Outward planes relative to corner 0 (the CPU's PrepareTet), computed in double and
// rounded to float, and which faces face the camera: the eye (perspective) lies outside the
// face's plane, or the view direction (parallel) runs against its outward normal. In
// float, the cross products of a sliver (a corner 1e-6 of the tet's size off the opposite
// face) can tilt a face the wrong way, so that the planes leave a wedge open along the
// ray and a chord comes out ~1e38 long; from double, each rounded plane lies within float
// rounding of the true one, and the ray test's error stays about float epsilon x kappa
// (GLEngine.SliversKeepColumnsFinite).
void TetPlanes(dvec3 view[4], out vec4 planes[4], out vec3 corner0, out bool front[4],
  out int frontCount)
{
  dvec3 local[4];
  for (int v = 0; v < 4; ++v)
  {
    local[v] = view[v] - view[0];
  }
  corner0 = vec3(view[0]);
  frontCount = 0;
  for (int f = 0; f < 4; ++f)
  {
    dvec3 a = local[(f + 1) % 4], b = local[(f + 2) % 4], c = local[(f + 3) % 4];
    dvec3 n = cross(b - a, c - a);
    double offset = dot(n, a);
    if (dot(n, local[f]) > offset)
    {
      n = -n;
      offset = -offset;
    }
    planes[f] = vec4(vec3(n), float(offset));
    // Facing from the rounded plane, the one the ray test clips against.
    float facing =
      uParallel != 0 ? -planes[f].z : (dot(planes[f].xyz, -corner0) - planes[f].w);
    front[f] = facing > 0.0;
    frontCount += front[f] ? 1 : 0;
  }
}

// Whole-image pixel coordinates of a view-space point (in front of the eye).
dvec2 ImagePixel(dvec3 view)
{
  dvec2 ndc = uParallel != 0 ? view.xy / dvec2(uHalfExtent) : view.xy / (view.z * dvec2(uHalfExtent));
  return (ndc + 1.0lf) * 0.5lf * dvec2(uImageSize);
}

// The pixel centres [first, last] a projection with bounds [lo, hi] may contain (a margin
// of 1e-4 pixel against rounding); false when the rectangle misses the tile.
bool CentresInTile(dvec2 lo, dvec2 hi, out dvec2 first, out dvec2 last)
{
  first = ceil(lo - 0.5lf - 1.0e-4lf);
  last = floor(hi - 0.5lf + 1.0e-4lf);
  dvec2 tileLo = dvec2(uTileOrigin), tileHi = tileLo + dvec2(uTileSize);
  return !(any(lessThan(last, tileLo)) || any(greaterThanEqual(first, tileHi)));
}

// Screen rectangle [first, last] of the pixel centres (whole-image pixels) the tet's
// projection may contain (the CPU's Footprint); `bounded` false for eye-plane straddlers,
// whose rectangle is unknown (they may cover the whole tile); `pixel` the corners' image
// pixels when bounded. False when the rectangle misses the tile (per-tile culling, before
// anything is drawn).
bool PixelRect(dvec3 view[4], double wMin, out bool bounded, out dvec2 pixel[4],
  out dvec2 first, out dvec2 last)
{
  bounded = uParallel != 0 || wMin > 0.0lf;
  first = dvec2(0.0lf);
  last = dvec2(0.0lf);
  if (!bounded)
  {
    return true;
  }
  dvec2 lo = dvec2(1.0e300), hi = dvec2(-1.0e300);
  for (int v = 0; v < 4; ++v)
  {
    pixel[v] = ImagePixel(view[v]);
    lo = min(lo, pixel[v]);
    hi = max(hi, pixel[v]);
  }
  return CentresInTile(lo, hi, first, last);
}

// Rectangle coverage: the whole pixels [rect.xy, rect.zw) of the tile's raster one quad
// covers (exactly one fragment per pixel; the fragment's exact ray test decides). The
// whole tile for unbounded tets; false when no pixel centre is covered.
bool CoverageRect(bool bounded, dvec2 first, dvec2 last, out ivec4 rect)
{
  rect = ivec4(0, 0, uTileSize);
  if (!bounded)
  {
    return true;
  }
  if (any(greaterThan(first, last)))
  {
    return false;
  }
  dvec2 tileLo = dvec2(uTileOrigin), tileHi = tileLo + dvec2(uTileSize);
  rect = ivec4(ivec2(max(first, tileLo) - tileLo), ivec2(min(last, tileHi - 1.0lf) + 1.0lf - tileLo));
  return true;
}

// Coverage polygon of the set-up pre-pass: the convex hull of the tet's projected corners
// grown outward by kCoverMargin pixels (DS_COVER_MARGIN, layout::CoverMargin: eight steps
// of the rasteriser's sub-pixel snapping, 1/32 pixel at the 8 sub-pixel bits of llvmpipe
// and current GPUs). Every pixel centre whose ray meets the tet lies inside the
// projection, so inside the polygon with room to spare for the corners' rounding to float
// and the snapping; the fragment's exact ray test still decides. Coverage only adds fragments
// that the test drops, so the events, their order per pixel and the image are those of
// rectangle coverage, with about half the fragments (a tet's projection is a triangle or
// a quadrilateral, about half its bounding rectangle). The rectangle stays where the hull
// would be ill-conditioned (a corner angle under ~0.1 degree, coincident corners) or far
// outside the tile (kCoverReach), for tets the eye plane cuts, and for slivers: the ray
// test clips against the planes rounded to float, and a sliver's rounded planes bound a
// tet whose corners move by about eps * kappa * its size (kappa = |e1| |e2| |e3| / |det|,
// the corners' condition), out of the hull. Below kCoverSliver = kappa * size in pixels
// that drift stays ~1e-3 pixel, far inside the margin; Lagrangian tets have kappa ~ 5.
const float kCoverMargin = DS_COVER_MARGIN;
const double kCoverReach = 4096.0lf;
const double kCoverSliver = 1.0e4lf;

// kappa * size (pixels) of the tet is at most kCoverSliver (det: KeepTet's).
bool WellConditioned(dvec3 view[4], double det, dvec2 pixel[4])
{
  dvec3 e1 = view[1] - view[0], e2 = view[2] - view[0], e3 = view[3] - view[0];
  dvec2 lo = min(min(pixel[0], pixel[1]), min(pixel[2], pixel[3]));
  dvec2 hi = max(max(pixel[0], pixel[1]), max(pixel[2], pixel[3]));
  double size = max(max(hi.x - lo.x, hi.y - lo.y), 1.0lf);
  return length(e1) * length(e2) * length(e3) * size <= kCoverSliver * abs(det);
}

double Orient(dvec2 a, dvec2 b, dvec2 c)
{
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

// The convex hull of four points, counter-clockwise; returns its number of corners, 3 (the
// point inside the others' triangle left out) or 4. Everything follows from the signs of
// the four orientations A = (012), B = (013), C = (023), D = (123) (Orient is alternating:
// (201) = (012), (021) = -(012)): point 3 lies in triangle 012 when B, D and -C have A's
// sign, and so on; of four corners, 02 and 13 are the diagonals when AC > 0 and BD > 0,
// 01 and 23 when AB < 0 and CD < 0, else 03 and 12.
int ConvexHull4(dvec2 p[4], out dvec2 hull[4])
{
  double A = Orient(p[0], p[1], p[2]), B = Orient(p[0], p[1], p[3]);
  double C = Orient(p[0], p[2], p[3]), D = Orient(p[1], p[2], p[3]);
  // Inside-or-on tests: x, y, z all of w's sign (zero counting as either).
  bvec4 inside = bvec4(min(min(B * A, D * A), -C * A) >= 0.0lf, // 3 in 012
    min(min(A * B, -D * B), C * B) >= 0.0lf,                   // 2 in 013
    min(min(-A * C, D * C), B * C) >= 0.0lf,                   // 1 in 023
    min(min(A * D, C * D), -B * D) >= 0.0lf);                  // 0 in 123
  ivec4 order;
  double orientation;
  int corners = 3;
  if (inside.x)
  {
    order = ivec4(0, 1, 2, 2);
    orientation = A;
  }
  else if (inside.y)
  {
    order = ivec4(0, 1, 3, 3);
    orientation = B;
  }
  else if (inside.z)
  {
    order = ivec4(0, 2, 3, 3);
    orientation = C;
  }
  else if (inside.w)
  {
    order = ivec4(1, 2, 3, 3);
    orientation = D;
  }
  else
  {
    corners = 4;
    bool diagonals02 = A * C > 0.0lf && B * D > 0.0lf;
    bool diagonals01 = A * B < 0.0lf && C * D < 0.0lf;
    order = diagonals02 ? ivec4(0, 1, 2, 3) : diagonals01 ? ivec4(0, 2, 1, 3) : ivec4(0, 1, 3, 2);
    orientation = diagonals02 ? A : diagonals01 ? -A : B;
  }
  if (orientation < 0.0lf) // clockwise: reverse (the last corner of a triangle repeats)
  {
    order = corners == 4 ? order.xwzy : order.xzyy;
  }
  for (int i = 0; i < 4; ++i)
  {
    hull[i] = p[order[i]];
  }
  return corners;
}

// Moves each edge of the counter-clockwise convex polygon (n corners) outward by `margin`:
// corner i goes to corner + margin (a + b) / (1 + a.b), a and b the outward unit normals
// of its two edges. The offsets need no double: only the corners must stay exact, the
// margin is many times the float error. False where that is ill-conditioned (a degenerate
// edge or a corner whose 1 + a.b is under 1e-6, i.e. sharper than ~0.1 degree).
bool GrowPolygon(inout dvec2 corner[4], int n, float margin)
{
  vec2 normal[4];
  for (int i = 0; i < n; ++i)
  {
    vec2 edge = vec2(corner[(i + 1) % n] - corner[i]);
    float length2 = dot(edge, edge);
    if (!(length2 > 1.0e-18))
    {
      return false;
    }
    normal[i] = vec2(edge.y, -edge.x) * inversesqrt(length2);
  }
  dvec2 grown[4];
  for (int i = 0; i < n; ++i)
  {
    vec2 a = normal[(i + n - 1) % n], b = normal[i];
    float c = 1.0 + dot(a, b);
    if (!(c > 1.0e-6))
    {
      return false;
    }
    grown[i] = corner[i] + dvec2(margin / c * (a + b));
  }
  for (int i = 0; i < n; ++i)
  {
    corner[i] = grown[i];
  }
  return true;
}

// The record's coverage polygon, in tile raster pixels: the grown hull of the corners'
// projection (`image`: their image pixels, PixelRect's), or the coverage rectangle `rect`
// (CoverageRect).
void CoveragePolygon(
  dvec3 view[4], double det, bool bounded, dvec2 image[4], ivec4 rect, out vec4 cover[2])
{
  cover[0] = vec4(rect.xy, rect.z, rect.y);
  cover[1] = vec4(rect.zw, rect.x, rect.w);
  if (!bounded)
  {
    return;
  }
  dvec2 tileLo = dvec2(uTileOrigin);
  dvec2 pixel[4];
  for (int v = 0; v < 4; ++v)
  {
    pixel[v] = image[v] - tileLo;
    if (any(lessThan(pixel[v], dvec2(-kCoverReach))) ||
      any(greaterThan(pixel[v], dvec2(uTileSize) + kCoverReach)))
    {
      return;
    }
  }
  if (!WellConditioned(view, det, pixel))
  {
    return;
  }
  dvec2 hull[4];
  int n = ConvexHull4(pixel, hull);
  if (!GrowPolygon(hull, n, kCoverMargin))
  {
    return;
  }
  hull[3] = n == 3 ? hull[2] : hull[3];
  cover[0] = vec4(hull[0], hull[1]);
  cover[1] = vec4(hull[2], hull[3]);
}

// A lower bound of the entry depth t of every chord of a tet whose nearest corner lies at
// view depth wMin (the depth of its coverage polygon, common.glsl, CoverDepth), whose chords
// are those of the pixel centres [first, last] (PixelRect; bounded: in front of the eye):
// t = w sqrt(1 + r^2) on a perspective ray, r = |(x, y)| / w the ray's slope from the
// axis, the same for every point of the ray; so t >= wMin sqrt(1 + r0^2), r0 the least
// slope of the rectangle's rays, taken one pixel wider on every side (a ray the float
// clip accepts just outside the projection). Off the axis this is far tighter than wMin
// alone (6 % at the corner of a 30 degree view, some cells at the web's distance), so fewer
// tets reach the k-buffer pass's first draw. t = w on a parallel ray; t >= 0 always. In
// float, rounded 1e-6 relative downward.
float EntryLowerBound(double wMin, bool bounded, dvec2 first, dvec2 last)
{
  double slopeFactor = 1.0lf;
  if (uParallel == 0 && bounded)
  {
    // The rectangle in tangent units (ImagePixel inverted), and its point nearest the axis.
    dvec2 toTangent = 2.0lf * dvec2(uHalfExtent) / dvec2(uImageSize);
    dvec2 lo = (first + 0.5lf - 1.0lf - 0.5lf * dvec2(uImageSize)) * toTangent;
    dvec2 hi = (last + 0.5lf + 1.0lf - 0.5lf * dvec2(uImageSize)) * toTangent;
    dvec2 nearest = clamp(dvec2(0.0lf), lo, hi);
    slopeFactor = sqrt(1.0lf + dot(nearest, nearest));
  }
  return float(max(wMin, 0.0lf) * slopeFactor * (1.0lf - 1.0e-6lf));
}

// Everything the ray passes' fragment stage needs of one tet (view-space corners, density)
// and its coverage polygon; false when the tet is dropped or covers no pixel centre of the
// tile.
bool SetUpViewTet(dvec3 view[4], float rho, out TetRecord record)
{
  double det, wMin;
  bool front[4];
  int frontCount;
  bool bounded;
  dvec2 pixel[4];
  dvec2 first, last;
  ivec4 rect;
  record.cover[0] = record.cover[1] = vec4(0.0);
  if (!KeepTet(view, det, wMin))
  {
    return false;
  }
  vec3 corner0;
  TetPlanes(view, record.plane, corner0, front, frontCount);
  record.corner0Rho = vec4(corner0, rho);
  if (!PixelRect(view, wMin, bounded, pixel, first, last) ||
    !CoverageRect(bounded, first, last, rect))
  {
    return false;
  }
  // y: the draw class of the k-buffer pass's two draws, both until drawsplit.comp sorts it.
  record.depth =
    vec4(EntryLowerBound(wMin, bounded, first, last), float(DS_DRAW_BOTH), 0.0, 0.0);
  CoveragePolygon(view, det, bounded, pixel, rect, record.cover);
  return true;
}

// The same for tet `tet` of the mesh (or the LOD draw list).
bool SetUpTet(uint tet, out TetRecord record)
{
  dvec3 world[4];
  dvec3 view[4];
  float rho;
  record.cover[0] = record.cover[1] = vec4(0.0);
  if (!FetchTet(tet, world, rho))
  {
    return false;
  }
  for (int v = 0; v < 4; ++v)
  {
    view[v] = ToView(world[v]);
  }
  return SetUpViewTet(view, rho, record);
}

#if DS_LAGRANGIAN
// The same for the six tets of cell `index` (tets 6 index .. 6 index + 5), sharing the
// fetch, unwrapping and view transform of the cube's eight corners; records[n] for the n
// kept, in tet order. A cell whose corners' rectangle holds no pixel centre of the tile
// keeps none (each tet's rectangle lies inside it, so this is the per-tet decision).
uint SetUpCell(uint index, out TetRecord records[6])
{
  Cell cell = FindCell(index);
  dvec3 base = CellBase(cell);
  dvec3 world[8];
  dvec3 view[8];
  bool inFront = true;
  dvec2 lo = dvec2(1.0e300), hi = dvec2(-1.0e300);
  for (int c = 0; c < 8; ++c)
  {
    world[c] = CellCorner(cell, base, c);
    view[c] = ToView(world[c]);
    inFront = inFront && (uParallel != 0 || view[c].z > 0.0lf);
    if (inFront)
    {
      dvec2 pixel = ImagePixel(view[c]);
      lo = min(lo, pixel);
      hi = max(hi, pixel);
    }
  }
  dvec2 first, last;
  if (inFront && (!CentresInTile(lo, hi, first, last) || any(greaterThan(first, last))))
  {
    return 0u;
  }
  uint kept = 0u;
  for (int s = 0; s < 6; ++s)
  {
    dvec3 tetWorld[4];
    dvec3 tetView[4];
    for (int v = 0; v < 4; ++v)
    {
      tetWorld[v] = world[kSplit[s][v]];
      tetView[v] = view[kSplit[s][v]];
    }
    float rho = TetDensity(tetWorld, cell.stride);
    if (UsableDensity(rho) && SetUpViewTet(tetView, rho, records[kept]))
    {
      ++kept;
    }
  }
  return kept;
}
#endif
#endif
