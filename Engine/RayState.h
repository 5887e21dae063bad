// DarkSheet GL engine: what the ray passes of a frame drew from, so that a later frame
// that would draw the same can skip them. The depth-range and k-buffer passes leave each
// pixel's events, overflow grid and column in the ray buffers (Passes/RayBuffers.h); only
// the resolve reads the transfer function and the opaque depth. A tile whose key equals
// that of the previous frame's last tile (a transfer-function edit, or the same view drawn
// again) finds the buffers as that frame left them and runs the resolve alone: the whole
// frame when it is one tile. GL-free.
#pragma once

#include "Core/Render/Camera.h"
#include "EngineTypes.h"
#include "FramePlan.h"

#include <cstdint>

namespace darksheet
{

struct RayStateKey
{
  /// PhaseSpaceGLEngine's geometry version: bumped by every geometry setter and by the
  /// storage and index limits, which change how the geometry is drawn.
  std::uint64_t GeometryVersion = 0;
  Camera View;
  /// The whole image's size and the drawn region (off-axis frames draw part of it).
  int Width = 0, Height = 0;
  int RegionX = 0, RegionY = 0, RegionWidth = 0, RegionHeight = 0;
  Tile Pixels; ///< the tile
  /// The settings the tet passes read; the others (opaque depth, viewport, statistics,
  /// ColumnFromEvents, the budget beyond the tile it gives) are the resolve's or nobody's.
  int K = 0, GridSlices = 0;
  RayBrick Brick;
  bool RectangleCoverage = true, SetUpPrePass = true, DepthTestRejection = true;
  double LodPixelError = 0.0;
};

inline bool SameCamera(const Camera& a, const Camera& b)
{
  return a.Position == b.Position && a.FocalPoint == b.FocalPoint && a.ViewUp == b.ViewUp &&
    a.ViewAngleDegrees == b.ViewAngleDegrees && a.Parallel == b.Parallel &&
    a.ParallelScale == b.ParallelScale && a.WindowCenter == b.WindowCenter;
}

inline bool SameTile(const Tile& a, const Tile& b)
{
  return a.X == b.X && a.Y == b.Y && a.Width == b.Width && a.Height == b.Height &&
    a.BufferWidth == b.BufferWidth && a.BufferHeight == b.BufferHeight;
}

inline bool operator==(const RayStateKey& a, const RayStateKey& b)
{
  return a.GeometryVersion == b.GeometryVersion && SameCamera(a.View, b.View) &&
    a.Width == b.Width && a.Height == b.Height && a.RegionX == b.RegionX &&
    a.RegionY == b.RegionY && a.RegionWidth == b.RegionWidth && a.RegionHeight == b.RegionHeight &&
    SameTile(a.Pixels, b.Pixels) && a.K == b.K && a.GridSlices == b.GridSlices &&
    a.Brick.Enabled == b.Brick.Enabled && a.Brick.Min == b.Brick.Min &&
    a.Brick.Max == b.Brick.Max && a.RectangleCoverage == b.RectangleCoverage &&
    a.SetUpPrePass == b.SetUpPrePass && a.DepthTestRejection == b.DepthTestRejection &&
    a.LodPixelError == b.LodPixelError;
}

} // namespace darksheet
