// Builds one tet per input point and emits what the pass's fragment stage needs.
//
//  Ray passes (depth range, k-buffer, perspective column density): the tet's FRONT faces,
//  i.e. those whose outward normal faces the camera. For a convex body the front faces'
//  projections tile its silhouette, and the rasteriser samples pixel centres with a
//  tie rule for shared edges, so every pixel whose centre ray enters the tet gets exactly
//  one fragment (the fragment stage then computes the exact chord, and drops the pixel if
//  it is empty). A perspective eye inside the tet sees no front face: then a viewport-
//  covering quad is emitted instead and the chord starts at t = 0. Clip z is 0, so nothing
//  is depth-clipped except, for perspective, the part behind the eye (w < 0), where no ray
//  can enter (points at t > 0 on a ray have w > 0).
//  Parallel column density: the tet's screen bounding rectangle grown to whole pixels
//  (conservative: every pixel whose square the projection touches gets one fragment).
//
// Rules copied from the CPU (Core/PhaseSpaceMesh.cxx, Core/ReferenceRenderer.cxx):
//  - Lagrangian unwrapping: corner c of the cube with base particle b is shifted by
//    s = round((x_b + offset_c * box / dims - x_c) / box) boxes per axis (round half away
//    from zero, as std::round), the shifted position rounded to float like the CPU's
//    periodic copies; tet mass / max(|V|, minimum volume) with V in double, rounded to
//    float, is the density.
//  - Tets with rho <= 0 (or not finite), flat tets (|det| <= 1e-12 * |e1||e2||e3|) and
//    tets entirely behind the eye / the camera plane are dropped.
layout(points) in;
layout(triangle_strip, max_vertices = 9) out;

flat in uint vTet[];

uniform dvec3 uEye;
uniform dvec3 uRight;
uniform dvec3 uUp;
uniform dvec3 uForward;
uniform int uRectCoverage; // ray passes: 1 = bounding rectangle, 0 = front faces
uniform vec2 uNdcScale;    // whole-image NDC -> tile NDC: ndc * uNdcScale + uNdcOffset
uniform vec2 uNdcOffset;

#if DS_LAGRANGIAN
layout(std430, binding = DS_BINDING_POSITIONS) readonly buffer Positions { float positions[]; };
uniform ivec3 uDims;
uniform dvec3 uBox;
uniform double uTetMass;      // full resolution
uniform double uMinimumVolume;
// Level of detail (PhaseSpaceGLEngine.cxx, "Level of detail"). uLodBlocks 0: the tet index
// runs over the whole grid at full resolution. 1: over the tile's draw list of uLodDraws
// nodes, one after the other: item d is lodDraws[2d] = (origin, stride = 2^l),
// lodDraws[2d+1] = (cells per axis at level l, first tet); its cells start at particle
// origin + stride * (ci, cj, ck) and span `stride` particles per axis, and its tets carry
// 8^l times the full-resolution mass.
uniform int uLodBlocks;
uniform int uLodDraws;
layout(std430, binding = DS_BINDING_LOD_DRAWS) readonly buffer LodDraws { uvec4 lodDraws[]; };
#else
layout(std430, binding = DS_BINDING_POSITIONS) readonly buffer Points { float points[]; };
layout(std430, binding = DS_BINDING_CONNECTIVITY) readonly buffer Connectivity { uint connectivity[]; };
layout(std430, binding = DS_BINDING_DENSITY) readonly buffer Density { float density[]; };
#endif

#if DS_PASS == DS_PASS_COLUMN_PARALLEL
flat out vec3 gCorner[4];     // x, y in pixels relative to gPixelOrigin; z = w - gDepthRef
flat out ivec2 gPixelOrigin;
flat out float gRho;          // density, or (gMode 1) the tet's whole mass / pixel area
flat out int gMode;           // 0: clip faces, 1: inside one pixel column, 2: straddles w = 0
uniform float uPixelSize;     // world units per pixel
#else
flat out vec4 gPlane[4];      // outward normal, offset relative to gCorner0
flat out vec3 gCorner0;       // view space
flat out float gRho;
#endif

#if DS_LAGRANGIAN
dvec3 Position(uint p)
{
  return dvec3(positions[3u * p], positions[3u * p + 1u], positions[3u * p + 2u]);
}

double RoundHalfAway(double x)
{
  return x < 0.0lf ? -floor(-x + 0.5lf) : floor(x + 0.5lf);
}
#endif

// Fetches the tet's corners (absolute, float-exact, in double) and density.
bool FetchTet(uint tet, out dvec3 corners[4], out float rho)
{
#if DS_LAGRANGIAN
  // TetCorners of Core/PhaseSpaceMesh.h: corner number dx + 2 dy + 4 dz.
  const ivec4 split[6] = ivec4[6](ivec4(0, 1, 3, 7), ivec4(0, 5, 1, 7), ivec4(0, 3, 2, 7),
    ivec4(0, 2, 6, 7), ivec4(0, 4, 5, 7), ivec4(0, 6, 4, 7));
  uint cell = tet / 6u;
  int s = int(tet - 6u * cell);
  uint nz = uint(uDims.z), ny = uint(uDims.y), nx = uint(uDims.x);
  uint i, j, k, first;
  int stride = 1;
  if (uLodBlocks != 0)
  {
    // The last item whose first tet is <= tet (items are in increasing first-tet order).
    int lo = 0, hi = uLodDraws - 1;
    while (lo < hi)
    {
      int mid = (lo + hi + 1) / 2;
      if (lodDraws[2 * mid + 1].w <= tet)
      {
        lo = mid;
      }
      else
      {
        hi = mid - 1;
      }
    }
    uvec4 origin = lodDraws[2 * lo];
    uvec4 cells = lodDraws[2 * lo + 1];
    stride = int(origin.w);
    uint local = tet - cells.w;
    cell = local / 6u;
    s = int(local - 6u * cell);
    i = origin.x + (cell / (cells.y * cells.z)) * origin.w;
    j = origin.y + ((cell / cells.z) % cells.y) * origin.w;
    k = origin.z + (cell % cells.z) * origin.w;
    first = (i * ny + j) * nz + k;
  }
  else
  {
    i = cell / (ny * nz);
    j = (cell / nz) % ny;
    k = cell % nz;
    first = cell;
  }
  dvec3 base = Position(first);
  for (int v = 0; v < 4; ++v)
  {
    int c = split[s][v];
    ivec3 d = ivec3(c & 1, (c >> 1) & 1, (c >> 2) & 1) * stride;
    uint p = (((i + uint(d.x)) % nx) * ny + (j + uint(d.y)) % ny) * nz + (k + uint(d.z)) % nz;
    dvec3 x = Position(p);
    if (c != 0)
    {
      for (int a = 0; a < 3; ++a)
      {
        // The unwrapping rule with the level's spacing stride * box / dims.
        precise double expected = base[a] + double(d[a]) * uBox[a] / double(uDims[a]);
        precise double shift = RoundHalfAway((expected - x[a]) / uBox[a]);
        if (shift != 0.0lf)
        {
          precise double moved = x[a] + shift * uBox[a];
          x[a] = double(float(moved));
        }
      }
    }
    corners[v] = x;
  }
  // SignedTetVolume of Core/PhaseSpaceMesh.cxx, same operation order.
  precise dvec3 u = corners[1] - corners[0];
  precise dvec3 w1 = corners[2] - corners[0];
  precise dvec3 w2 = corners[3] - corners[0];
  precise double volume = (u.x * (w1.y * w2.z - w1.z * w2.y) - u.y * (w1.x * w2.z - w1.z * w2.x) +
                            u.z * (w1.x * w2.y - w1.y * w2.x)) / 6.0lf;
  double levelMass = double(stride * stride * stride); // 8^l
  rho = float(uTetMass * levelMass / max(abs(volume), uMinimumVolume * levelMass));
#else
  for (int v = 0; v < 4; ++v)
  {
    uint p = connectivity[4u * tet + uint(v)];
    corners[v] = dvec3(points[3u * p], points[3u * p + 1u], points[3u * p + 2u]);
  }
  rho = density[tet];
#endif
  return rho > 0.0 && rho < 3.0e38;
}

void main()
{
  dvec3 world[4];
  float rho;
  if (!FetchTet(vTet[0], world, rho))
  {
    return;
  }
  // View space in double, then float relative to the eye (full precision for big boxes).
  dvec3 view[4];
  for (int v = 0; v < 4; ++v)
  {
    dvec3 r = world[v] - uEye;
    view[v] = dvec3(dot(r, uRight), dot(r, uUp), dot(r, uForward));
  }
  // The CPU's flat-tet test (IsFlat in Core/ReferenceRenderer.cxx).
  dvec3 e1 = view[1] - view[0], e2 = view[2] - view[0], e3 = view[3] - view[0];
  double det = dot(e1, cross(e2, e3));
  if (!(abs(det) > 1.0e-12lf * length(e1) * length(e2) * length(e3)))
  {
    return;
  }
  double wMin = min(min(view[0].z, view[1].z), min(view[2].z, view[3].z));
  double wMax = max(max(view[0].z, view[1].z), max(view[2].z, view[3].z));
  if (!(wMax > 0.0lf))
  {
    return;
  }

#if DS_PASS == DS_PASS_COLUMN_PARALLEL
  // Pixel coordinates (pixel (i, j) covers [i, i+1) x [j, j+1)); the CPU's view space.
  dvec2 pixel[4];
  dvec2 lo = dvec2(1.0e300), hi = dvec2(-1.0e300);
  for (int v = 0; v < 4; ++v)
  {
    pixel[v] = (view[v].xy + dvec2(uHalfExtent)) / double(uPixelSize);
    lo = min(lo, pixel[v]);
    hi = max(hi, pixel[v]);
  }
  dvec2 first = floor(lo), last = floor(hi);
  dvec2 tileLo = dvec2(uTileOrigin), tileHi = tileLo + dvec2(uTileSize);
  if (any(lessThan(last, tileLo)) || any(greaterThanEqual(first, tileHi)))
  {
    return; // misses the tile
  }
  // GS outputs are undefined after EmitVertex, so every vertex sets all of them.
  vec3 corner[4];
  double depthRef = wMin >= 0.0lf ? view[0].z : 0.0lf;
  for (int v = 0; v < 4; ++v)
  {
    corner[v] = vec3(vec2(pixel[v] - first), float(view[v].z - depthRef));
  }
  int mode = wMin >= 0.0lf ? 0 : 2;
  float value = rho;
  if (first == last && wMin >= 0.0lf)
  {
    // Inside one pixel column: the whole mass, rho |V| in pixel units (= world / area).
    mode = 1;
    double volumePixels = abs(det) / (6.0lf * double(uPixelSize) * double(uPixelSize));
    value = float(double(rho) * volumePixels);
  }
  // The rectangle [first, last + 1], clamped to the tile (the rasteriser would clip it),
  // in the tile's raster.
  vec2 rectLo = vec2(max(first, tileLo) - tileLo);
  vec2 rectHi = vec2(min(last + 1.0lf, tileHi) - tileLo);
  vec2 ndcLo = rectLo / vec2(uTileSize) * 2.0 - 1.0;
  vec2 ndcHi = rectHi / vec2(uTileSize) * 2.0 - 1.0;
  for (int v = 0; v < 4; ++v)
  {
    gCorner = corner;
    gPixelOrigin = ivec2(first);
    gRho = value;
    gMode = mode;
    gl_Position = vec4((v & 1) != 0 ? ndcHi.x : ndcLo.x, (v >> 1) != 0 ? ndcHi.y : ndcLo.y,
      0.0, 1.0);
    EmitVertex();
  }
  EndPrimitive();
#else
  // Outward planes relative to corner 0 (the CPU's PrepareTet), in float.
  vec3 local[4];
  for (int v = 0; v < 4; ++v)
  {
    local[v] = vec3(view[v] - view[0]);
  }
  vec3 corner0 = vec3(view[0]);
  vec4 planes[4];
  bool front[4];
  int frontCount = 0;
  for (int f = 0; f < 4; ++f)
  {
    vec3 a = local[(f + 1) % 4], b = local[(f + 2) % 4], c = local[(f + 3) % 4];
    vec3 n = cross(b - a, c - a);
    float offset = dot(n, a);
    if (dot(n, local[f]) > offset)
    {
      n = -n;
      offset = -offset;
    }
    planes[f] = vec4(n, offset);
    // Facing: the eye (perspective) lies outside the face's plane, or the view direction
    // (parallel) runs against its outward normal.
    float facing = uParallel != 0 ? -n.z : (dot(n, -corner0) - offset);
    front[f] = facing > 0.0;
    frontCount += front[f] ? 1 : 0;
  }
  // Screen rectangle of the pixel centres (whole-image pixels) the tet's projection may
  // contain (the CPU's Footprint); unknown for eye-plane straddlers, which cover the tile.
  bool bounded = uParallel != 0 || wMin > 0.0lf;
  dvec2 first = dvec2(0.0lf), last = dvec2(0.0lf);
  dvec2 tileLo = dvec2(uTileOrigin), tileHi = tileLo + dvec2(uTileSize);
  if (bounded)
  {
    dvec2 lo = dvec2(1.0e300), hi = dvec2(-1.0e300);
    for (int v = 0; v < 4; ++v)
    {
      dvec2 ndc = uParallel != 0 ? view[v].xy / dvec2(uHalfExtent)
                                 : view[v].xy / (view[v].z * dvec2(uHalfExtent));
      dvec2 pixel = (ndc + 1.0lf) * 0.5lf * dvec2(uImageSize);
      lo = min(lo, pixel);
      hi = max(hi, pixel);
    }
    first = ceil(lo - 0.5lf - 1.0e-4lf);
    last = floor(hi - 0.5lf + 1.0e-4lf);
    // Per-tile culling, before any vertex is emitted: the rectangle misses the tile.
    if (any(lessThan(last, tileLo)) || any(greaterThanEqual(first, tileHi)))
    {
      return;
    }
  }
  if (uRectCoverage != 0)
  {
    // One quad over the rectangle: exactly one fragment per pixel, the fragment's exact ray
    // test decides.
    vec2 ndcLo = vec2(-1.0), ndcHi = vec2(1.0);
    if (bounded)
    {
      if (any(greaterThan(first, last)))
      {
        return;
      }
      first = max(first, tileLo);
      last = min(last, tileHi - 1.0lf);
      ndcLo = vec2((first - tileLo) / dvec2(uTileSize) * 2.0lf - 1.0lf);
      ndcHi = vec2((last + 1.0lf - tileLo) / dvec2(uTileSize) * 2.0lf - 1.0lf);
    }
    for (int v = 0; v < 4; ++v)
    {
      gPlane = planes;
      gCorner0 = corner0;
      gRho = rho;
      gl_Position = vec4((v & 1) != 0 ? ndcHi.x : ndcLo.x, (v >> 1) != 0 ? ndcHi.y : ndcLo.y,
        0.0, 1.0);
      EmitVertex();
    }
    EndPrimitive();
    return;
  }
  if (uParallel == 0 && frontCount == 0)
  {
    // The eye is inside the tet (or it is edge-on): cover the viewport.
    for (int v = 0; v < 4; ++v)
    {
      gPlane = planes;
      gCorner0 = corner0;
      gRho = rho;
      gl_Position = vec4(float(v & 1) * 2.0 - 1.0, float(v >> 1) * 2.0 - 1.0, 0.0, 1.0);
      EmitVertex();
    }
    EndPrimitive();
    return;
  }
  for (int f = 0; f < 4; ++f)
  {
    if (!front[f])
    {
      continue;
    }
    for (int k = 1; k <= 3; ++k)
    {
      vec3 p = vec3(view[(f + k) % 4]);
      gPlane = planes;
      gCorner0 = corner0;
      gRho = rho;
      // Whole-image NDC mapped to the tile's (identity for the whole image).
      gl_Position = uParallel != 0
        ? vec4(p.xy / uHalfExtent * uNdcScale + uNdcOffset, 0.0, 1.0)
        : vec4(p.xy / uHalfExtent * uNdcScale + uNdcOffset * p.z, 0.0, p.z);
      EmitVertex();
    }
    EndPrimitive();
  }
#endif
}
