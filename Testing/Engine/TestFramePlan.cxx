// The engine's frame plan without GL: bytes per pixel, tiles under the budget and the
// storage-buffer limit, the shaders' index limits, set-up batches, and the layout's
// shader defines.
#include "Core/Mesh/PhaseSpaceMesh.h"
#include "EngineLayout.h"
#include "FramePlan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

using namespace darksheet;

namespace
{

constexpr std::size_t MiB = 1024 * 1024;

TilePlanRequest Request(
  int width, int height, std::size_t budget, std::size_t blockLimit = 128 * MiB)
{
  TilePlanRequest r;
  r.Width = width;
  r.Height = height;
  r.K = 16;
  r.GridSlices = 64;
  r.SpinLock = true;
  r.Offscreen = true;
  r.FixedBytes = 3 * MiB;
  r.BudgetBytes = budget;
  r.BlockLimit = blockLimit;
  return r;
}

/// Every pixel of the image in exactly one tile.
void ExpectPartition(const std::vector<Tile>& tiles, int width, int height)
{
  std::vector<int> covered(static_cast<std::size_t>(width) * height, 0);
  for (const Tile& t : tiles)
  {
    ASSERT_GE(t.X, 0);
    ASSERT_GE(t.Y, 0);
    ASSERT_LE(t.X + t.Width, width);
    ASSERT_LE(t.Y + t.Height, height);
    EXPECT_LE(t.Width, t.BufferWidth);
    EXPECT_LE(t.Height, t.BufferHeight);
    for (int y = t.Y; y < t.Y + t.Height; ++y)
    {
      for (int x = t.X; x < t.X + t.Width; ++x)
      {
        ++covered[static_cast<std::size_t>(y) * width + x];
      }
    }
  }
  for (int c : covered)
  {
    ASSERT_EQ(c, 1);
  }
}

} // namespace

TEST(FramePlan, PixelBytesCountEveryBuffer)
{
  const std::size_t grid = 4 * (5 * 64 + 64 + 20);
  const std::size_t boundDepth = 4; // the k-buffer's depth attachment
  // The column target (RG32F: the column and the second draw's event count), the first
  // draw's event count, K events (the depth range has no target: it comes from the bins).
  EXPECT_EQ(PixelBytes(RenderMode::EmissionAbsorption, 16, 64, false, false),
    8 + 4 + 8 * 16 + grid + boundDepth);
  EXPECT_EQ(PixelBytes(RenderMode::EmissionAbsorption, 16, 64, true, true),
    8 + 4 + 8 * 16 + grid + boundDepth + 4 + 20);
  // Fewer slices than depth bins: the bins still take their 64 floats. Then the search
  // keys over the ends: (4^L - 4) / 3 for the least L with 4^L >= slices.
  EXPECT_EQ(layout::GridFloatsPerPixel(16), 5u * 16 + 64 + 4);
  EXPECT_EQ(layout::GridFloatsPerPixel(64), 5u * 64 + 64 + 20);
  EXPECT_EQ(layout::GridFloatsPerPixel(192), 5u * 192 + 192 + 84);
  EXPECT_EQ(layout::GridFloatsPerPixel(4), 5u * 4 + 64);
  EXPECT_EQ(layout::GridFloatsPerPixel(1), 8u + 64); // every part on a multiple of 4 floats
  EXPECT_EQ(layout::GridFloatsPerPixel(65), 328u + 68 + 84);
  for (int slices : { 1, 2, 3, 5, 63, 64, 65, 255, 256, 257, 512 })
  {
    EXPECT_EQ(layout::SliceMapOffset(slices) % 4, 0u) << slices;
    EXPECT_EQ(layout::GridFloatsPerPixel(slices) % 4, 0u) << slices;
    const int levels = layout::SliceFenceLevels(slices);
    EXPECT_GE(1 << (2 * levels), slices) << slices;
    EXPECT_TRUE(levels == 1 || (1 << (2 * levels - 2)) < slices) << slices;
  }
  // Column density: the R32F target and the parallel pass's 64-bit fixed-point sums.
  EXPECT_EQ(PixelBytes(RenderMode::ColumnDensity, 16, 64, true, true), 4u + 8u);
  EXPECT_EQ(LargestPixelBuffer(RenderMode::EmissionAbsorption, 16, 64), grid);
  EXPECT_EQ(LargestPixelBuffer(RenderMode::EmissionAbsorption, 1024, 4), 8u * 1024);
  EXPECT_EQ(LargestPixelBuffer(RenderMode::ColumnDensity, 16, 64), 8u);
}

TEST(FramePlan, WholeImageWhenItFits)
{
  std::vector<Tile> tiles;
  std::string error;
  ASSERT_TRUE(PlanTiles(Request(512, 384, 4096 * MiB, 4096 * MiB), tiles, error)) << error;
  ASSERT_EQ(tiles.size(), 1u);
  EXPECT_EQ(tiles[0].Width, 512);
  EXPECT_EQ(tiles[0].Height, 384);
}

TEST(FramePlan, BoundBlocksCountEveryStartedBlock)
{
  // 16 bytes of counters and 8 per started 8 x 8 block, emission-absorption only.
  EXPECT_EQ(BoundBlockBytes(RenderMode::EmissionAbsorption, 64, 64), 16u + 8u * 8 * 8);
  EXPECT_EQ(BoundBlockBytes(RenderMode::EmissionAbsorption, 65, 9), 16u + 8u * 9 * 2);
  EXPECT_EQ(BoundBlockBytes(RenderMode::EmissionAbsorption, 1, 1), 16u + 8u);
  EXPECT_EQ(BoundBlockBytes(RenderMode::EmissionAbsorption, 0, 5), 0u);
  EXPECT_EQ(BoundBlockBytes(RenderMode::ColumnDensity, 64, 64), 0u);
  EXPECT_EQ(TileBytes(RenderMode::EmissionAbsorption, 16, 64, true, false, 65, 9),
    65u * 9 * PixelBytes(RenderMode::EmissionAbsorption, 16, 64, true, false) + 16u + 8u * 9 * 2);
}

TEST(FramePlan, ARowOfTilesHoldsItsBoundBlocks)
{
  // A budget one byte short of a row with its bound blocks is too small (it holds the row's
  // per-pixel bytes); exactly that much plans 80 tiles of a row's pixels, each within it.
  TilePlanRequest r = Request(96, 80, 0);
  const std::size_t row = TileBytes(r.Mode, r.K, r.GridSlices, r.SpinLock, r.Offscreen, 96, 1);
  std::vector<Tile> tiles;
  std::string error;
  r.BudgetBytes = r.FixedBytes + row - 1;
  EXPECT_FALSE(PlanTiles(r, tiles, error));
  EXPECT_NE(error.find("one pixel row of 96 pixels"), std::string::npos) << error;
  r.BudgetBytes = r.FixedBytes + row;
  ASSERT_TRUE(PlanTiles(r, tiles, error)) << error;
  ExpectPartition(tiles, r.Width, r.Height);
  EXPECT_EQ(tiles.size(), 80u);
  for (const Tile& tile : tiles)
  {
    EXPECT_LE(r.FixedBytes +
        TileBytes(
          r.Mode, r.K, r.GridSlices, r.SpinLock, r.Offscreen, tile.BufferWidth, tile.BufferHeight),
      r.BudgetBytes);
  }
}

TEST(FramePlan, TilesPartitionTheImageAndFitTheBudget)
{
  for (const std::size_t budget : { 40 * MiB, 20 * MiB, 8 * MiB, 4 * MiB })
  {
    const TilePlanRequest r = Request(517, 389, budget);
    std::vector<Tile> tiles;
    std::string error;
    ASSERT_TRUE(PlanTiles(r, tiles, error)) << error;
    ExpectPartition(tiles, r.Width, r.Height);
    const std::size_t perPixel = PixelBytes(r.Mode, r.K, r.GridSlices, r.SpinLock, r.Offscreen);
    EXPECT_LE(r.FixedBytes +
        TileBytes(r.Mode, r.K, r.GridSlices, r.SpinLock, r.Offscreen, tiles[0].BufferWidth,
          tiles[0].BufferHeight),
      budget);
    // No plan can use fewer tiles than the pixels over what one tile holds.
    const std::size_t room = (budget - r.FixedBytes) / perPixel;
    const std::size_t pixels = static_cast<std::size_t>(r.Width) * r.Height;
    EXPECT_GE(tiles.size(), (pixels + room - 1) / room);
    EXPECT_GT(tiles.size(), 1u);
  }
}

TEST(FramePlan, StorageBufferLimitCapsATile)
{
  const TilePlanRequest r = Request(256, 256, 4096 * MiB, 8 * MiB);
  std::vector<Tile> tiles;
  std::string error;
  ASSERT_TRUE(PlanTiles(r, tiles, error)) << error;
  ExpectPartition(tiles, r.Width, r.Height);
  const std::size_t largest = LargestPixelBuffer(r.Mode, r.K, r.GridSlices);
  EXPECT_LE(
    static_cast<std::size_t>(tiles[0].BufferWidth) * tiles[0].BufferHeight * largest, r.BlockLimit);
  EXPECT_GT(tiles.size(), 1u);
}

TEST(FramePlan, TooSmallForOneRowSaysWhatToLower)
{
  std::vector<Tile> tiles;
  std::string error;
  EXPECT_FALSE(PlanTiles(Request(4096, 16, 3 * MiB + 1000), tiles, error));
  EXPECT_NE(error.find("MemoryBudgetBytes"), std::string::npos) << error;
  EXPECT_NE(error.find("one pixel row of 4096 pixels"), std::string::npos) << error;
  error.clear();
  EXPECT_FALSE(PlanTiles(Request(4096, 16, 4096 * MiB, 64 * 1024), tiles, error));
  EXPECT_NE(error.find("GL_MAX_SHADER_STORAGE_BLOCK_SIZE"), std::string::npos) << error;
}

TEST(FramePlan, IndexLimitsOfTheShaders)
{
  const std::uint64_t range = std::uint64_t(1) << 32;
  std::string error;
  // Pre-pass: 2^32 tets; geometry shader: 2^31 (signed first vertex); generic: 2^30.
  EXPECT_TRUE(IndicesFit(true, 1000, std::size_t(range), false, range, error));
  EXPECT_FALSE(IndicesFit(true, 1000, std::size_t(range) + 6, false, range, error));
  EXPECT_NE(error.find("set-up pre-pass"), std::string::npos) << error;
  EXPECT_TRUE(IndicesFit(true, 1000, std::size_t(range / 2), true, range, error));
  EXPECT_FALSE(IndicesFit(true, 1000, std::size_t(range / 2) + 1, true, range, error));
  EXPECT_NE(error.find("geometry shader"), std::string::npos) << error;
  EXPECT_TRUE(IndicesFit(false, 0, std::size_t(range / 4), false, range, error));
  EXPECT_FALSE(IndicesFit(false, 0, std::size_t(range / 4) + 1, false, range, error));
  EXPECT_NE(error.find("split the mesh"), std::string::npos) << error;
  EXPECT_FALSE(IndicesFit(true, range + 1, 6, false, range, error));
  EXPECT_NE(error.find("particles"), std::string::npos) << error;
  // The tests' scaled-down range follows the same rules.
  EXPECT_FALSE(IndicesFit(true, 100, 65, true, 128, error));
  EXPECT_TRUE(IndicesFit(true, 100, 64, true, 128, error));
}

TEST(FramePlan, SetUpBatchesAreWholeGroupsWithinTheLimits)
{
  const std::size_t group = layout::SetUpGroup;
  // A small mesh: one batch, rounded up to whole work groups.
  const std::size_t cells = 1000;
  EXPECT_EQ(SetUpBatchItems(TetsPerCell, TetsPerCell * cells, 128 * MiB),
    (cells + group - 1) / group * group);
  // A big one: at most MaxSetUpBatch tets, whole groups.
  const std::size_t big =
    SetUpBatchItems(TetsPerCell, TetsPerCell * (std::size_t(1) << 24), 4096 * MiB);
  EXPECT_EQ(big % group, 0u);
  EXPECT_LE(big * TetsPerCell, layout::MaxSetUpBatch);
  // A small storage-buffer limit: one batch's records fit it.
  const std::size_t limit = 2 * MiB;
  const std::size_t capped = SetUpBatchItems(1, std::size_t(1) << 24, limit);
  EXPECT_LE(capped * layout::SetUpRecordBytes, limit);
  std::size_t records = 0, commands = 0;
  SetUpBatchBytes(1, std::size_t(1) << 24, limit, records, commands);
  EXPECT_EQ(records, capped * layout::SetUpRecordBytes);
  EXPECT_EQ(commands, capped / group * layout::SetUpCommandBytes);
  EXPECT_TRUE(SetUpGroupFits(TetsPerCell, 128 * MiB));
  EXPECT_FALSE(SetUpGroupFits(TetsPerCell, TetsPerCell * group * layout::SetUpRecordBytes - 1));
}

TEST(FramePlan, ShaderDefinesCarryTheLayout)
{
  const std::string defines = layout::ShaderDefines();
  const auto has = [&defines](const std::string& line)
  { return defines.find(line + "\n") != std::string::npos; };
  EXPECT_TRUE(has("#define DS_HIST_BINS " + std::to_string(overflow::DepthBins)));
  EXPECT_TRUE(has("#define DS_SLICE_FLOATS " + std::to_string(overflow::FloatsPerSlice)));
  EXPECT_TRUE(has("#define DS_SETUP_GROUP " + std::to_string(layout::SetUpGroup)));
  EXPECT_TRUE(has("#define DS_TETS_PER_CELL " + std::to_string(TetsPerCell)));
  EXPECT_TRUE(has("#define DS_BINDING_GRID " + std::to_string(layout::BindingGrid)));
  EXPECT_TRUE(has("#define DS_BINDING_DRAW_LIST " + std::to_string(layout::BindingConnectivity)));
  EXPECT_TRUE(
    has("#define DS_BINDING_POSITIONS_3 " + std::to_string(layout::BindingPositionParts + 2)));
  EXPECT_TRUE(has("#define DS_PASS_COLUMN_PARALLEL 3"));
  // The state guard saves every indexed binding the engine uses.
  EXPECT_EQ(layout::SavedBindings, static_cast<int>(layout::BindingPositionParts + 3));
}

// The coverage polygons' margin (tetsetup.glsl, DS_COVER_MARGIN): eight steps of the
// rasteriser's sub-pixel snapping, never below 1/32 pixel, GL's minimum of 4 bits for less.
TEST(EngineLayout, CoverMarginFollowsTheSubPixelBits)
{
  EXPECT_EQ(layout::CoverMargin(8), 1.0 / 32.0); // llvmpipe, current GPUs
  EXPECT_EQ(layout::CoverMargin(12), 1.0 / 32.0);
  EXPECT_EQ(layout::CoverMargin(6), 1.0 / 8.0);
  EXPECT_EQ(layout::CoverMargin(4), 1.0 / 2.0);
  EXPECT_EQ(layout::CoverMargin(0), 1.0 / 2.0);
  for (int bits = 0; bits <= 16; ++bits)
  {
    // Eight steps of 2^-bits at least, so half a step's snap per axis stays far inside.
    EXPECT_GE(layout::CoverMargin(bits), std::ldexp(8.0, -std::max(bits, 4)));
  }
}
