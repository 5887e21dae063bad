// Single-pass k-buffer with an overflow voxel grid (see PhaseSpaceGLEngine.cxx for the
// whole design). Each fragment is one tet chord [tIn, tOut] of the pixel-centre ray and
// inserts the events (tIn, +rho) and (tOut, -rho).
//
// Per pixel p (all buffers `coherent`, so accesses bypass non-coherent caches):
//   counts[p]              number of events the first draw inserted (uncapped)
//   outColumn              (rho * chord, the fragment's share of the pixel's column density
//                          from its accurate chord, see ClipRay; its events in the second
//                          draw, 0 in the first), summed by additive blending into the
//                          raster's column target (RayBuffers.h): the statistics' count of
//                          the second draw's events without an atomic
//   events[p*K .. p*K+K-1] the min(counts[p], K) nearest events, sorted by t; the rest of
//                          the K slots empty, (+inf, 0) (RayBuffers::Clear)
//   grid[p*R + 5s + {0..4}]     slice s: S0 = sum(delta), M = sum(delta * (b_s - t)),
//                              N = sum(sign(delta)) (net number of tets opened), and
//                              S2, M2: the same sums of delta |delta| (+-rho^2);
//                              R = GridRecord(), the slice map's knots after the slices
//
// Critical section. Every read-modify-write of a pixel's k-buffer list happens inside a
// per-pixel critical section, so no two invocations of the same pixel ever interleave
// there (different pixels touch disjoint memory). Two implementations:
//  - DS_INTERLOCK 1/2: GL_ARB/NV_fragment_shader_interlock with pixel_interlock_ordered:
//    the hardware runs the section of overlapping fragments one at a time, in primitive
//    order. Everything (counts, list, grid) happens inside it, with plain
//    read-modify-writes, so the results are deterministic. begin/end sit in main() outside
//    any control flow and before any return, as the extension requires.
//  - DS_INTERLOCK 0: a spin lock per pixel, an r32ui image (0 = free), taken only by the
//    fragments that may enter the list (below). The loop is the divergence-safe form: the
//    winning lane runs the whole section and releases INSIDE the same iteration of the
//    loop, so a lane never waits on a lock held by a lane of its own SIMD group that is
//    parked at the loop's reconvergence point (the classic pre-Volta deadlock of
//    `while (atomicCompSwap(...) != 0) {}` followed by the section). memoryBarrier() after
//    acquiring and before releasing orders the section's coherent accesses against the
//    lock (acquire/release); the lock is released with an atomic. Helper invocations (GLSL
//    4.50 gl_HelperInvocation) never take the lock: their atomics have no effect and return
//    undefined values, which could spin forever.
//    The event count is an atomicAdd and every grid sum a lock-free float add (compare
//    and swap until no other invocation changed the word in between: some invocation
//    always succeeds, so it cannot deadlock), since fragments outside the section add to
//    them.
//
// Rejection before the lock (spin lock). Slot K-1 only ever decreases (below): it starts
// empty (+inf) and each insertion writes it at most once, with the list's new last depth
// L' <= L. So ANY value v a fragment reads there, however stale, is a depth at which the
// list held K events <= v, and it holds K such events from then on. A chord with
// tIn >= v (so tOut >= v too) can never enter the K nearest: both its events go to the grid
// without the lock, exactly as the section would send them (ties included: an event enters
// only by beating the last entry strictly). Only chords with tIn < v take the lock, and
// the section tests again against the current last entry. (The read is of one aligned
// 32-bit word, so it is v old or new, never torn.) With K covering the depth complexity
// slot K-1 stays empty and nothing is rejected: the list is exact.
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
//
// Rejected by the depth test (two draws). The pass draws the tets twice, over a depth
// buffer holding each pixel's rejection bound B (slabends.frag: more than K chord events,
// so the K-th nearest, lie before B), each tet at the depth of a lower bound of its
// entries (common.glsl, "Event counts"), with early fragment tests. The first draw
// (DS_PASS_KBUFFER, depth test LESS) runs everything below for the tets that may start
// before B; the second (DS_PASS_KBUFFER_REJECT, GEQUAL), after the first has finished,
// gets every other (tet, pixel) exactly once: its chords start beyond B, so beyond the
// final K-th depth, and both events go to the grid as a pre-lock rejection sends them, with
// no list, no lock and none of the section's code, which llvmpipe runs (masked) for every
// fragment of a draw and GPUs pay in divergence. The first draw alone inserts more than K
// events into such a pixel's list (the events before B are of chords that start before
// it), so the list is full and slot K-1 finite before the second begins. The second
// draw's events are not in counts[p]: the section's use of the count as the list's length
// (below) needs the first draw's alone, and the resolve only "more than K", which the
// first draw's events already make true; they are counted in the column target's second
// channel, by blending.
// Without a bound (B = +inf) the first draw gets all.
//
// One deposit per chord. When both events of a chord go to the grid and fall in the same
// slice s (thin tets: nearly always), their sums S0, N, S2 cancel exactly and M, M2 get
// rho (b - tIn) - rho (b - tOut) = rho * chord (rho^2 * chord): two adds instead of ten,
// from the accurate chord.
flat in vec4 gPlane[4];
flat in vec3 gCorner0;
flat in float gRho;

#if DS_INTERLOCK != 0
layout(pixel_interlock_ordered) in;
#endif
// The depth test before the shader (it writes storage buffers, so by default it would come
// after): a fragment it fails never runs, and llvmpipe skips a vector of them at once.
layout(early_fragment_tests) in;

layout(std430, binding = DS_BINDING_COUNTS) coherent buffer Counts { uint counts[]; };
layout(std430, binding = DS_BINDING_EVENTS) coherent buffer Events { vec2 events[]; };
layout(std430, binding = DS_BINDING_GRID) coherent buffer Grid { uint gridBits[]; };
// The fragment's share of its pixel's column, into the raster's column target (blended).
layout(location = 0) out vec2 outColumn;
#if DS_INTERLOCK == 0
layout(r32ui, binding = DS_IMAGE_UNIT_LOCK) coherent uniform uimage2D uLock;
#endif
#if DS_FLOAT_ATOMICS && DS_INTERLOCK == 0
// The same words as floats, for GL_NV_shader_atomic_float's atomicAdd (one instruction
// where the compare-and-swap loop below takes a load and a retry loop per word).
layout(std430, binding = DS_BINDING_GRID) coherent buffer GridFloats { float gridFloats[]; };
#endif

uniform int uK;

float GridFloat(uint i)
{
  return uintBitsToFloat(gridBits[i]);
}

layout(std430, binding = DS_BINDING_GRID) coherent buffer GridQuads { uvec4 gridQuads[]; };

vec4 GridQuad(uint q)
{
  return uintBitsToFloat(gridQuads[q]);
}

#pragma darksheet include slicemap.glsl

// grid word i += v (lock free with the spin lock, where other fragments add outside it).
void AddToGrid(uint i, float v)
{
#if DS_FLOAT_ATOMICS && DS_INTERLOCK == 0
  atomicAdd(gridFloats[i], v);
#elif DS_INTERLOCK == 0
  uint seen = gridBits[i];
  for (;;)
  {
    uint expected = seen;
    seen = atomicCompSwap(gridBits[i], expected, floatBitsToUint(uintBitsToFloat(expected) + v));
    if (seen == expected)
    {
      break;
    }
  }
#else
  gridBits[i] = floatBitsToUint(uintBitsToFloat(gridBits[i]) + v);
#endif
}

// Counts the chord's two events; the count before them.
uint CountEvents(uint pixel)
{
#if DS_INTERLOCK == 0
  return atomicAdd(counts[pixel], 2u);
#else
  uint n = counts[pixel];
  counts[pixel] = n + 2u;
  return n;
#endif
}

// The chord's events bound for the grid (at most two: rejected ones and evicted ones),
// deposited after the section by one piece of code (GPUs without fragment-shader
// branching, llvmpipe among them, run every branch: code written once runs once).
struct GridEvents
{
  vec2 first;
  vec2 second;
  int count;
  bool chord; // the chord's own two events: M and M2 from its accurate length
};

void Pend(inout GridEvents pending, vec2 event)
{
  if (pending.count == 0)
  {
    pending.first = event;
  }
  else
  {
    pending.second = event;
  }
  ++pending.count;
}

// The pending events into their slices; two in one slice make one deposit (for the
// chord's own pair, S0, N and S2 cancel exactly and M, M2 are rho * chord, rho^2 * chord).
void DepositPending(GridEvents pending, float chord)
{
  if (pending.count == 2 && pending.second.x < pending.first.x)
  {
    // An evicted entry can lie beyond the chord's rejected exit: nearest first, so that the
    // second shares the first's slice exactly when it lies before that slice's end.
    vec2 swap = pending.first;
    pending.first = pending.second;
    pending.second = swap;
  }
  bool merged = false;
  for (int e = 0; e < pending.count; ++e)
  {
    if (merged)
    {
      break; // the second event went with the first
    }
    vec2 event = e == 0 ? pending.first : pending.second;
    float b;
    vec4 leaf;
    int leafFirst;
    int s = FindSlice(event.x, b, leaf, leafFirst);
    // S0, M, N, S2, M2 (scalars: llvmpipe mishandles a local array written under a branch).
    float square = event.y * abs(event.y);
    float s0 = event.y, m = event.y * (b - event.x), n = event.y > 0.0 ? 1.0 : -1.0;
    float s2 = square, m2 = square * (b - event.x);
    if (e == 0 && pending.count == 2 && (pending.second.x < b || s == uSlices - 1))
    {
      vec2 other = pending.second;
      float otherSquare = other.y * abs(other.y);
      s0 += other.y;
      m += other.y * (b - other.x);
      n += other.y > 0.0 ? 1.0 : -1.0;
      s2 += otherSquare;
      m2 += otherSquare * (b - other.x);
      if (pending.chord)
      {
        m = gRho * chord;
        m2 = gRho * gRho * chord;
      }
      merged = true;
    }
    uint cell = gRecord + uint(DS_SLICE_FLOATS * s);
    for (int w = 0; w < DS_SLICE_FLOATS; ++w)
    {
      float v = w == 0 ? s0 : w == 1 ? m : w == 2 ? n : w == 3 ? s2 : m2;
      if (v != 0.0)
      {
        AddToGrid(cell + uint(w), v);
      }
    }
  }
}

#if DS_LIST_SLOTS > 0
// Inside the critical section, with the list in registers (DS_LIST_SLOTS = K, a length
// known when the program is compiled: EngineLayout.h, RegisterListSlots). Why: llvmpipe
// issues each storage-buffer access of a SIMD group lane by lane and runs a loop as long as
// its longest lane, so the shifting insertion below made up to K dependent loads and
// stores per event for every lane; here the section loads the K slots as K / 2 16-byte
// pairs, inserts both events by selects (one step over K + 2 slots per event: no loop, no
// branch) and stores the pairs back (Documentation/benchmarks.md, eleventh round). The
// list is the same, tie for tie: an event goes after the entries at its depth, so it
// enters a full list only by beating the last one strictly. The two slots past K then hold
// what the shifting insertion pends, the farthest two of the list and the chord's events
// (+inf where the list had room), and slot K-1 is written once, with the new last depth.
layout(std430, binding = DS_BINDING_EVENTS) coherent buffer EventPairs { vec4 eventPairs[]; };

vec2 gList[DS_LIST_SLOTS + 2];

// Slot i of the list after inserting e (slots i - 1 and i as they were before it).
#define DS_LIST_STEP(i)                                                                    \
  gList[i] = gList[i].x > e.x ? (gList[(i)-1].x > e.x ? gList[(i)-1] : e) : gList[i]
#define DS_LIST_STEPS_4(i)                                                                 \
  DS_LIST_STEP((i) + 3);                                                                   \
  DS_LIST_STEP((i) + 2);                                                                   \
  DS_LIST_STEP((i) + 1);                                                                   \
  DS_LIST_STEP(i)
#define DS_LIST_LOAD_PAIR(q)                                                               \
  {                                                                                        \
    vec4 pair = eventPairs[first + uint(q)];                                               \
    gList[2 * (q)] = pair.xy;                                                              \
    gList[2 * (q) + 1] = pair.zw;                                                          \
  }
#define DS_LIST_STORE_PAIR(q) eventPairs[first + uint(q)] = vec4(gList[2 * (q)], gList[2 * (q) + 1])

// e into the sorted gList[0 .. DS_LIST_SLOTS + 1], from the top down, so that each step
// reads the slot below it before that slot changes.
void InsertIntoList(vec2 e)
{
  DS_LIST_STEP(DS_LIST_SLOTS + 1);
  DS_LIST_STEP(DS_LIST_SLOTS);
#if DS_LIST_SLOTS > 16
  DS_LIST_STEPS_4(28);
  DS_LIST_STEPS_4(24);
  DS_LIST_STEPS_4(20);
  DS_LIST_STEPS_4(16);
#endif
#if DS_LIST_SLOTS > 8
  DS_LIST_STEPS_4(12);
  DS_LIST_STEPS_4(8);
#endif
#if DS_LIST_SLOTS > 4
  DS_LIST_STEPS_4(4);
#endif
  DS_LIST_STEP(3);
  DS_LIST_STEP(2);
  DS_LIST_STEP(1);
  gList[0] = gList[0].x > e.x ? e : gList[0];
}

// The pixel's K slots, pair by pair from pair `first` (constant indices: registers).
void LoadList(uint first)
{
#if DS_LIST_SLOTS > 16
  DS_LIST_LOAD_PAIR(15);
  DS_LIST_LOAD_PAIR(14);
  DS_LIST_LOAD_PAIR(13);
  DS_LIST_LOAD_PAIR(12);
  DS_LIST_LOAD_PAIR(11);
  DS_LIST_LOAD_PAIR(10);
  DS_LIST_LOAD_PAIR(9);
  DS_LIST_LOAD_PAIR(8);
#endif
#if DS_LIST_SLOTS > 8
  DS_LIST_LOAD_PAIR(7);
  DS_LIST_LOAD_PAIR(6);
  DS_LIST_LOAD_PAIR(5);
  DS_LIST_LOAD_PAIR(4);
#endif
#if DS_LIST_SLOTS > 4
  DS_LIST_LOAD_PAIR(3);
  DS_LIST_LOAD_PAIR(2);
#endif
  DS_LIST_LOAD_PAIR(1);
  DS_LIST_LOAD_PAIR(0);
}

void StoreList(uint first)
{
#if DS_LIST_SLOTS > 16
  DS_LIST_STORE_PAIR(15);
  DS_LIST_STORE_PAIR(14);
  DS_LIST_STORE_PAIR(13);
  DS_LIST_STORE_PAIR(12);
  DS_LIST_STORE_PAIR(11);
  DS_LIST_STORE_PAIR(10);
  DS_LIST_STORE_PAIR(9);
  DS_LIST_STORE_PAIR(8);
#endif
#if DS_LIST_SLOTS > 8
  DS_LIST_STORE_PAIR(7);
  DS_LIST_STORE_PAIR(6);
  DS_LIST_STORE_PAIR(5);
  DS_LIST_STORE_PAIR(4);
#endif
#if DS_LIST_SLOTS > 4
  DS_LIST_STORE_PAIR(3);
  DS_LIST_STORE_PAIR(2);
#endif
  DS_LIST_STORE_PAIR(1);
  DS_LIST_STORE_PAIR(0);
}

GridEvents Section(uint pixel, uint base, uint K, float tIn, float tOut)
{
  CountEvents(pixel); // the list's length is not needed: its empty slots are +inf
  uint first = base / 2u; // K is a multiple of 4, so the pixel's slots start a pair
  LoadList(first);
  gList[DS_LIST_SLOTS] = vec2(uintBitsToFloat(0x7F800000u), 0.0);
  gList[DS_LIST_SLOTS + 1] = gList[DS_LIST_SLOTS];
  InsertIntoList(vec2(tIn, gRho));
  InsertIntoList(vec2(tOut, -gRho));
  StoreList(first);
  GridEvents pending;
  bool nearer = !isinf(gList[DS_LIST_SLOTS].x);
  bool farther = !isinf(gList[DS_LIST_SLOTS + 1].x);
  pending.count = int(nearer) + int(farther);
  pending.first = nearer ? gList[DS_LIST_SLOTS] : gList[DS_LIST_SLOTS + 1];
  pending.second = gList[DS_LIST_SLOTS + 1];
  pending.chord = pending.count == 2 && pending.first.x == tIn && pending.first.y == gRho &&
    pending.second.x == tOut;
  return pending;
}
#else
// Inside the critical section: the chord's two events into the sorted list. An event that
// does not beat the last entry of a full list is pended for the grid; one that does
// evicts that entry (pended). Slot K-1 is written once per insertion, with the new last
// depth (the shift below writes it first).
GridEvents Section(uint pixel, uint base, uint K, float tIn, float tOut)
{
  GridEvents pending;
  pending.count = 0;
  pending.chord = false;
  pending.first = pending.second = vec2(0.0);
  // The list's length: while slot K-1 is empty no chord was ever rejected before the lock
  // (that takes a finite slot K-1, and it stays finite), so every counted event went
  // through this section, one section at a time: the count is the length.
  uint n = CountEvents(pixel);
  int kept = isinf(events[base + K - 1u].x) ? int(n) : int(K);
  for (int e = 0; e < 2; ++e)
  {
    vec2 event = e == 0 ? vec2(tIn, gRho) : vec2(tOut, -gRho);
    if (kept == int(K))
    {
      vec2 last = events[base + K - 1u];
      if (!(event.x < last.x))
      {
        Pend(pending, event);
        continue;
      }
      Pend(pending, last); // evict the farthest
      kept = int(K) - 1;
    }
    int i = kept - 1;
    while (i >= 0 && events[base + uint(i)].x > event.x)
    {
      events[base + uint(i) + 1u] = events[base + uint(i)];
      --i;
    }
    events[base + uint(i + 1)] = event;
    ++kept;
  }
  pending.chord = pending.count == 2 && pending.first.x == tIn && pending.first.y == gRho &&
    pending.second.x == tOut;
  return pending;
}
#endif

// Both events of the chord for the grid, uncounted (the second draw's: blended instead).
GridEvents ChordToGrid(float tIn, float tOut)
{
  GridEvents pending;
  pending.first = vec2(tIn, gRho);
  pending.second = vec2(tOut, -gRho);
  pending.count = 2;
  pending.chord = true;
  return pending;
}

// Both events of the chord for the grid, counted (rejected before the lock).
GridEvents BothToGrid(uint pixel, float tIn, float tOut)
{
  CountEvents(pixel);
  return ChordToGrid(tIn, tOut);
}

// Both events of a chord sent past the list by the depth test: DepositPending of
// ChordToGrid, the same adds of the same values in the same order, written for this case
// alone, with one add in the code (llvmpipe runs each add of the code, taken or not, for
// every lane). Nearly always the two share a slice: two adds, rho * chord to M and
// rho^2 * chord to M2; otherwise each event adds its five sums to its own slice. The exit's
// slice is FindSlice's answer for tOut (the ends are non-decreasing), found among the
// entry's leaf's four ends in registers, and only past them by stepping on, one end a step:
// no load for a chord in one leaf, where a second search would make three.
void DepositChord(float tIn, float tOut, float chord)
{
  float firstEnd;
  vec4 leaf;
  int leafFirst;
  int first = FindSlice(tIn, firstEnd, leaf, leafFirst);
  // The exit's slice among the leaf's ends, in registers, when it lies before the last of
  // them; else stepping on from there.
  int inLeaf = min(EndsUpTo(leaf, tOut), 3);
  int second = min(leafFirst + inLeaf, uSlices - 1);
  float secondEnd = EndOf(leaf, inLeaf);
  while (!(tOut < secondEnd) && second < uSlices - 1)
  {
    ++second;
    secondEnd = SliceEnd(second);
  }
  bool merged = second == first;
  uint record = gRecord;
  int adds = merged ? 2 : 2 * DS_SLICE_FLOATS;
  for (int i = 0; i < adds; ++i)
  {
    bool exit = i >= DS_SLICE_FLOATS;
    int w = merged ? (i == 0 ? 1 : 4) : (exit ? i - DS_SLICE_FLOATS : i);
    float t = exit ? tOut : tIn;
    float delta = exit ? -gRho : gRho;
    float reach = (exit ? secondEnd : firstEnd) - t;
    float square = delta * abs(delta);
    float v = w == 0 ? delta
      : w == 1       ? delta * reach
      : w == 2       ? (exit ? -1.0 : 1.0)
      : w == 3       ? square
                     : square * reach;
    if (merged)
    {
      v = i == 0 ? gRho * chord : gRho * gRho * chord;
    }
    AddToGrid(record + uint(DS_SLICE_FLOATS * (exit ? second : first) + w), v);
  }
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
  // Blended only for the hits: the others are discarded.
  outColumn = vec2(gRho * chord, DS_PASS == DS_PASS_KBUFFER_REJECT ? 2.0 : 0.0);
  uint pixel = TilePixel(gl_FragCoord.xy);
  uint K = uint(uK);
  uint base = pixel * K;
  UseSliceMap(pixel);
  GridEvents pending;
  pending.count = 0;
#if DS_PASS == DS_PASS_KBUFFER_REJECT
  // The second draw (see "Rejected by the depth test"): no list, no lock.
#if DS_INTERLOCK != 0
#if DS_INTERLOCK == 1
  beginInvocationInterlockARB();
#else
  beginInvocationInterlockNV();
#endif
  if (hit)
  {
    DepositPending(ChordToGrid(tIn, tOut), chord);
  }
#if DS_INTERLOCK == 1
  endInvocationInterlockARB();
#else
  endInvocationInterlockNV();
#endif
  if (!hit)
  {
    discard;
  }
#else
  if (!hit)
  {
    discard;
  }
  DepositChord(tIn, tOut, chord);
#endif
#elif DS_INTERLOCK != 0
  // Everything inside the section, in primitive order: deterministic sums.
#if DS_INTERLOCK == 1
  beginInvocationInterlockARB();
#else
  beginInvocationInterlockNV();
#endif
  if (hit)
  {
    pending = Section(pixel, base, K, tIn, tOut);
    DepositPending(pending, chord);
  }
#if DS_INTERLOCK == 1
  endInvocationInterlockARB();
#else
  endInvocationInterlockNV();
#endif
  if (!hit)
  {
    discard;
  }
#else
  if (!hit)
  {
    discard;
  }
  if (!(tIn < events[base + K - 1u].x))
  {
    // Rejected before the lock (see above): both events for the grid.
    pending = BothToGrid(pixel, tIn, tOut);
  }
  else
  {
    ivec2 p = ivec2(gl_FragCoord.xy);
    bool done = false;
    while (!done)
    {
      if (imageAtomicCompSwap(uLock, p, 0u, 1u) == 0u)
      {
        memoryBarrier();
        pending = Section(pixel, base, K, tIn, tOut);
        memoryBarrier();
        imageAtomicExchange(uLock, p, 0u);
        done = true;
      }
    }
  }
  // The grid sums are lock-free adds: after the section, outside the lock.
  DepositPending(pending, chord);
#endif
}
