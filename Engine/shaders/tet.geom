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
// Building and setting up the tet: tetsetup.glsl (shared with the set-up compute shader
// tetsetup.comp, which serves the same ray passes through tetquad.vert).
layout(points) in;
layout(triangle_strip, max_vertices = 9) out;

flat in uint vTet[];

uniform int uRectCoverage; // ray passes: 1 = bounding rectangle, 0 = front faces
uniform vec2 uNdcScale;    // whole-image NDC -> tile NDC: ndc * uNdcScale + uNdcOffset
uniform vec2 uNdcOffset;

#pragma darksheet include tetsetup.glsl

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

void main()
{
  dvec3 world[4];
  float rho;
  dvec3 view[4];
  double det, wMin;
  if (!FetchTet(vTet[0], world, rho) || !ViewTet(world, view, det, wMin))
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
  vec4 planes[4];
  vec3 corner0;
  bool front[4];
  int frontCount;
  TetPlanes(view, planes, corner0, front, frontCount);
  bool bounded;
  dvec2 first, last;
  if (!PixelRect(view, wMin, bounded, first, last))
  {
    return;
  }
  if (uRectCoverage != 0)
  {
    // One quad over the rectangle (CoverageRect in tetsetup.glsl).
    ivec4 rect;
    if (!CoverageRect(bounded, first, last, rect))
    {
      return;
    }
    for (int v = 0; v < 4; ++v)
    {
      gPlane = planes;
      gCorner0 = corner0;
      gRho = rho;
      gl_Position = CoverageCorner(rect, v);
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
