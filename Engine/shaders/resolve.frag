// Resolve: a full-screen triangle over the output viewport.
//  uMode 0 (EmissionAbsorption): front to back, exactly through the k-buffer intervals,
//    then slab by slab through the overflow grid (two densities per slab, SlabSegments;
//    the slab's integral of rho is exact); early termination at A > 1 - 1e-6 (the column density
//    output keeps integrating); stops at the opaque depth.
//  uMode 1 (ColumnDensity shown on screen): the column density texture mapped through the
//    transfer function: colour(s), alpha = opacity(s), s = column or log10(column).
// Output premultiplied, meant for glBlendFunc(ONE, ONE_MINUS_SRC_ALPHA).
layout(location = 0) out vec4 outColor;
#if DS_WRITE_COLUMN
layout(location = 1) out vec4 outColumn;
#endif

uniform int uMode;
uniform int uColumnFromEvents;
uniform int uK;
uniform ivec2 uViewportOrigin; // of the tile in the output framebuffer
// Transfer function (ReferenceRenderer's LookupTransferFunction): uNumColors colours and
// uNumOpacities opacities (uTransferTable), equally spaced over [uRangeMin, uRangeMax].
uniform float uRangeMin;
uniform float uRangeMax;
uniform int uLog10;
uniform int uNumColors;
uniform int uNumOpacities;
uniform float uUnitDistance;
// Opaque scene: window depth -> eye-relative world point through uOpaqueInverse.
uniform int uHasOpaque;
uniform sampler2D uOpaqueDepth;
uniform mat4 uOpaqueInverse;
// The opaque texture's pixel coordinate of this frame's pixel centre c is
// c * uOpaqueScale - uOpaqueOffset in an image of uOpaqueSize pixels (a reduced-resolution
// frame reads the full-resolution depth at its pixel centres; else scale 1, offset 0).
uniform float uOpaqueScale;
uniform vec2 uOpaqueOffset;
uniform ivec2 uOpaqueSize;
uniform vec3 uRightF;
uniform vec3 uUpF;
uniform vec3 uForwardF;
uniform sampler2D uColumnTexture;

layout(std430, binding = DS_BINDING_COUNTS) readonly buffer Counts { uint counts[]; };
layout(std430, binding = DS_BINDING_EVENTS) readonly buffer Events { vec2 events[]; };
layout(std430, binding = DS_BINDING_GRID) readonly buffer Grid { float grid[]; };
// The transfer function's table (ResolvePass::SetTransferFunction): row 0 the colours
// (r, g, b, 0), row 1 the opacities (o, 0, 0, 0).
uniform sampler2D uTransferTable;

float GridFloat(uint i)
{
  return grid[i];
}

layout(std430, binding = DS_BINDING_GRID) readonly buffer GridQuads { vec4 gridQuads[]; };

vec4 GridQuad(uint q)
{
  return gridQuads[q];
}

#pragma darksheet include slicemap.glsl

const float OpaqueThreshold = 1.0 - 1.0e-6;

float TableCoordinate(float scalar, int size)
{
  float x = (scalar - uRangeMin) / (uRangeMax - uRangeMin) * float(size - 1);
  if (!(x > 0.0))
  {
    return 0.0;
  }
  return min(x, float(size - 1));
}

void Lookup(float density, out vec3 color, out float opacity)
{
  float s = uLog10 != 0 ? log2(density) * 0.30102999566398120 : density;
  float x = TableCoordinate(s, uNumColors);
  int i = min(int(x), uNumColors - 2);
  float f = x - float(i);
  vec3 c0 = texelFetch(uTransferTable, ivec2(i, 0), 0).rgb;
  vec3 c1 = texelFetch(uTransferTable, ivec2(i + 1, 0), 0).rgb;
  color = c0 * (1.0 - f) + c1 * f;
  x = TableCoordinate(s, uNumOpacities);
  i = min(int(x), uNumOpacities - 2);
  f = x - float(i);
  opacity = texelFetch(uTransferTable, ivec2(i, 1), 0).r * (1.0 - f) +
    texelFetch(uTransferTable, ivec2(i + 1, 1), 0).r * f;
}

vec3 gColor = vec3(0.0);
float gAlpha = 0.0;
float gColumn = 0.0;

// One interval of length `len` at constant density `rho` (the CPU's CompositeEvents step).
void Segment(float len, float rho)
{
  if (!(len > 0.0) || !(rho > 0.0))
  {
    return;
  }
  gColumn += rho * len;
  if (gAlpha > OpaqueThreshold)
  {
    return;
  }
  vec3 c;
  float o;
  Lookup(rho, c, o);
  float a = o >= 1.0 ? 1.0 : (o <= 0.0 ? 0.0 : 1.0 - pow(1.0 - o, len / uUnitDistance));
  float w = (1.0 - gAlpha) * a;
  gColor += w * c;
  gAlpha += w;
}

// Neumaier-compensated running density (caustics span decades: a plain float sum would
// lose a thin stream after a dense one entered and left), reset to exactly 0 whenever no
// tet is open, as the CPU does.
precise float gSum = 0.0;
precise float gCompensation = 0.0;
int gOpen = 0;

void AddDensity(float value)
{
  precise float total = gSum + value;
  if (abs(gSum) >= abs(value))
  {
    gCompensation += (gSum - total) + value;
  }
  else
  {
    gCompensation += (value - total) + gSum;
  }
  gSum = total;
}

float Density()
{
  return max(gSum + gCompensation, 0.0);
}

// The running sum of the open tets' squared densities (sum rho_i^2 <= (sum rho_i)^2; equal
// where one stream is open), for the slabs' two-density model.
precise float gSquares = 0.0;

float Squares()
{
  return max(gSquares, 0.0);
}

void Open(int change)
{
  gOpen += change;
  if (gOpen <= 0)
  {
    gOpen = 0;
    gSum = 0.0;
    gCompensation = 0.0;
    gSquares = 0.0;
  }
}

// A slab of `width` with mean density m and mean squared tet density q, entering at rhoIn
// and leaving at rhoOut, composited over its first `len` (< width where an opaque surface
// cuts it). Two-density model: the slab is background rho_b = min(rhoIn, rhoOut, m) with
// a fraction f at rho_h, the two-point distribution with the slab's mean and second
// moment (f rho_h + (1 - f) rho_b = m, f rho_h^2 + (1 - f) rho_b^2 = q), the dense part
// in the middle. A thin caustic inside a slab thus keeps its density instead of being
// smeared to the mean; the column (mass) is m width either way. Where the moments allow
// no such split (q <= m^2), the mean. Where streams overlap, q (of sum rho_i^2)
// undercounts the mean of rho^2; the caller scales it by StreamFactor.
void SlabSegments(float len, float width, float m, float q, float rhoIn, float rhoOut)
{
  float rhoB = max(min(min(rhoIn, rhoOut), m), 0.0);
  float excess = m - rhoB;
  float rhoH = excess > 1.0e-6 * m ? (q - rhoB * rhoB) / excess - rhoB : 0.0;
  if (!(rhoH > m))
  {
    Segment(len, m);
    return;
  }
  float f = clamp(excess / (rhoH - rhoB), 0.0, 1.0);
  float side = 0.5 * (1.0 - f) * width;
  float dense = f * width;
  // In depth order, cut at len.
  Segment(min(len, side), rhoB);
  Segment(clamp(len - side, 0.0, dense), rhoH);
  Segment(clamp(len - side - dense, 0.0, side), rhoB);
}

// rho^2 / sum rho_i^2 over the open tets at one end of a slab: how much sum rho_i^2
// undercounts rho^2 there (1 in one stream; at most the number of open tets, by
// Cauchy-Schwarz, which the clamp also uses to keep float residue from mattering). A slab's
// q is scaled by the smaller of its two ends' factors: measured on Zel'dovich 64^3 to
// 256^3 and the z = 0 and z = 1 snapshots (K = 16, 16-256 slices), +0.2 to +1.9 dB against
// the reference over q as it is; the larger end, the mean of the two, or the exact mean
// of rho^2 (known on the CPU) all did worse there, which says the two-point model, not q,
// is the limit (Documentation/benchmarks.md).
float StreamFactor(float rho, float squares, int open)
{
  if (open <= 0 || !(squares > 0.0))
  {
    return 1.0;
  }
  return clamp(rho * rho / squares, 1.0, float(open));
}

void main()
{
  // pix: the pixel in the tile (its buffers and targets); imagePix: in the whole image.
  ivec2 pix = ivec2(gl_FragCoord.xy) - uViewportOrigin;
  if (any(lessThan(pix, ivec2(0))) || any(greaterThanEqual(pix, uTileSize)))
  {
    discard;
  }
  ivec2 imagePix = pix + uTileOrigin;
  if (uMode == 1)
  {
    float column = texelFetch(uColumnTexture, pix, 0).r;
    if (!(column > 0.0))
    {
      discard;
    }
    vec3 c;
    float o;
    Lookup(column, c, o);
    o = clamp(o, 0.0, 1.0);
    outColor = vec4(c * o, o);
#if DS_WRITE_COLUMN
    outColumn = vec4(column, 0.0, 0.0, 0.0);
#endif
    return;
  }

  uint pixel = uint(pix.y) * uint(uTileSize.x) + uint(pix.x);
  uint n = counts[pixel];
  if (n == 0u)
  {
    discard;
  }
  float tEnd = 3.0e38;
  if (uHasOpaque != 0)
  {
    vec2 opaquePix = (vec2(imagePix) + 0.5) * uOpaqueScale - uOpaqueOffset;
    ivec2 texel = clamp(ivec2(floor(opaquePix)), ivec2(0), uOpaqueSize - 1);
    float depth = texelFetch(uOpaqueDepth, texel, 0).r;
    if (depth < 1.0)
    {
      vec2 ndc = opaquePix / vec2(uOpaqueSize) * 2.0 - 1.0;
      vec4 p = uOpaqueInverse * vec4(ndc, 2.0 * depth - 1.0, 1.0);
      vec3 q = p.xyz / p.w; // eye-relative world point of the opaque surface
      vec3 origin, direction;
      PixelRay(gl_FragCoord.xy - vec2(uViewportOrigin) + vec2(uTileOrigin), origin, direction);
      vec3 worldDirection = direction.x * uRightF + direction.y * uUpF + direction.z * uForwardF;
      tEnd = max(dot(q, worldDirection), 0.0); // parallel: distance from the camera plane
    }
  }

  uint K = uint(uK);
  uint kept = min(n, K);
  uint base = pixel * K;
  float tPrevious = 0.0;
  bool finished = false;
  for (uint i = 0u; i < kept; ++i)
  {
    vec2 e = events[base + i];
    if (i > 0u && gOpen > 0)
    {
      Segment(min(e.x, tEnd) - tPrevious, Density());
    }
    if (e.x >= tEnd)
    {
      finished = true;
      break;
    }
    if (e.y > 0.0)
    {
      AddDensity(e.y);
      gSquares += e.y * e.y;
      Open(1);
    }
    else if (e.y < 0.0)
    {
      Open(-1);
      if (gOpen > 0)
      {
        AddDensity(e.y);
        gSquares -= e.y * e.y;
      }
    }
    tPrevious = e.x;
  }
  if (!finished && n > K)
  {
    // Beyond t_K: every remaining event is in the grid, at t >= t_K (kbuffer.frag).
    UseSliceMap(pixel);
    uint record = gRecord;
    float a = tPrevious;
    for (int s = SliceOf(a); s < uSlices; ++s)
    {
      float b = max(SliceEnd(s), a);
      uint cell = record + uint(DS_SLICE_FLOATS * s);
      float width = b - a;
      // Exact integral of rho over [a, b]: rho_in (b - a) + sum(delta (b - t)); the same for
      // the sum of the tets' squared densities.
      float rhoIn = Density();
      float integral = rhoIn * width + grid[cell + 1u];
      float squares = Squares() * width + grid[cell + 4u];
      if (width > 0.0 && integral > 0.0)
      {
        float rhoOut = max(rhoIn + grid[cell], 0.0);
        float factor = min(StreamFactor(rhoIn, Squares(), gOpen),
          StreamFactor(rhoOut, Squares() + grid[cell + 3u], gOpen + int(grid[cell + 2u])));
        SlabSegments(min(b, tEnd) - a, width, integral / width, factor * squares / width,
          rhoIn, rhoOut);
      }
      if (b >= tEnd)
      {
        break;
      }
      AddDensity(grid[cell]);
      gSquares += grid[cell + 3u];
      Open(int(grid[cell + 2u]));
      a = b;
    }
  }
  outColor = vec4(gColor, gAlpha);
#if DS_WRITE_COLUMN
  // The per-fragment sum is the accurate one; the integral through the intervals and slabs
  // (also exact in exact arithmetic, for any K) is used where it must stop at the opaque
  // depth, or when asked for (tests of the grid's mass conservation).
  float column = texelFetch(uColumnTexture, pix, 0).r;
  outColumn = vec4(uHasOpaque != 0 || uColumnFromEvents != 0 ? gColumn : column, 0.0, 0.0, 0.0);
#endif
}
