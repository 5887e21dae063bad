// DarkSheet GL engine: see FloorCalibration.h.
#include "FloorCalibration.h"

#include "GL/GLStateGuard.h"
#include "GL/ShaderLibrary.h"
#include "RayBuffers.h"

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
  double milliSeconds[3] = { stats.FloorMilliSeconds[0], stats.FloorMilliSeconds[1],
    stats.FloorMilliSeconds[2] };
  this->Timers.Accumulate(firstTile, milliSeconds);
  std::size_t raster = 0, hits = 0;
  rays.ReadFloorCounters(frame.Area, raster, hits);
  for (int pass = 0; pass < 3; ++pass)
  {
    stats.FloorMilliSeconds[pass] = milliSeconds[pass];
  }
  stats.FloorRasterFragments = (firstTile ? 0 : stats.FloorRasterFragments) + raster;
  stats.FloorHitFragments = (firstTile ? 0 : stats.FloorHitFragments) + hits;
  return true;
}

} // namespace darksheet
