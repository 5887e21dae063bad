// DarkSheet GL engine: the per-pixel state the ray passes share (emission-absorption):
// the depth range (depth-range pass -> slab ends), the event counts and the k-buffer
// (k-buffer pass -> resolve), the overflow grid (depth bins, slab ends, slices: all four
// passes), the spin-lock image, and the raster framebuffer the tet passes draw into, whose
// only attachment is the depth buffer of the k-buffer's rejection bounds. Sized for a
// tile's buffer size; kept between frames of the same size.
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
  bool Allocated() const { return static_cast<bool>(this->Range); }

  /// Depth range to (+inf, 0), counts and grid to 0, k-buffer slots to (+inf, 0) (empty;
  /// the lock image is left free by
  /// every frame).
  void Clear() const;
  /// Binds the buffers (and the lock image) for the tet passes and the raster as the draw
  /// framebuffer.
  void BindForTetPasses() const;
  /// Binds what the resolve reads.
  void BindForResolve() const;
  /// The floor calibration's scratch, once the tile is resolved: the k-buffer's words to
  /// all ones (empty slots), the grid's to 0 (counters).
  void ClearFloorScratch() const;
  /// Reads back the floor calibration's counters (a stall): raster and hit fragments.
  void ReadFloorCounters(const Tile& tile, std::size_t& raster, std::size_t& hits) const;
  /// Reads the tile's counts back (a stall) and sums them.
  EventCounts CountEvents(const Tile& tile, int k) const;

private:
  EngineContext& Context;
  int Width = 0, Height = 0, K = 0, Slices = 0;
  GLBuffer Range, Counts, Events, Grid;
  GLTexture Lock;
  GLTexture BoundDepth;
  GLFramebuffer Raster;
};

} // namespace darksheet
