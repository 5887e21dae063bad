// ColumnDensity mode, added into an R32F target with glBlendFunc(ONE, ONE) (the blender
// orders the additions, so no synchronisation is needed; the float sum's order is the
// only nondeterminism on GPUs that blend out of primitive order).
//  DS_PASS_COLUMN_RAY (perspective): rho * chord of the ray through the pixel centre.
//  DS_PASS_COLUMN_PARALLEL: rho * volume(tet ∩ pixel column ∩ {w >= 0}) / pixel area, by
//  the divergence theorem (Core/Render/ReferenceRenderer.cxx, "Column masses"): the sum over the
//  tet's outward-wound faces of the signed (by projected winding) integral of the depth
//  over the face's projection clipped to the pixel square. Depth is measured from corner
//  0 (exact: the projected areas of a closed surface cancel) except for tets straddling
//  the camera plane, whose depth is measured from w = 0 and whose faces are also clipped
//  to w >= 0 (the integrand is then max(w, 0), giving the chord part with w >= 0).
layout(location = 0) out vec4 outColumn;

#if DS_PASS == DS_PASS_COLUMN_PARALLEL
flat in vec3 gCorner[4];
flat in ivec2 gPixelOrigin;
flat in float gRho;
flat in int gMode;

const int MaxVertices = 9; // a triangle clipped by 5 half-planes has at most 8 corners

// Keeps the part of the polygon with sign * (p[axis] - value) >= 0 (Sutherland-Hodgman;
// z is linear on a face, so interpolating it along the edges is exact).
void Clip(inout vec3 poly[MaxVertices], inout int count, int axis, float value, float sign)
{
  vec3 result[MaxVertices];
  int n = 0;
  for (int k = 0; k < count; ++k)
  {
    vec3 current = poly[k];
    vec3 next = poly[k + 1 < count ? k + 1 : 0];
    float dc = sign * (current[axis] - value);
    float dn = sign * (next[axis] - value);
    if (dc >= 0.0)
    {
      result[n++] = current;
    }
    if ((dc < 0.0 && dn > 0.0) || (dc > 0.0 && dn < 0.0))
    {
      vec3 crossing = current + (next - current) * (dc / (dc - dn));
      crossing[axis] = value;
      result[n++] = crossing;
    }
  }
  count = n < 3 ? 0 : n;
  poly = result;
}

float SignedDepthIntegral(vec3 poly[MaxVertices], int count)
{
  float sum6 = 0.0;
  for (int k = 1; k + 1 < count; ++k)
  {
    vec3 b = poly[k], c = poly[k + 1];
    float area2 = (b.x - poly[0].x) * (c.y - poly[0].y) - (b.y - poly[0].y) * (c.x - poly[0].x);
    sum6 += area2 * (poly[0].z + b.z + c.z);
  }
  return sum6 / 6.0;
}

// Edge function: > 0 when p is left of a -> b.
float Edge(vec2 a, vec2 b, vec2 p)
{
  return (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
}

// Signed ∫ z dA over (triangle a b c) ∩ (square [lo, lo + 1]^2) (∩ {z >= 0} in mode 2),
// positive for counter-clockwise winding. The common cases skip the polygon clipper:
// disjoint bounding boxes (0), triangle inside the square (the whole triangle) and square
// inside the triangle (area 1 times z at the square's centre, from barycentric weights:
// well conditioned, since such a triangle is at least a pixel wide).
float FaceIntegral(vec3 a, vec3 b, vec3 c, vec2 lo, bool clipDepth)
{
  vec2 hi = lo + 1.0;
  vec2 tmin = min(min(a.xy, b.xy), c.xy), tmax = max(max(a.xy, b.xy), c.xy);
  if (any(lessThanEqual(tmax, lo)) || any(greaterThanEqual(tmin, hi)))
  {
    return 0.0;
  }
  float area2 = Edge(a.xy, b.xy, c.xy);
  if (area2 == 0.0)
  {
    return 0.0;
  }
  if (!clipDepth)
  {
    if (all(greaterThanEqual(tmin, lo)) && all(lessThanEqual(tmax, hi)))
    {
      return area2 * (a.z + b.z + c.z) / 6.0;
    }
    float sign = area2 > 0.0 ? 1.0 : -1.0;
    bool inside = true;
    for (int k = 0; k < 4 && inside; ++k)
    {
      vec2 p = vec2((k & 1) != 0 ? hi.x : lo.x, (k & 2) != 0 ? hi.y : lo.y);
      inside = sign * Edge(a.xy, b.xy, p) >= 0.0 && sign * Edge(b.xy, c.xy, p) >= 0.0 &&
        sign * Edge(c.xy, a.xy, p) >= 0.0;
    }
    if (inside)
    {
      vec2 m = lo + 0.5;
      float la = Edge(b.xy, c.xy, m), lb = Edge(c.xy, a.xy, m), lc = Edge(a.xy, b.xy, m);
      return sign * (la * a.z + lb * b.z + lc * c.z) / area2;
    }
  }
  vec3 poly[MaxVertices];
  poly[0] = a;
  poly[1] = b;
  poly[2] = c;
  int count = 3;
  Clip(poly, count, 0, lo.x, 1.0);
  if (count > 0) Clip(poly, count, 0, hi.x, -1.0);
  if (count > 0) Clip(poly, count, 1, lo.y, 1.0);
  if (count > 0) Clip(poly, count, 1, hi.y, -1.0);
  if (count > 0 && clipDepth) Clip(poly, count, 2, 0.0, 1.0);
  return count > 0 ? SignedDepthIntegral(poly, count) : 0.0;
}

void main()
{
  if (gMode == 1)
  {
    outColumn = vec4(gRho, 0.0, 0.0, 0.0);
    return;
  }
  vec2 lo = vec2(ivec2(gl_FragCoord.xy) + uTileOrigin - gPixelOrigin);
  float volume = 0.0;
  for (int f = 0; f < 4; ++f)
  {
    vec3 a = gCorner[(f + 1) % 4], b = gCorner[(f + 2) % 4], c = gCorner[(f + 3) % 4];
    if (dot(cross(b - a, c - a), gCorner[f] - a) > 0.0)
    {
      vec3 swap = b;
      b = c;
      c = swap;
    }
    volume += FaceIntegral(a, b, c, lo, gMode == 2);
  }
  if (volume == 0.0)
  {
    discard;
  }
  outColumn = vec4(gRho * volume, 0.0, 0.0, 0.0);
}

#else

flat in vec4 gPlane[4];
flat in vec3 gCorner0;
flat in float gRho;

void main()
{
  vec3 origin, direction;
  PixelRay(ImageFragCoord(gl_FragCoord.xy), origin, direction);
  float tIn, tOut, chord;
  if (!ClipRay(gPlane, gCorner0, origin, direction, tIn, tOut, chord))
  {
    discard;
  }
  outColumn = vec4(gRho * chord, 0.0, 0.0, 0.0);
}
#endif
