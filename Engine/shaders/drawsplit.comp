// Splits a set-up batch's records between the k-buffer pass's two draws (kbuffer.frag,
// "Rejected by the depth test"); run after the slab-ends pass, before a batch's first
// k-buffer draw (TetRasterizer::DrawSetUp). One work group per set-up work group, whose
// records lie at [group * uGroupRecords, ...), as many as its draw command draws.
//
// Why: the depth test against the pixels' bounds gives each (tet, pixel) to exactly one of
// the two draws, but each draw still sets up and rasterises every polygon; on llvmpipe a
// draw's raster alone costs about as much as a bare raster pass (64^3 at 512^2: 0.6 s),
// and most records have all their fragments in one of the draws. So each record gets a
// class (its depth.y): the first draw alone when its polygon's depth lies before the
// least bound of every block its pixels may fall in, the second alone when it lies at or
// beyond the greatest, else both. The other draw's vertex stage then moves the polygon off
// screen (tetquad.vert, uSkipClass). The depth test still decides every fragment, so each
// draw gets the fragments it got when it drew every record, in the same order.
//
// The polygon's depth is CoverDepth of its record, as tetquad.vert writes it; the viewport
// transform may round the fragments' depth by a few units of 2^-24, far inside the
// margin. A record whose pixels span more than DS_BOUND_BLOCKS_ACROSS blocks along an axis
// stays in both draws (few records are that large, and each block is one more read).
layout(local_size_x = DS_SETUP_GROUP) in;

layout(std430, binding = DS_BINDING_RECORDS) buffer Records { TetRecord records[]; };
layout(std430, binding = DS_BINDING_COMMANDS) readonly buffer Commands { uint commands[]; };
// The blocks, after the counts of records per class (GPUFrameStats::RecordsPerDrawClass).
layout(std430, binding = DS_BINDING_BOUND_BLOCKS) buffer BoundBlocks { uint boundBlocks[]; };

uniform uint uGroupRecords; // records per set-up work group: DS_SETUP_GROUP x tets per item
uniform int uCountClasses;  // 1: add the records to the counts (a batch's first sort)

shared uint sClassCounts[3];

// Window-depth margin between a polygon and a bound: 2^-16, where rounding moves depths in
// [0, 1] by a few 2^-24.
const float kDepthMargin = 1.0 / 65536.0;

int DrawClassOf(TetRecord record)
{
  vec2 lo = min(min(record.cover[0].xy, record.cover[0].zw),
    min(record.cover[1].xy, record.cover[1].zw));
  vec2 hi = max(max(record.cover[0].xy, record.cover[0].zw),
    max(record.cover[1].xy, record.cover[1].zw));
  // Pixels whose centre p + 0.5 the polygon may cover once the rasteriser snaps its corners
  // (by far less than half a pixel): floor(lo) - 1 .. floor(hi), within the tile.
  ivec2 first = clamp(ivec2(floor(lo)) - 1, ivec2(0), uTileSize - 1);
  ivec2 last = clamp(ivec2(floor(hi)), ivec2(0), uTileSize - 1);
  ivec2 blockFirst = first / DS_BOUND_BLOCK;
  ivec2 blockLast = last / DS_BOUND_BLOCK;
  if (any(greaterThanEqual(blockLast - blockFirst, ivec2(DS_BOUND_BLOCKS_ACROSS))))
  {
    return DS_DRAW_BOTH;
  }
  // Every block of the range holds pixels of the tile, so the slab-ends pass set both.
  float least = uintBitsToFloat(0x7F800000u);
  float greatest = 0.0;
  for (int y = blockFirst.y; y <= blockLast.y; ++y)
  {
    for (int x = blockFirst.x; x <= blockLast.x; ++x)
    {
      uint block = BoundBlockWord(ivec2(x, y) * DS_BOUND_BLOCK);
      least = min(least, uintBitsToFloat(boundBlocks[block]));
      greatest = max(greatest, uintBitsToFloat(boundBlocks[block + 1u]));
    }
  }
  float depth = CoverDepth(record.depth.x);
  // LESS passes where depth < bound, GEQUAL where depth >= bound.
  return depth + kDepthMargin < least ? DS_DRAW_FIRST_ONLY
    : depth - kDepthMargin >= greatest ? DS_DRAW_SECOND_ONLY
                                       : DS_DRAW_BOTH;
}

void main()
{
  uint local = gl_LocalInvocationID.x;
  if (local < 3u)
  {
    sClassCounts[local] = 0u;
  }
  barrier();
  uint group = gl_WorkGroupID.x;
  uint kept = commands[uint(DS_SETUP_COMMAND_WORDS) * group] / uint(DS_COVER_INDICES);
  uint first = group * uGroupRecords;
  for (uint r = local; r < kept; r += uint(DS_SETUP_GROUP))
  {
    int drawClass = DrawClassOf(records[first + r]);
    records[first + r].depth.y = float(drawClass);
    atomicAdd(sClassCounts[drawClass], 1u);
  }
  barrier();
  if (uCountClasses != 0 && local < 3u)
  {
    atomicAdd(boundBlocks[local], sClassCounts[local]);
  }
}
