// DarkSheet GL engine: the floor calibration (GPURenderSettings::CalibrateFloor). What the
// rasterizer allows on the machine it runs on, measured with the tile's own fragments (the
// same set-up records, camera and raster as the ray passes) through three bare passes,
// timed with the passes' GL timers:
//  - raster (floor_raster.frag): one integer atomic per coverage fragment, no ray;
//  - additive (floor_add.frag): the exact chord test and one atomic add per hit;
//  - insertion (floor_insert.frag): the chord test and both depths into K slots with
//    atomicMin, rejecting against the last slot first, lock free, no density, no grid;
// the additive floor's work again without the rasteriser, each record's pixels walked by a
// compute invocation (floor_walk.comp; timed on the CPU between glFinish calls, as llvmpipe
// runs a dispatch outside the time stamps of its deferred draws);
// and the set-up pre-pass alone (its dispatches without the draws, timed on the CPU between
// glFinish calls), which the depth-range
// pass always includes and every pass does when the tile needs several set-up batches.
// Each pass's fragments per second beside these rates says how far it is from the floor
// (darksheet-egl-render --calibrate-floor prints the table). Runs after the tile's resolve,
// in its k-buffer and grid buffers as scratch, so the frame's image and time are unchanged.
#pragma once

#include "EngineContext.h"
#include "EngineTypes.h"
#include "GL/GLTimers.h"
#include "PassFrame.h"

#include <string>

namespace darksheet
{

class RayBuffers;

class FloorCalibration
{
public:
  explicit FloorCalibration(EngineContext& context);
  /// The floor passes over the tile (after its resolve; the ray buffers bound as for
  /// the tet passes again). Adds to `stats` (resets it when `firstTile`). False with
  /// `error` when a floor program does not build.
  bool Run(const PassFrame& frame, const RayBuffers& rays, bool firstTile, GPUFrameStats& stats,
    std::string& error);
  void Release();

private:
  EngineContext& Context;
  PassTimers Timers;
  bool Created = false;
};

} // namespace darksheet
