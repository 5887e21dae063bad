// Parallel column density (the mass map), exact per pixel: each pixel gets
// rho * volume(tet ∩ pixel column ∩ {w >= 0}) / pixel area from every tet, as the CPU
// reference's "Column masses" (Core/Render/ReferenceRenderer.cxx). One invocation per tet
// walks the pixels of its screen rectangle in the tile and adds their masses into the
// fixed-point sums (columnfixed.glsl) with integer atomics.
//
// Method. G(X, Y), the tet's volume inside the quadrant column {x <= X, y <= Y} (pixel
// units), is by the divergence theorem the sum over its outward-wound faces of the signed
// integral of the depth w over the face's projection ∩ quadrant. A pixel's volume is then
// G(i+1, j+1) - G(i, j+1) - G(i+1, j) + G(i, j); the four values are rounded to fixed point
// first, so the pixels of a tet sum to its G at the far corner (its whole volume) exactly,
// and mass is conserved to one rounding per tet. The face integral needs no polygon
// clipper: with the face's corner a as the fan centre, the integral of a linear w over a
// polygon P is the sum over P's directed boundary edges (p, q) of
// cross(p - a, q - a) / 6 * (w_a + w_p + w_q). The boundary of face ∩ quadrant is the part
// of the edge b -> c inside the quadrant (the edges through a add nothing), the part of
// the line x = X inside the face with y <= Y and the part of y = Y with x <= X: each a
// segment found with a few comparisons (FaceQuadrant), so everything stays in registers.
// Per pixel row the cuts along y = Y are computed once per face, per pixel the cuts
// along x = X once for both of its corner rows: two G values per pixel.
// Ties: lines through vertices or along edges (common: grids aligned with pixels) are
// cut as the limit from x < X (y < Y), and an edge lying on the line belongs to the
// quadrant only when strictly inside, so an edge is never counted twice.
// Tets straddling the camera plane (w < 0 at some corner) measure depth from w = 0 and
// clip each face to w >= 0 first (two triangles at most): the integrand is then max(w, 0).
// Stages (uColumnStage, ColumnPass.cxx): 0 the largest tet mass (generic meshes), 1 the
// fixed-point unit, 2 the deposit.
layout(local_size_x = DS_COLUMN_GROUP) in;

#pragma darksheet include tetsetup.glsl
#pragma darksheet include columnfixed.glsl

uniform int uColumnStage;
uniform uint uFirstTet; // the dispatch's tets: [uFirstTet, uFirstTet + uTetCount)
uniform uint uTetCount;
uniform uint uMeshTets; // stage 1: tets of the whole mesh at full resolution
uniform float uPixelSize;          // world units per pixel (stage 1)
uniform double uColumnPixelSize;   // the same, and the image's half extent, in double
uniform dvec2 uColumnHalfExtent;

// A projected triangle: x, y in pixels from the tet's pixel origin, z the depth; area2 is
// twice its signed projected area (counter-clockwise positive). Per edge (a b, b c, c a)
// the slopes along x (dy/dx, dz/dx) and along y (dx/dy, dz/dy), and 1 / (c - b).xy, so
// the cuts need no division. Double precision: a pixel's volume is a difference of
// quadrant volumes of the order of the tet's, so float would lose ~log2(pixels covered)
// bits of it (measured: 5e-3 of the peak on Zel'dovich 64^3 at 512^2; double 1e-6).
struct Face
{
  dvec3 a, b, c;
  double area2;
  dvec2 alongX[3]; // per edge (dy/dx, dz/dx); 0 where the edge is vertical
  dvec2 alongY[3]; // per edge (dx/dy, dz/dy)
  dvec2 inverseBC; // 1 / (c - b).xy (0 where zero)
};

// The face ∩ a line: the segment [lo, hi] along the line with the depths at its ends and
// 1 / (hi - lo) (lo >= hi: no length).
struct Cut
{
  double lo, zlo, hi, zhi, inverse;
};

double Inverse(double d)
{
  return d != 0.0lf ? 1.0lf / d : 0.0lf;
}

dvec2 Slopes(dvec3 u, dvec3 v)
{
  double inverse = Inverse(v.x - u.x);
  return dvec2((v.y - u.y) * inverse, (v.z - u.z) * inverse);
}

Face MakeFace(dvec3 a, dvec3 b, dvec3 c)
{
  Face f;
  f.a = a;
  f.b = b;
  f.c = c;
  f.area2 = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
  f.alongX[0] = Slopes(a, b);
  f.alongX[1] = Slopes(b, c);
  f.alongX[2] = Slopes(c, a);
  f.alongY[0] = Slopes(a.yxz, b.yxz);
  f.alongY[1] = Slopes(b.yxz, c.yxz);
  f.alongY[2] = Slopes(c.yxz, a.yxz);
  f.inverseBC = dvec2(Inverse(c.x - b.x), Inverse(c.y - b.y));
  return f;
}

// Where the edge u -> v (slopes s along the line's normal axis x) crosses the line x = X,
// approached from x < X: y and the depth there widen the cut.
void CrossLine(dvec3 u, dvec3 v, dvec2 s, double X, inout Cut cut)
{
  if ((u.x < X) != (v.x < X))
  {
    double y = u.y + (X - u.x) * s.x;
    double z = u.z + (X - u.x) * s.y;
    if (y < cut.lo)
    {
      cut.lo = y;
      cut.zlo = z;
    }
    if (y > cut.hi)
    {
      cut.hi = y;
      cut.zhi = z;
    }
  }
}

Cut Finish(Cut cut)
{
  cut.inverse = cut.lo < cut.hi ? 1.0lf / (cut.hi - cut.lo) : 0.0lf;
  return cut;
}

// The face ∩ the line x = X (a y range); CutAtY: ∩ the line y = Y (an x range).
Cut CutAtX(Face f, double X)
{
  Cut cut = Cut(1.0e300lf, 0.0lf, -1.0e300lf, 0.0lf, 0.0lf);
  CrossLine(f.a, f.b, f.alongX[0], X, cut);
  CrossLine(f.b, f.c, f.alongX[1], X, cut);
  CrossLine(f.c, f.a, f.alongX[2], X, cut);
  return Finish(cut);
}

Cut CutAtY(Face f, double Y)
{
  Cut cut = Cut(1.0e300lf, 0.0lf, -1.0e300lf, 0.0lf, 0.0lf);
  CrossLine(f.a.yxz, f.b.yxz, f.alongY[0], Y, cut);
  CrossLine(f.b.yxz, f.c.yxz, f.alongY[1], Y, cut);
  CrossLine(f.c.yxz, f.a.yxz, f.alongY[2], Y, cut);
  return Finish(cut);
}

// The parameters t in [0, 1] of b + t (c - b) with coordinate < X (u = b, v = c along one
// axis, inverse = 1 / (v - u)).
dvec2 KeepBelow(double u, double v, double inverse, double X)
{
  double d = v - u;
  dvec2 t = dvec2(0.0lf, 1.0lf);
  if (d > 0.0lf)
  {
    t.y = min(1.0lf, (X - u) * inverse);
  }
  else if (d < 0.0lf)
  {
    t.x = max(0.0lf, (X - u) * inverse);
  }
  else if (!(u < X))
  {
    t.y = -1.0lf;
  }
  return t;
}

// The cut's term of the boundary sum: its part with coordinate <= limit, (p, q), gives
// cross(p - a, q - a) (w_a + w_p + w_q) with cross = `lever` (a's distance from the line)
// times the part's length.
double CutTerm(Cut cut, double limit, double lever, double za)
{
  if (!(cut.lo < cut.hi && cut.lo < limit))
  {
    return 0.0lf;
  }
  double end = min(cut.hi, limit);
  double zEnd = cut.hi <= limit ? cut.zhi : cut.zlo + (limit - cut.lo) * cut.inverse * (cut.zhi - cut.zlo);
  return lever * (end - cut.lo) * (za + cut.zlo + zEnd);
}

// 6 x the signed ∫ w dA over the face's projection ∩ {x <= X, y <= Y}, from the cuts at
// x = X (atX) and y = Y (atY) and the parameter ranges of the edge b -> c with x < X
// (keepX) and y < Y (keepY).
double FaceQuadrant(Face f, double X, double Y, Cut atX, Cut atY, dvec2 keepX, dvec2 keepY)
{
  double t0 = max(keepX.x, keepY.x), t1 = min(keepX.y, keepY.y);
  double edge = max(t1 - t0, 0.0lf) * f.area2 * (f.a.z + 2.0lf * f.b.z + (t0 + t1) * (f.c.z - f.b.z));
  // The cut lines run up x = X and left along y = Y on a counter-clockwise boundary.
  double cuts = CutTerm(atX, Y, X - f.a.x, f.a.z) + CutTerm(atY, X, Y - f.a.y, f.a.z);
  return edge + sign(f.area2) * cuts;
}

// The point of u -> v at depth 0.
dvec3 AtDepthZero(dvec3 u, dvec3 v)
{
  return u + (v - u) * (u.z / (u.z - v.z));
}

// The face a b c clipped to w >= 0 as two triangles (either may be empty: all corners 0),
// keeping the winding.
void ClipToFront(dvec3 a, dvec3 b, dvec3 c, out Face first, out Face second)
{
  first = MakeFace(dvec3(0.0lf), dvec3(0.0lf), dvec3(0.0lf));
  second = first;
  bool ina = a.z >= 0.0lf, inb = b.z >= 0.0lf, inc = c.z >= 0.0lf;
  int inside = int(ina) + int(inb) + int(inc);
  if (inside == 3)
  {
    first = MakeFace(a, b, c);
    return;
  }
  if (inside == 0)
  {
    return;
  }
  // Rotate (keeping the cyclic order) so that a is the odd one out.
  bool odd = inside == 1;
  if (inb == odd)
  {
    dvec3 t = a;
    a = b;
    b = c;
    c = t;
  }
  else if (inc == odd)
  {
    dvec3 t = c;
    c = b;
    b = a;
    a = t;
  }
  if (odd)
  {
    first = MakeFace(a, AtDepthZero(a, b), AtDepthZero(c, a));
  }
  else
  {
    dvec3 pab = AtDepthZero(a, b), pca = AtDepthZero(c, a);
    first = MakeFace(pab, b, c);
    second = MakeFace(pab, c, pca);
  }
}

void AddToPixel(uint pixel, uvec2 value)
{
  if (value == uvec2(0u))
  {
    return;
  }
  uint old = atomicAdd(sums[2u * pixel], value.x);
  uint carry;
  uaddCarry(old, value.x, carry);
  uint high = value.y + carry;
  if (high != 0u)
  {
    atomicAdd(sums[2u * pixel + 1u], high);
  }
}

// One face and, for the pixel row [Y0, Y1] being walked, its cuts at both lines and the
// parameter ranges of its edge b -> c below them.
struct FaceRow
{
  Face face;
  Cut low, high;
  dvec2 lowKeep, highKeep;
};

void NextRow(inout FaceRow s, double Y1)
{
  s.low = s.high;
  s.lowKeep = s.highKeep;
  s.high = CutAtY(s.face, Y1);
  s.highKeep = KeepBelow(s.face.b.y, s.face.c.y, s.face.inverseBC.y, Y1);
}

// Widens `extent` by the face's x extent over the row [Y0, Y1]: its cuts at both lines
// and its corners between them (a face with no area holds nothing).
void WidenRow(FaceRow s, double Y0, double Y1, inout dvec2 extent)
{
  if (s.face.area2 == 0.0lf)
  {
    return;
  }
  extent = dvec2(min(extent.x, min(s.low.lo, s.high.lo)), max(extent.y, max(s.low.hi, s.high.hi)));
#define DS_CORNER(p)                                                                         \
  if (p.y >= Y0 && p.y <= Y1)                                                              \
  {                                                                                        \
    extent = dvec2(min(extent.x, p.x), max(extent.y, p.x));                                \
  }
  DS_CORNER(s.face.a)
  DS_CORNER(s.face.b)
  DS_CORNER(s.face.c)
#undef DS_CORNER
}

// Adds 6 x the face's quadrant integrals at (X, Y0) and (X, Y1).
void AddCorners(FaceRow s, double X, double Y0, double Y1, inout double g0, inout double g1)
{
  Cut atX = CutAtX(s.face, X);
  dvec2 keepX = KeepBelow(s.face.b.x, s.face.c.x, s.face.inverseBC.x, X);
  g0 += FaceQuadrant(s.face, X, Y0, atX, s.low, keepX, s.lowKeep);
  g1 += FaceQuadrant(s.face, X, Y1, atX, s.high, keepX, s.highKeep);
}

// Face f (opposite corner f) wound so that its normal points out of the tet.
void OutwardFace(dvec3 corner[4], int f, out dvec3 a, out dvec3 b, out dvec3 c)
{
  a = corner[(f + 1) % 4];
  b = corner[(f + 2) % 4];
  c = corner[(f + 3) % 4];
  if (dot(cross(b - a, c - a), corner[f] - a) > 0.0lf)
  {
    dvec3 swap = b;
    b = c;
    c = swap;
  }
}

#define DS_EACH_FACE(CALL)                                                                   \
  CALL(s0);                                                                                \
  CALL(s1);                                                                                \
  CALL(s2);                                                                                \
  CALL(s3)

// Adds the column masses of four faces (the tet's, or the second triangles of a straddling
// tet's clipped faces) over the pixels [from, to] of the tile, pixels relative to `first`.
// The faces are named variables, never an indexed array: dynamically indexed local arrays
// are what made the per-fragment clipper slow.
void DepositFaces(FaceRow s0, FaceRow s1, FaceRow s2, FaceRow s3, ivec2 first, ivec2 from,
  ivec2 to, double massScale)
{
  double Y1 = double(from.y - first.y);
#define DS_START(s)                                                                          \
  s.high = CutAtY(s.face, Y1);                                                             \
  s.highKeep = KeepBelow(s.face.b.y, s.face.c.y, s.face.inverseBC.y, Y1)
  DS_EACH_FACE(DS_START);
#undef DS_START
  for (int j = from.y; j <= to.y; ++j)
  {
    double Y0 = Y1;
    Y1 = Y0 + 1.0lf;
#define DS_NEXT(s) NextRow(s, Y1)
    DS_EACH_FACE(DS_NEXT);
#undef DS_NEXT
    // Pixels of the row outside the faces' span hold nothing of the tet.
    dvec2 extent = dvec2(1.0e300lf, -1.0e300lf);
#define DS_WIDEN(s) WidenRow(s, Y0, Y1, extent)
    DS_EACH_FACE(DS_WIDEN);
#undef DS_WIDEN
    if (extent.x > extent.y)
    {
      continue;
    }
    int rowFrom = max(from.x, first.x + int(floor(extent.x)));
    int rowTo = min(to.x, first.x + int(floor(extent.y)));
    uvec2 left0 = uvec2(0u), left1 = uvec2(0u);
    uint rowPixel = uint((j - uTileOrigin.y) * uTileSize.x - uTileOrigin.x);
    for (int i = rowFrom - 1; i <= rowTo; ++i)
    {
      double X = double(i + 1 - first.x);
      double g0 = 0.0lf, g1 = 0.0lf;
#define DS_ADD(s) AddCorners(s, X, Y0, Y1, g0, g1)
      DS_EACH_FACE(DS_ADD);
#undef DS_ADD
      uvec2 right0 = ToFixed(g0 * massScale), right1 = ToFixed(g1 * massScale);
      if (i >= rowFrom)
      {
        AddToPixel(rowPixel + uint(i), Add64(Sub64(right1, left1), Sub64(left0, right0)));
      }
      left0 = right0;
      left1 = right1;
    }
  }
}

// The tet's column masses over its pixels in the tile.
void DepositTet(uint tet, double scale)
{
  dvec3 world[4];
  dvec3 view[4];
  double det, wMin;
  float rho;
  if (!FetchTet(tet, world, rho) || !ViewTet(world, view, det, wMin))
  {
    return;
  }
  dvec2 pixel[4];
  dvec2 lo = dvec2(1.0e300), hi = dvec2(-1.0e300);
  for (int v = 0; v < 4; ++v)
  {
    pixel[v] = (view[v].xy + uColumnHalfExtent) / uColumnPixelSize;
    lo = min(lo, pixel[v]);
    hi = max(hi, pixel[v]);
  }
  ivec2 first = ivec2(floor(lo)), last = ivec2(floor(hi));
  ivec2 tileLo = uTileOrigin, tileHi = uTileOrigin + uTileSize - 1;
  ivec2 from = max(first, tileLo), to = min(last, tileHi);
  if (any(greaterThan(from, to)))
  {
    return; // misses the tile
  }
  double massScale = double(rho) * scale;
  bool straddles = wMin < 0.0lf;
  if (first == last && !straddles)
  {
    // Inside one pixel column: the whole mass.
    ivec2 p = first - uTileOrigin;
    double volumePixels = abs(det) / (6.0lf * uColumnPixelSize * uColumnPixelSize);
    AddToPixel(uint(p.y * uTileSize.x + p.x), ToFixed(massScale * volumePixels));
    return;
  }
  // Pixels relative to `first` (small exact integers at the cut lines), depth relative to
  // corner 0 (straddlers: to the camera plane).
  double depthRef = straddles ? 0.0lf : view[0].z;
  dvec3 corner[4];
  for (int v = 0; v < 4; ++v)
  {
    corner[v] = dvec3(pixel[v] - dvec2(first), view[v].z - depthRef);
  }
  // Straddlers: each face clipped to w >= 0 is two triangles; the second ones go through
  // a second sweep (a loop, not a branch: llvmpipe runs both sides of a branch, but leaves
  // a loop once no lane needs it).
  Face first0, first1, first2, first3, second0, second1, second2, second3;
  dvec3 a, b, c;
#define DS_BUILD(f)                                                                          \
  OutwardFace(corner, f, a, b, c);                                                         \
  if (straddles)                                                                           \
  {                                                                                        \
    ClipToFront(a, b, c, first##f, second##f);                                             \
  }                                                                                        \
  else                                                                                     \
  {                                                                                        \
    first##f = MakeFace(a, b, c);                                                          \
    second##f = first##f;                                                                  \
  }
  DS_BUILD(0)
  DS_BUILD(1)
  DS_BUILD(2)
  DS_BUILD(3)
#undef DS_BUILD
  FaceRow s0, s1, s2, s3;
  for (int sweep = 0; sweep < (straddles ? 2 : 1); ++sweep)
  {
    s0.face = sweep == 0 ? first0 : second0;
    s1.face = sweep == 0 ? first1 : second1;
    s2.face = sweep == 0 ? first2 : second2;
    s3.face = sweep == 0 ? first3 : second3;
    DepositFaces(s0, s1, s2, s3, first, from, to, massScale / 6.0lf);
  }
}

void main()
{
  uint slot = gl_GlobalInvocationID.x;
  if (uColumnStage == 1)
  {
    if (slot == 0u)
    {
#if DS_LAGRANGIAN
      double mass = uTetMass * double(uMeshTets);
#else
      double mass = double(uintBitsToFloat(boundMassBits)) * double(uMeshTets);
#endif
      int exponent;
      frexp(float(mass / (double(uPixelSize) * double(uPixelSize))), exponent);
      boundExponent = clamp(exponent, -60, 180);
    }
    return;
  }
  if (slot >= uTetCount)
  {
    return;
  }
  uint tet = uFirstTet + slot;
  if (uColumnStage == 0)
  {
    dvec3 world[4];
    dvec3 view[4];
    double det, wMin;
    float rho;
    if (FetchTet(tet, world, rho) && ViewTet(world, view, det, wMin))
    {
      atomicMax(boundMassBits, floatBitsToUint(float(double(rho) * abs(det) / 6.0lf)));
    }
    return;
  }
  DepositTet(tet, double(FixedScale()));
}
