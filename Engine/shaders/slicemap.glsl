// The slice map of one pixel (common.glsl, "Overflow grid"): pasted by the engine where a
// shader says `#pragma darksheet include slicemap.glsl`, after its declaration of the grid
// buffer, of `float GridFloat(uint i)`, the grid's word i as a float (the k-buffer pass
// holds the grid as uint words, for its compare-and-swap float adds), and of
// `vec4 GridQuad(uint q)`, words 4q .. 4q + 3 as floats in one 16-byte load. The slab ends
// are in the pixel's record (slabends.frag), so both the insertion and the resolve read the
// same numbers: slice s holds the events with end[s-1] <= t < end[s] (the last slice also
// t = tmax), exactly.
uint gRecord = 0u;   // index of the pixel's record (its first slice) in `grid`
uint gMapEnds = 0u;  // index of its first slab end
uint gFences = 0u;   // index of its first search key

void UseSliceMap(uint pixel)
{
  gRecord = pixel * GridRecord();
  gMapEnds = gRecord + uSliceMapOffset;
  gFences = gRecord + uSliceFenceOffset;
}

float SliceEnd(int s)
{
  return GridFloat(gMapEnds + uint(s));
}

// Why a search tree: llvmpipe issues each storage-buffer load of a SIMD group lane by
// lane, so the binary search's six dependent loads (64 slices) were a third of the cost of
// a chord sent to the grid; a 16-byte load costs about one of them (measured:
// Documentation/benchmarks.md, ninth round), and on GPUs it is one transaction too.
// The ends, padded in thought to 4^L with copies of the last (tmax), are the tree's leaves,
// 4 per node; level l (1 .. L-1, slabends.frag) holds 4^l keys, key j the greatest end of
// run j of 4^(L-l) ends. A node's keys count the runs below t wholly, so the slice of t is
// the count of ends <= t: exact, the same answer as any search of the same floats.
// The trip count depends on the uniforms alone, and selects stand in for branches
// (engine.md, "Shader control flow").

// How many of four non-decreasing ends lie at or before t, and end i (0 .. 3) of them.
int EndsUpTo(vec4 ends, float t)
{
  return int(ends.x <= t) + int(ends.y <= t) + int(ends.z <= t) + int(ends.w <= t);
}

float EndOf(vec4 ends, int i)
{
  return i == 0 ? ends.x : i == 1 ? ends.y : i == 2 ? ends.z : ends.w;
}

// The first slice whose end lies beyond t, or the last slice, and its end; `leaf`: the
// ends of the leaf node that holds it (padded with tmax), which are ends first .. first + 3.
int FindSlice(float t, out float end, out vec4 leaf, out int first)
{
  int node = 0;
  uint level = gFences;
  uint nodes = 1u;
  float last = 0.0; // the end of slice S-1: the root's last key
  for (int l = 1; l < uSliceFenceLevels; ++l)
  {
    vec4 keys = GridQuad((level >> 2) + uint(node));
    last = l == 1 ? keys.w : last;
    node = 4 * node + min(EndsUpTo(keys, t), 3); // 4 only for t = tmax: the last run
    level += 4u * nodes;
    nodes *= 4u;
  }
  leaf = GridQuad((gMapEnds >> 2) + uint(node));
  first = 4 * node;
  last = uSliceFenceLevels == 1 ? leaf[min(uSlices - 1, 3)] : last;
  // Words past the last end belong to the fences: tmax in their place.
  leaf.y = first + 1 < uSlices ? leaf.y : last;
  leaf.z = first + 2 < uSlices ? leaf.z : last;
  leaf.w = first + 3 < uSlices ? leaf.w : last;
  int below = EndsUpTo(leaf, t);
  end = below < 4 ? EndOf(leaf, below) : last;
  return min(first + below, uSlices - 1);
}

int SliceOf(float t)
{
  float end;
  vec4 leaf;
  int first;
  return FindSlice(t, end, leaf, first);
}
