// Fixed-point column masses of the parallel column pass (columnmass.comp adds, columnfixed.frag
// reads): per tile pixel a 64-bit two's-complement sum held as two uints (lo, hi), since
// GL 4.3 (and llvmpipe) has neither float nor 64-bit atomics. Integer sums are order
// independent, so the image is the same whatever order the tets are added in (and the
// same in a tile as untiled). One unit is 2^(boundExponent - 60) pixel-unit masses, from a
// bound B < 2^boundExponent on the mesh's mass (Lagrangian: tets x tet mass; generic: tets
// x the largest tet mass), so every partial sum stays below 2^61 and a pixel holding
// 2^-36 of B still has float precision.
layout(std430, binding = DS_BINDING_COLUMN_SUMS) coherent buffer ColumnSums { uint sums[]; };
layout(std430, binding = DS_BINDING_COLUMN_BOUND) coherent buffer ColumnBound
{
  uint boundMassBits;  // generic meshes: the largest tet mass (world units, float bits)
  int boundExponent;   // B < 2^boundExponent, B in pixel units (world mass / pixel area)
};

// Fixed-point units per pixel-unit mass: 2^(60 - boundExponent).
float FixedScale()
{
  return ldexp(1.0, 60 - boundExponent);
}

uvec2 Negate64(uvec2 v)
{
  uint carry;
  uint lo = uaddCarry(~v.x, 1u, carry);
  return uvec2(lo, ~v.y + carry);
}

uvec2 Add64(uvec2 a, uvec2 b)
{
  uint carry;
  uint lo = uaddCarry(a.x, b.x, carry);
  return uvec2(lo, a.y + b.y + carry);
}

uvec2 Sub64(uvec2 a, uvec2 b)
{
  uint borrow;
  uint lo = usubBorrow(a.x, b.x, borrow);
  return uvec2(lo, a.y - b.y - borrow);
}

// round(x) as a 64-bit integer (|x| < 2^62). The magnitude is split exactly: its high
// word is floor(|x| / 2^32) and its low word the exact remainder (both are multiples of
// |x|'s ulp).
uvec2 ToFixed(double x)
{
  double m = roundEven(abs(x));
  double hi = floor(m * (1.0lf / 4294967296.0lf));
  double lo = m - hi * 4294967296.0lf;
  uvec2 v = uvec2(uint(lo), uint(hi));
  return x < 0.0lf ? Negate64(v) : v;
}

double FromFixed(uvec2 v)
{
  return double(int(v.y)) * 4294967296.0lf + double(v.x);
}
