// DarkSheet GL engine: every number the C++ side and the shaders must agree on, written
// once. ShaderDefines() emits them as #defines into each shader's preamble (common.glsl
// documents their use), so a shader never repeats a value the C++ side holds.
// No GL types: the GL-free frame plan (FramePlan.h) and its tests use these too.
#pragma once

#include "Core/Render/OverflowGridRules.h"

#include <cstddef>
#include <string>

namespace darksheet
{
namespace layout
{

/// Storage-buffer binding points (DS_BINDING_*).
constexpr unsigned BindingPositions = 0;
constexpr unsigned BindingConnectivity = 1;
constexpr unsigned BindingDensity = 2;
constexpr unsigned BindingCounts = 4;
constexpr unsigned BindingEvents = 5;
constexpr unsigned BindingGrid = 6;
/// The draw list of a Lagrangian frame (its level-of-detail nodes, or its Lagrangian boxes)
/// shares the connectivity's binding: only Lagrangian meshes use it, and they have no
/// connectivity (GL 4.3 guarantees 8 bindings only).
constexpr unsigned BindingDrawList = BindingConnectivity;
/// The set-up pre-pass's records (tetsetup.comp -> tetquad.vert) and draw commands.
constexpr unsigned BindingRecords = 8;
constexpr unsigned BindingCommands = 9;
/// Each 8 x 8 pixel block's least and greatest rejection bound (RayBuffers, slabends.frag ->
/// drawsplit.comp), which sort the set-up records between the k-buffer pass's two draws.
constexpr unsigned BindingBoundBlocks = 7;
/// Particle positions past one storage buffer's limit: parts 1..3 (part 0 is
/// BindingPositions), DS_BINDING_POSITIONS_1.. in tetsetup.glsl.
constexpr unsigned BindingPositionParts = 10;
constexpr int MaxPositionParts = 4;
/// Indexed bindings the engine may change, so the state guard saves 0..SavedBindings-1.
constexpr int SavedBindings = BindingPositionParts + MaxPositionParts - 1;
/// The parallel column pass (columnmass.comp) reuses two ray-pass bindings: its fixed-point
/// sums (2 uints per pixel) and its mass bound.
constexpr unsigned BindingColumnSums = BindingEvents;
constexpr unsigned BindingColumnBound = BindingCounts;
/// Tets per work group of the parallel column pass, and the most tets one dispatch takes.
constexpr std::size_t ColumnGroup = 64;
constexpr std::size_t ColumnDispatchTets = std::size_t(1) << 20;
/// Bytes of its mass bound (the largest tet mass, the fixed-point exponent; held whatever
/// the image, so counted in the engine's fixed bytes).
constexpr std::size_t ColumnBoundBytes = 16;
/// Texture units of the resolve: the opaque depth 0, the column 1, the transfer function's
/// table TextureUnitTransfer (ResolvePass); the state guard saves 0..SavedTextureUnits-1.
constexpr int TextureUnitTransfer = 2;
constexpr int SavedTextureUnits = 3;
/// Image unit of the k-buffer's spin-lock image.
constexpr unsigned ImageUnitLock = 0;

/// What the tet stages feed (DS_PASS_*): the ray passes and the two column passes.
enum class TetPass : int
{
  DepthRange = 0,
  KBuffer = 1,
  ColumnRay = 2,
  ColumnParallel = 3,
  /// The k-buffer's second draw: the tets the depth test proves lie beyond the pixel's K
  /// nearest events (kbuffer.frag, "Rejected by the depth test"), straight to the grid.
  KBufferReject = 4
};

/// Set-up pre-pass: tets per work group (DS_SETUP_GROUP), bytes per record (TetRecord in
/// common.glsl; checked against the linked program), words per draw command (a
/// DrawElementsIndirectCommand, DS_SETUP_COMMAND_WORDS), the corners of a record's coverage
/// polygon (DS_COVER_CORNERS: vertices 4 r .. 4 r + 3 of the draw, tetquad.vert), and the
/// most tets one batch sets up (records for a batch are held whatever the frame: 64 MiB).
constexpr std::size_t SetUpGroup = 256;
constexpr std::size_t SetUpRecordBytes = 128;
constexpr std::size_t SetUpCommandWords = 5;
constexpr std::size_t SetUpCommandBytes = 4 * SetUpCommandWords;
constexpr unsigned CoverCorners = 4;
/// Indices per record in the draws' index buffer: its polygon as the fan of two triangles
/// (DS_COVER_INDICES; a draw command counts these).
constexpr unsigned CoverIndices = 6;
constexpr std::size_t MaxSetUpBatch = std::size_t(1) << 19;

/// The k-buffer pass's two draws by record (drawsplit.comp, DS_DRAW_*): a record's class,
/// written in its depth.y, says which draws may give it fragments. Both (what the set-up
/// pre-pass writes, 0: a uniform left at 0 culls nothing), the first draw's alone (its
/// fragments all lie before the pixels' bounds) or the second's alone (all at or beyond).
/// The bound blocks are BoundBlockPixels x BoundBlockPixels pixels, 8 bytes each (least and
/// greatest bound); a record overlapping more than MaxBoundBlocksAcross blocks along an axis
/// stays in both draws.
enum class DrawClass : int
{
  BothDraws = 0,
  FirstDrawOnly = 1,
  SecondDrawOnly = 2
};
constexpr int BoundBlockPixels = 8;
constexpr std::size_t BoundBlockBytes = 8;
constexpr int MaxBoundBlocksAcross = 3;
/// The bound blocks' buffer starts with the sort's count of records per class (three, and
/// a word of padding: DS_BOUND_COUNTERS words), the blocks follow.
constexpr unsigned BoundBlockCounterWords = 4;

/// K-buffer lengths whose first draw keeps the list in registers (kbuffer.frag, with
/// DS_LIST_SLOTS = K, a program of its own per length: the length must be known when the
/// program is compiled), multiples of 4 so that a pixel's slots start a 16-byte pair; any
/// other K takes the shifting insertion (DS_LIST_SLOTS 0). Up to 32: K + 2 slots of two
/// floats stay within a GPU thread's registers.
constexpr int RegisterListSlots(int k)
{
  return k == 4 || k == 8 || k == 16 || k == 32 ? k : 0;
}

/// Per-pixel buffers of the ray passes, bytes per pixel: the column target (RG32F, blended
/// by addition: the column and the second k-buffer draw's event count), the event count of
/// the first draw, one k-buffer event (depth, density), the spin lock. (The depth range
/// needs none: the slab-ends pass reads it from the depth bins, slabends.frag.)
constexpr std::size_t RayColumnBytesPerPixel = 8;
constexpr std::size_t CountBytesPerPixel = 4;
constexpr std::size_t EventBytes = 8;
constexpr std::size_t LockBytesPerPixel = 4;
/// The k-buffer's depth attachment (DEPTH_COMPONENT32F): each pixel's bound beyond which
/// no event can be among its K nearest (slabends.frag), for the depth test that splits
/// the k-buffer pass.
constexpr std::size_t BoundDepthBytesPerPixel = 4;
/// Most bins of the event counts behind that bound (DS_COUNT_BINS; common.glsl, "Event
/// counts"): they borrow the first words of the pixel's grid slices, so a pixel has
/// min(CountBins, 5 x slices) of them. Finer bins give a tighter bound.
constexpr int CountBins = 64;
/// Offscreen image targets per pixel: RGBA32F colour and R32F column; the column target
/// and the parallel column pass's 64-bit fixed-point sums.
constexpr std::size_t OffscreenBytesPerPixel = 16 + 4;
constexpr std::size_t ColumnSumBytesPerPixel = 8;
constexpr std::size_t ColumnBytesPerPixel = 4 + ColumnSumBytesPerPixel;

/// A pixel's record in the grid buffer (common.glsl, "Overflow grid"; the shaders get these
/// offsets as uniforms, SetSliceUniforms): the slices (FloatsPerSlice each); from the next
/// multiple of 4 floats the depth bins, which the slab ends replace (max(slices, DepthBins),
/// rounded up to a multiple of 4); then the slice fences, the keys of a 4-ary search tree
/// over the slab ends (slicemap.glsl), which finds an event's slice with one 16-byte load
/// per level. Every part starts on a multiple of 4 floats, so the records and the ends and
/// fences in them are 16-byte aligned for those loads.
constexpr std::size_t RoundUpTo4(std::size_t n)
{
  return (n + 3) / 4 * 4;
}
constexpr std::size_t SliceMapOffset(int slices)
{
  return RoundUpTo4(static_cast<std::size_t>(overflow::FloatsPerSlice) *
    static_cast<std::size_t>(slices > 0 ? slices : 0));
}
constexpr std::size_t SliceMapFloats(int slices)
{
  const std::size_t s = static_cast<std::size_t>(slices > 0 ? slices : 0);
  const std::size_t bins = static_cast<std::size_t>(overflow::DepthBins);
  return RoundUpTo4(s > bins ? s : bins);
}
/// Levels of the search: the least L >= 1 with 4^L >= slices (the last level is the slab
/// ends themselves, 4 per node).
constexpr int SliceFenceLevels(int slices)
{
  int levels = 1;
  for (long long span = 4; span < slices; span *= 4)
  {
    ++levels;
  }
  return levels;
}
/// Fence floats: levels 1 .. L-1 above the ends, 4^l keys each, (4^L - 4) / 3 in all.
constexpr std::size_t SliceFenceFloats(int slices)
{
  return ((std::size_t(1) << (2 * SliceFenceLevels(slices))) - 4) / 3;
}
constexpr std::size_t GridFloatsPerPixel(int slices)
{
  return SliceMapOffset(slices) + SliceMapFloats(slices) + SliceFenceFloats(slices);
}

/// Level-of-detail roots: full-resolution cells per axis.
constexpr int LodRootCells = 16;
/// The item budget of a full-resolution Lagrangian frame's draw list (TetGeometry's
/// FullResolutionItems, 32 B an item, 8 MiB at 128^3 and up): fine enough that a tile sets
/// up few tets it cannot touch (the grid's 2^3-cell leaves up to 128^3), short enough for
/// the set-up's binary search over the list (18 steps). Against 32768 items at 128^3 and
/// 512^2, 4 tiles: 14.35 M tet set-ups instead of 16.97 M, the frame 23.3-23.4 s instead of
/// 24.3-24.4 s (Documentation/benchmarks.md, thirteenth round).
constexpr std::size_t FullResolutionDrawItems = 262144;

/// The #define lines of all the above that the shaders use.
std::string ShaderDefines();

/// Pixels the set-up pre-pass grows each coverage polygon by (DS_COVER_MARGIN,
/// tetsetup.glsl), for a rasteriser that snaps vertices to 2^-subPixelBits pixel: eight
/// snapping steps (a vertex moves by at most half a step per axis), and never less than
/// 1/32 pixel, the margin at the 8 bits of llvmpipe and current GPUs. A power of two, so
/// exact in any notation. Bits below GL's minimum of 4 count as 4.
double CoverMargin(int subPixelBits);

} // namespace layout
} // namespace darksheet
