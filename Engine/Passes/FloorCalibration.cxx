// DarkSheet GL engine: see FloorCalibration.h.
#include "FloorCalibration.h"

#include "GL/GLStateGuard.h"
#include "GL/ShaderLibrary.h"
#include "RayBuffers.h"

#include <chrono>

namespace darksheet
{

FloorCalibration::FloorCalibration(EngineContext& context)
  : Context(context)
{
}

void FloorCalibration::Release()
{
  if (this->Created)
  {
    this->Timers.Release();
    this->Created = false;
  }
}

bool FloorCalibration::Run(const PassFrame& frame, const RayBuffers& rays, bool firstTile,
  GPUFrameStats& stats, std::string& error)
{
  const ProgramKind kinds[3] = { ProgramKind::QuadFloorRaster, ProgramKind::QuadFloorAdd,
    ProgramKind::QuadFloorInsert };
  for (ProgramKind kind : kinds)
  {
    if (!this->Context.Shaders.Ensure(kind, MeshKind::Generic, error))
    {
      return false;
    }
  }
  if (!this->Context.Shaders.Ensure(ProgramKind::FloorWalk, MeshKind::Generic, error))
  {
    return false;
  }
  if (!this->Created)
  {
    this->Timers.Create();
    this->Created = true;
  }
  // The resolve has read the k-buffer and grid; they become the floor passes' scratch.
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
  rays.ClearFloorScratch();
  SetPassState();
  rays.BindForTetPasses();
  glViewport(0, 0, frame.Area.Width, frame.Area.Height);
  this->Timers.Mark(0);
  for (int pass = 0; pass < 3; ++pass)
  {
    const ShaderProgram& program = this->Context.Shaders.Get(kinds[pass]);
    program.Use();
    SetTetPassUniforms(program, frame);
    frame.Rasterizer.DrawRecordsWith(program, frame.Draw, frame.Camera, frame.Area, true);
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    this->Timers.Mark(pass + 1);
  }
  // The set-up pre-pass alone, as every pass of a tile with several batches runs it (the
  // depth-range pass always): the records end as they were.
  // Timed on the CPU between two glFinish: llvmpipe runs a dispatch at once, outside the
  // time stamps of its deferred draws.
  glFinish();
  const auto start = std::chrono::steady_clock::now();
  frame.Rasterizer.SetUpOnly(frame.Draw, frame.Camera, frame.Area);
  glFinish();
  const double setUpMs =
    std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  double milliSeconds[3] = { stats.FloorMilliSeconds[0], stats.FloorMilliSeconds[1],
    stats.FloorMilliSeconds[2] };
  this->Timers.Accumulate(firstTile, milliSeconds);
  stats.SetUpMilliSeconds = (firstTile ? 0.0 : stats.SetUpMilliSeconds) + setUpMs;
  std::size_t raster = 0, hits = 0;
  rays.ReadFloorCounters(frame.Area, raster, hits);
  // The compute walk, timed on the CPU like the set-up (a dispatch), into cleared scratch.
  rays.ClearFloorScratch();
  const ShaderProgram& walk = this->Context.Shaders.Get(ProgramKind::FloorWalk);
  walk.Use();
  SetTetPassUniforms(walk, frame);
  glFinish();
  const auto walkStart = std::chrono::steady_clock::now();
  frame.Rasterizer.WalkRecordsWith(walk, frame.Draw, frame.Camera, frame.Area, true);
  glFinish();
  const double walkMs =
    std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - walkStart).count();
  std::size_t walkCoverage = 0, walkHits = 0;
  rays.ReadFloorCounters(frame.Area, walkCoverage, walkHits);
  stats.FloorWalkMilliSeconds = (firstTile ? 0.0 : stats.FloorWalkMilliSeconds) + walkMs;
  stats.FloorWalkHits = (firstTile ? 0 : stats.FloorWalkHits) + walkHits;
  for (int pass = 0; pass < 3; ++pass)
  {
    stats.FloorMilliSeconds[pass] = milliSeconds[pass];
  }
  stats.FloorRasterFragments = (firstTile ? 0 : stats.FloorRasterFragments) + raster;
  stats.FloorHitFragments = (firstTile ? 0 : stats.FloorHitFragments) + hits;
  return true;
}

} // namespace darksheet
