// Single-pass k-buffer with an overflow voxel grid (see PhaseSpaceGLEngine.cxx for the
// whole design). Each fragment is one tet chord [tIn, tOut] of the pixel-centre ray and
// inserts the events (tIn, +rho) and (tOut, -rho).
//
// Per pixel p (all buffers `coherent`, so accesses bypass non-coherent caches):
//   counts[2p]             number of events ever inserted (uncapped)
//   counts[2p+1]           float bits of sum(rho * chord): the column density, summed
//                          from each fragment's accurate chord (see ClipRay)
//   events[p*K .. p*K+K-1] the min(counts[p], K) nearest events, sorted by t
//   grid[p*R + 5s + {0..4}]     slice s: S0 = sum(delta), M = sum(delta * (b_s - t)),
//                              N = sum(sign(delta)) (net number of tets opened), and
//                              S2, M2: the same sums of delta |delta| (+-rho^2);
//                              R = GridRecord(), the slice map's knots after the slices
//
// Critical section. Every read-modify-write of a pixel's counts/events/grid happens inside
// a per-pixel critical section, so no two invocations of the same pixel ever interleave
// (different pixels touch disjoint memory). Two implementations:
//  - DS_INTERLOCK 1/2: GL_ARB/NV_fragment_shader_interlock with pixel_interlock_ordered:
//    the hardware runs the section of overlapping fragments one at a time, in primitive
//    order (so results are also deterministic). begin/end sit in main() outside any
//    control flow and before any return, as the extension requires.
//  - DS_INTERLOCK 0: a spin lock per pixel, an r32ui image (0 = free). The loop is the
//    divergence-safe form: the winning lane runs the whole section and releases INSIDE the
//    same iteration of the loop, so a lane never waits on a lock held by a lane of its own
//    SIMD group that is parked at the loop's reconvergence point (the classic pre-Volta
//    deadlock of `while (atomicCompSwap(...) != 0) {}` followed by the section).
//    memoryBarrier() after acquiring and before releasing orders the section's coherent
//    accesses against the lock (acquire/release); the lock is released with an atomic.
//    Helper invocations (GLSL 4.50 gl_HelperInvocation) never take the lock: their atomics
//    have no effect and return undefined values, which could spin forever.
//
// Why the result is the k nearest events and every overflow event lies at t >= t_K:
// Invariant (holds after every insertion, by induction): the list holds the min(n, K)
// smallest events (by t) of the n inserted so far, sorted, and every event in the grid has
// t >= the list's current last entry once the list is full. Insertion of e when the list
// is not full: e goes into the list (no grid change). When full with last entry L:
// e.t >= L.t -> e goes to the grid, e.t >= L.t, list unchanged; e.t < L.t -> L is evicted
// to the grid and e inserted: the list is again the K smallest (L was the largest of the
// old K smallest and e beats it), the new last entry L' satisfies L'.t <= L.t, the evicted
// L has L.t >= L'.t, and older grid events had t >= L.t >= L'.t. So the list's last depth
// only decreases, and at the end every grid event has t >= t_K (the final K-th depth):
// the resolve composites the list exactly up to t_K and the grid only beyond it.
flat in vec4 gPlane[4];
flat in vec3 gCorner0;
flat in float gRho;

#if DS_INTERLOCK != 0
layout(pixel_interlock_ordered) in;
#endif

layout(std430, binding = DS_BINDING_COUNTS) coherent buffer Counts { uint counts[]; };
layout(std430, binding = DS_BINDING_EVENTS) coherent buffer Events { vec2 events[]; };
layout(std430, binding = DS_BINDING_GRID) coherent buffer Grid { float grid[]; };
#if DS_INTERLOCK == 0
layout(r32ui, binding = DS_IMAGE_UNIT_LOCK) coherent uniform uimage2D uLock;
#endif

uniform int uK;

#pragma darksheet include slicemap.glsl

void ToGrid(uint pixel, float t, float delta)
{
  UseSliceMap(pixel);
  int s = SliceOf(t);
  float b = SliceEnd(s);
  uint cell = pixel * GridRecord() + uint(DS_SLICE_FLOATS * s);
  grid[cell] += delta;
  grid[cell + 1u] += delta * (b - t);
  grid[cell + 2u] += delta > 0.0 ? 1.0 : -1.0;
  // The same for the tets' squared densities (delta |delta|: +rho^2 in, -rho^2 out).
  float square = delta * abs(delta);
  grid[cell + 3u] += square;
  grid[cell + 4u] += square * (b - t);
}

void Insert(uint pixel, float t, float delta)
{
  uint K = uint(uK);
  uint base = pixel * K;
  uint n = counts[2u * pixel];
  counts[2u * pixel] = n + 1u;
  int kept = int(min(n, K));
  if (kept == int(K))
  {
    vec2 last = events[base + K - 1u];
    if (!(t < last.x))
    {
      ToGrid(pixel, t, delta);
      return;
    }
    ToGrid(pixel, last.x, last.y); // evict the farthest
    kept = int(K) - 1;
  }
  int i = kept - 1;
  while (i >= 0 && events[base + uint(i)].x > t)
  {
    events[base + uint(i) + 1u] = events[base + uint(i)];
    --i;
  }
  events[base + uint(i + 1)] = vec2(t, delta);
}

void Section(uint pixel, float tIn, float tOut, float chord)
{
  counts[2u * pixel + 1u] = floatBitsToUint(uintBitsToFloat(counts[2u * pixel + 1u]) + gRho * chord);
  Insert(pixel, tIn, gRho);
  Insert(pixel, tOut, -gRho);
}

void main()
{
  vec3 origin, direction;
  PixelRay(ImageFragCoord(gl_FragCoord.xy), origin, direction);
  float tIn, tOut, chord;
  bool hit = ClipRay(gPlane, gCorner0, origin, direction, tIn, tOut, chord);
#if __VERSION__ >= 450
  hit = hit && !gl_HelperInvocation;
#endif
  uint pixel = TilePixel(gl_FragCoord.xy);
#if DS_INTERLOCK == 1
  beginInvocationInterlockARB();
  if (hit)
  {
    Section(pixel, tIn, tOut, chord);
  }
  endInvocationInterlockARB();
#elif DS_INTERLOCK == 2
  beginInvocationInterlockNV();
  if (hit)
  {
    Section(pixel, tIn, tOut, chord);
  }
  endInvocationInterlockNV();
#else
  if (hit)
  {
    ivec2 p = ivec2(gl_FragCoord.xy);
    bool done = false;
    while (!done)
    {
      if (imageAtomicCompSwap(uLock, p, 0u, 1u) == 0u)
      {
        memoryBarrier();
        Section(pixel, tIn, tOut, chord);
        memoryBarrier();
        imageAtomicExchange(uLock, p, 0u);
        done = true;
      }
    }
  }
#endif
  if (!hit)
  {
    discard;
  }
}
