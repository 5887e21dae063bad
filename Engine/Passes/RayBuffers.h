// DarkSheet GL engine: the per-pixel state the ray passes share (emission-absorption):
// the column, the event counts and the k-buffer (k-buffer pass -> resolve), the overflow
// grid (depth bins and counts, whose bins also give the depth range, slab ends, slices: all
// four passes), the bound blocks (slab ends -> the k-buffer pass's split of its records
// between its two draws), the spin-lock image; and the framebuffer the tet passes draw
// into, the raster, whose depth buffer holds the k-buffer's rejection bounds and whose
// colour attachment is the column target (drawn only by the k-buffer pass). Sized for a
// tile's buffer size; kept between frames of the same size.
//
// The column is a render target, not a storage buffer: the tets' fragments reach it
// through additive blending, which the rasteriser applies in primitive order, so the
// column sums in the same order on any GL, and llvmpipe blends a whole vector of fragments
// at once where it runs a storage-buffer atomic lane by lane.
#pragma once

#include "EngineContext.h"
#include "FramePlan.h"

#include <cstddef>
#include <string>

namespace darksheet
{

struct EventCounts
{
  std::size_t Fragments = 0;  ///< tet chords (2 events each)
  std::size_t Overflowed = 0; ///< events past K
  std::size_t Worst = 0;      ///< most events of a pixel
};

class RayBuffers
{
public:
  explicit RayBuffers(EngineContext& context);

  /// (Re)allocates for a width x height buffer tile, K events and `slices` grid slices.
  bool Ensure(int width, int height, int k, int slices, std::string& error);
  void Release();
  std::size_t Bytes() const;
  bool Allocated() const { return static_cast<bool>(this->Counts); }

  /// Column target, counts and grid to 0, k-buffer slots to (+inf, 0) (empty; the lock image is
  /// left free by every frame). Keeps the draw framebuffer binding.
  void Clear() const;
  /// Binds the buffers (and the lock image) for the tet passes and the raster as the draw
  /// framebuffer.
  void BindForTetPasses() const;
  /// Turns the raster's column attachment on (the k-buffer pass) or off (every other pass
  /// that draws into the raster: their fragments must not reach it).
  void DrawColumn(bool on) const;
  /// The column target, sum(rho * chord) per pixel, for the resolve.
  GLuint ColumnTexture() const { return this->Column.Name(); }
  /// Binds what the resolve reads.
  void BindForResolve() const;
  /// The floor calibration's scratch, once the tile is resolved: the k-buffer's words to
  /// all ones (empty slots), the grid's to 0 (counters).
  void ClearFloorScratch() const;
  /// Reads back the floor calibration's counters (a stall): raster and hit fragments.
  void ReadFloorCounters(const Tile& tile, std::size_t& raster, std::size_t& hits) const;
  /// The buffers are allocated for exactly this raster, K and slices (Ensure would keep
  /// them and their contents).
  bool Holds(int width, int height, int k, int slices) const
  {
    return this->Allocated() && this->Width == width && this->Height == height && this->K == k &&
      this->Slices == slices;
  }
  /// Reads the tile's event counts back (a stall) and sums them: the first k-buffer draw's
  /// in the counts buffer, the second's in the column target's second channel.
  EventCounts CountEvents(const Tile& tile, int k) const;
  /// Reads back (a stall) the tile's records per draw class of the k-buffer pass's sort
  /// (drawsplit.comp; by layout::DrawClass).
  void CountRecordClasses(std::size_t counts[3]) const;

private:
  EngineContext& Context;
  int Width = 0, Height = 0, K = 0, Slices = 0;
  GLBuffer Counts, Events, Grid;
  /// Per block of layout::BoundBlockPixels squared pixels of the tile, the least and
  /// greatest rejection bound as window depths (slabends.frag), for drawsplit.comp.
  GLBuffer BoundBlocks;
  GLTexture Column;
  GLTexture Lock;
  GLTexture BoundDepth;
  GLFramebuffer Raster;
};

} // namespace darksheet
