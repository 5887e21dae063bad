// Builds one tet per input point and emits what the pass's fragment stage needs.
//
//  Ray passes (depth range, k-buffer, perspective column density): the tet's FRONT faces,
//  i.e. those whose outward normal faces the camera. For a convex body the front faces'
//  projections tile its silhouette, and the rasteriser samples pixel centres with a
//  tie rule for shared edges, so every pixel whose centre ray enters the tet gets exactly
//  one fragment (the fragment stage then computes the exact chord, and drops the pixel if
//  it is empty). A perspective eye inside the tet sees no front face: then a viewport-
//  covering quad is emitted instead and the chord starts at t = 0. Clip z is that of the
//  tet's entry bound (common.glsl, CoverDepth: inside [-w, w]), which only the k-buffer
//  pass's depth test reads, so nothing is depth-clipped except, for perspective, the part
//  behind the eye (w < 0), where no ray can enter (points at t > 0 on a ray have w > 0).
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

flat out vec4 gPlane[4];      // outward normal, offset relative to gCorner0
flat out vec3 gCorner0;       // view space
flat out float gRho;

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

  vec4 planes[4];
  vec3 corner0;
  bool front[4];
  int frontCount;
  TetPlanes(view, planes, corner0, front, frontCount);
  bool bounded;
  dvec2 pixel[4];
  dvec2 first, last;
  if (!PixelRect(view, wMin, bounded, pixel, first, last))
  {
    return;
  }
  // NDC depth of the tet's entry bound, for the k-buffer pass's depth test (common.glsl).
  float ndcDepth = 2.0 * CoverDepth(EntryLowerBound(wMin, bounded, first, last)) - 1.0;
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
      gl_Position.z = ndcDepth;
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
      gl_Position = vec4(float(v & 1) * 2.0 - 1.0, float(v >> 1) * 2.0 - 1.0, ndcDepth, 1.0);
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
        ? vec4(p.xy / uHalfExtent * uNdcScale + uNdcOffset, ndcDepth, 1.0)
        : vec4(p.xy / uHalfExtent * uNdcScale + uNdcOffset * p.z, ndcDepth * p.z, p.z);
      EmitVertex();
    }
    EndPrimitive();
  }
}
