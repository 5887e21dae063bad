// DarkSheet GL engine: the frame plan, GL-free: bytes per pixel and held whatever the
// image, tiles under the memory budget and the storage-buffer limit, the shaders' 32-bit
// index limits and the set-up pre-pass's batches. Unit-tested without GL
// (Testing/Engine/TestFramePlan.cxx).
#pragma once

#include "Core/Render/RenderTypes.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace darksheet
{

/// A rectangle of whole pixels of the image (the whole image when not tiling).
struct Tile
{
  int X = 0;
  int Y = 0;
  int Width = 0;
  int Height = 0;
  /// Size the buffers and targets are allocated for: the frame's largest tile, so that the
  /// smaller edge tiles reuse them (indexed with the tile's own width).
  int BufferWidth = 0;
  int BufferHeight = 0;

  std::size_t Pixels() const { return static_cast<std::size_t>(this->Width) * this->Height; }
};

/// Bytes per pixel of a frame's buffers and targets: column mode its R32F target;
/// emission-absorption the depth range, counts, k-buffer, grid, the spin lock where there
/// is no interlock, and the offscreen image's targets.
std::size_t PixelBytes(RenderMode mode, int k, int gridSlices, bool spinLock, bool offscreen);
/// Bytes of the rejection bounds' block map of a width x height tile (emission-absorption:
/// its counters and 8 bytes per started block of layout::BoundBlockPixels squared; 0 in
/// column mode).
std::size_t BoundBlockBytes(RenderMode mode, int width, int height);
/// Bytes of a width x height tile's buffers and targets: PixelBytes per pixel and the
/// bound blocks.
std::size_t TileBytes(
  RenderMode mode, int k, int gridSlices, bool spinLock, bool offscreen, int width, int height);
/// Bytes per pixel of the largest per-pixel storage buffer (k-buffer or grid; 0 in column
/// mode), which GL_MAX_SHADER_STORAGE_BLOCK_SIZE caps.
std::size_t LargestPixelBuffer(RenderMode mode, int k, int gridSlices);

struct TilePlanRequest
{
  int Width = 0;
  int Height = 0;
  RenderMode Mode = RenderMode::EmissionAbsorption;
  int K = 16;
  int GridSlices = 64;
  bool SpinLock = true;
  bool Offscreen = false;
  std::size_t FixedBytes = 0;  ///< held whatever the image size (geometry, tables, set-up)
  std::size_t BudgetBytes = 0; ///< GPURenderSettings::MemoryBudgetBytes
  std::size_t BlockLimit = 0;  ///< largest storage buffer
};

/// The whole image if it fits the budget and the storage-buffer limit; else the fewest
/// tiles of equal size (the last row and column smaller) whose buffers fit, nearest to
/// square among those (fewer tets straddle tile edges). Tiles are at least one pixel row
/// wide (W x 1), so that rows are never split across tiles when a row is all that fits.
/// False with `error` saying what to lower when one row does not fit.
bool PlanTiles(const TilePlanRequest& request, std::vector<Tile>& tiles, std::string& error);

/// The shaders index tets and particles with 32-bit unsigned arithmetic (`range` = 2^32,
/// smaller in tests): tetsetup.glsl's 6 * cell and 4 * tet, the particle index, and the
/// geometry-shader path's signed first vertex. False with `error` naming both numbers.
bool IndicesFit(bool lagrangian, std::uint64_t particles, std::size_t tets, bool geometryShader,
  std::uint64_t range, std::string& error);

/// Set-up pre-pass batches. An item is a Lagrangian cell (TetsPerCell tets) or a tet.
/// Items per batch: the whole mesh rounded up to work groups, at most MaxSetUpBatch tets
/// and what one storage buffer of records may hold.
std::size_t SetUpBatchItems(
  std::size_t tetsPerItem, std::size_t numberOfTets, std::size_t blockLimit);
/// Bytes of one batch's records and of its draw commands.
void SetUpBatchBytes(std::size_t tetsPerItem, std::size_t numberOfTets, std::size_t blockLimit,
  std::size_t& records, std::size_t& commands);
/// One work group's records fit a storage buffer (only an artificially small limit says no).
bool SetUpGroupFits(std::size_t tetsPerItem, std::size_t blockLimit);

} // namespace darksheet
