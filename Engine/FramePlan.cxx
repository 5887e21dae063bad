// DarkSheet GL engine: see FramePlan.h.
#include "FramePlan.h"

#include "EngineLayout.h"
#include "Messages.h"

#include <algorithm>
#include <sstream>

namespace darksheet
{
std::size_t PixelBytes(RenderMode mode, int k, int gridSlices, bool spinLock, bool offscreen)
{
  if (mode != RenderMode::EmissionAbsorption)
  {
    return layout::ColumnBytesPerPixel;
  }
  return layout::RayColumnBytesPerPixel + layout::CountBytesPerPixel +
    layout::EventBytes * static_cast<std::size_t>(std::max(k, 0)) +
    4 * layout::GridFloatsPerPixel(gridSlices) + layout::BoundDepthBytesPerPixel +
    (spinLock ? layout::LockBytesPerPixel : 0) + (offscreen ? layout::OffscreenBytesPerPixel : 0);
}

std::size_t BoundBlockBytes(RenderMode mode, int width, int height)
{
  if (mode != RenderMode::EmissionAbsorption || width <= 0 || height <= 0)
  {
    return 0;
  }
  const std::size_t block = layout::BoundBlockPixels;
  return 4 * layout::BoundBlockCounterWords +
    layout::BoundBlockBytes * ((static_cast<std::size_t>(width) + block - 1) / block) *
    ((static_cast<std::size_t>(height) + block - 1) / block);
}

std::size_t TileBytes(
  RenderMode mode, int k, int gridSlices, bool spinLock, bool offscreen, int width, int height)
{
  const std::size_t pixels =
    static_cast<std::size_t>(std::max(width, 0)) * static_cast<std::size_t>(std::max(height, 0));
  return pixels * PixelBytes(mode, k, gridSlices, spinLock, offscreen) +
    BoundBlockBytes(mode, width, height);
}

std::size_t LargestPixelBuffer(RenderMode mode, int k, int gridSlices)
{
  if (mode != RenderMode::EmissionAbsorption)
  {
    return layout::ColumnSumBytesPerPixel; // the parallel column pass's sums
  }
  return std::max(layout::EventBytes * static_cast<std::size_t>(std::max(k, 0)),
    4 * layout::GridFloatsPerPixel(gridSlices));
}

bool PlanTiles(const TilePlanRequest& request, std::vector<Tile>& tiles, std::string& error)
{
  const int width = request.Width, height = request.Height;
  const std::size_t fixed = request.FixedBytes;
  const std::size_t perPixel =
    PixelBytes(request.Mode, request.K, request.GridSlices, request.SpinLock, request.Offscreen);
  const std::size_t budget = request.BudgetBytes;
  tiles.clear();
  const std::size_t pixels = static_cast<std::size_t>(width) * height;
  // Each per-pixel storage buffer must also fit GL_MAX_SHADER_STORAGE_BLOCK_SIZE (128 MiB on
  // llvmpipe, 2 GiB or more on discrete GPUs): its largest per-pixel share caps a tile.
  const std::size_t largestBuffer = LargestPixelBuffer(request.Mode, request.K, request.GridSlices);
  const std::size_t blockLimit = request.BlockLimit;
  const std::size_t blockPixels =
    blockLimit > 0 && largestBuffer > 0 ? blockLimit / largestBuffer : pixels;
  const auto tileBytes = [&request](int w, int h)
  {
    return TileBytes(
      request.Mode, request.K, request.GridSlices, request.SpinLock, request.Offscreen, w, h);
  };
  if (fixed + tileBytes(width, height) <= budget && pixels <= blockPixels)
  {
    tiles.push_back({ 0, 0, width, height, width, height });
    return true;
  }
  if (blockPixels < static_cast<std::size_t>(width))
  {
    std::ostringstream s;
    s << "PhaseSpaceGLEngine: one pixel row of " << width << " pixels needs a "
      << MiB(width * largestBuffer) << " storage buffer (" << largestBuffer
      << " B per pixel at K = " << request.K << ", GridSlices = " << request.GridSlices
      << "), over GL_MAX_SHADER_STORAGE_BLOCK_SIZE (" << MiB(blockLimit)
      << "); lower K, GridSlices or the width";
    error = s.str();
    return false;
  }
  const std::size_t room = std::min(budget > fixed ? (budget - fixed) / perPixel : 0, blockPixels);
  const auto tooSmall = [&]()
  {
    std::ostringstream s;
    s << "PhaseSpaceGLEngine: GPURenderSettings::MemoryBudgetBytes (" << MiB(budget)
      << ") is too small: the geometry and transfer function take " << MiB(fixed)
      << " and one pixel row of " << width << " pixels needs " << MiB(tileBytes(width, 1)) << " ("
      << perPixel << " B per pixel at K = " << request.K << ", GridSlices = " << request.GridSlices
      << "); raise the budget or lower K, GridSlices or the width";
    error = s.str();
    return false;
  };
  if (room < static_cast<std::size_t>(width) || fixed + tileBytes(width, 1) > budget)
  {
    return tooSmall();
  }
  int bestColumns = 1, bestRows = height;
  std::size_t bestCount = static_cast<std::size_t>(-1);
  double bestAspect = 0.0;
  for (int columns = 1; columns <= width; ++columns)
  {
    const int tileWidth = (width + columns - 1) / columns;
    int tileHeight = static_cast<int>(std::min<std::size_t>(room / tileWidth, height));
    // `room` counts the per-pixel bytes alone: the tile's bound blocks may make it a row
    // shorter (one row always fits: checked above).
    while (tileHeight >= 1 && fixed + tileBytes(tileWidth, tileHeight) > budget)
    {
      --tileHeight;
    }
    if (tileHeight < 1 || (columns > 1 && tileHeight >= height))
    {
      continue; // too narrow, or a single row of tiles needs no more columns
    }
    const int rows = (height + tileHeight - 1) / tileHeight;
    const std::size_t count = static_cast<std::size_t>(columns) * rows;
    const double aspect =
      static_cast<double>(std::min(tileWidth, tileHeight)) / std::max(tileWidth, tileHeight);
    if (count < bestCount || (count == bestCount && aspect > bestAspect))
    {
      bestCount = count;
      bestColumns = columns;
      bestRows = rows;
      bestAspect = aspect;
    }
  }
  const int tileWidth = (width + bestColumns - 1) / bestColumns;
  const int tileHeight = (height + bestRows - 1) / bestRows;
  for (int y = 0; y < height; y += tileHeight)
  {
    for (int x = 0; x < width; x += tileWidth)
    {
      tiles.push_back({ x, y, std::min(tileWidth, width - x), std::min(tileHeight, height - y),
        tileWidth, tileHeight });
    }
  }
  return true;
}

bool IndicesFit(bool lagrangian, std::uint64_t particles, std::size_t tets, bool geometryShader,
  std::uint64_t range, std::string& error)
{
  const std::uint64_t tetLimit = !lagrangian ? range / 4 : geometryShader ? range / 2 : range;
  std::ostringstream message;
  if (lagrangian && particles > range)
  {
    message << "PhaseSpaceGLEngine: " << particles << " particles are more than the " << range
            << " the GPU's 32-bit particle indices address";
  }
  else if (static_cast<std::uint64_t>(tets) > tetLimit)
  {
    message << "PhaseSpaceGLEngine: the frame draws " << tets << " tets, more than the " << tetLimit
            << " that "
            << (!lagrangian         ? "a generic mesh's 32-bit connectivity indices"
                   : geometryShader ? "the geometry shader's 32-bit (signed) vertex ids"
                                    : "the set-up pre-pass's 32-bit tet indices")
            << " address; "
            << (lagrangian ? "a level of detail (LodPixelError > 0) draws fewer"
                           : "split the mesh");
  }
  else
  {
    return true;
  }
  error = message.str();
  return false;
}

std::size_t SetUpBatchItems(
  std::size_t tetsPerItem, std::size_t numberOfTets, std::size_t blockLimit)
{
  const std::size_t group = layout::SetUpGroup;
  const std::size_t limit = std::min(layout::MaxSetUpBatch, blockLimit / layout::SetUpRecordBytes);
  const std::size_t cap = std::max<std::size_t>(1, limit / (tetsPerItem * group)) * group;
  const std::size_t items = numberOfTets / tetsPerItem;
  const std::size_t whole = std::max<std::size_t>(1, (items + group - 1) / group) * group;
  return std::min(cap, whole);
}

void SetUpBatchBytes(std::size_t tetsPerItem, std::size_t numberOfTets, std::size_t blockLimit,
  std::size_t& records, std::size_t& commands)
{
  const std::size_t items = SetUpBatchItems(tetsPerItem, numberOfTets, blockLimit);
  records = items * tetsPerItem * layout::SetUpRecordBytes;
  commands = items / layout::SetUpGroup * layout::SetUpCommandBytes;
}

bool SetUpGroupFits(std::size_t tetsPerItem, std::size_t blockLimit)
{
  return tetsPerItem * layout::SetUpGroup * layout::SetUpRecordBytes <= blockLimit;
}

} // namespace darksheet
