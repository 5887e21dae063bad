// The floor calibration (GPURenderSettings::CalibrateFloor, Engine/Passes/FloorCalibration.h)
// must time the frame's own fragments and leave the frame alone: its additive floor counts
// exactly the k-buffer's chords (the same records, camera and raster), and so does the
// compute walk of the same records (floor_walk.comp, no rasteriser), its raster floor at
// least as many coverage fragments (and not many more), every floor pass is timed, and the
// image is bit-identical to the same frame without it, untiled and in tiles (the set-up
// pre-pass is timed alone too; a tiled frame's time leaves the calibration out).
#include "GLTestUtilities.h"

#include <epoxy/gl.h>

using namespace dstest;

namespace
{

void ExpectCalibrationOfFrame(PhaseSpaceGLEngine& engine, GPURenderSettings s, const char* what)
{
  s.CalibrateFloor = false;
  const Image plain = RenderImage(engine, s);
  const GPUFrameStats plainStats = engine.GetLastFrameStats();
  for (double ms : plainStats.FloorMilliSeconds)
  {
    EXPECT_EQ(ms, -1.0) << what << ": no calibration asked for";
  }
  EXPECT_EQ(plainStats.SetUpMilliSeconds, -1.0) << what;
  EXPECT_EQ(plainStats.FloorWalkMilliSeconds, -1.0) << what;
  s.CalibrateFloor = true;
  const Image calibrated = RenderImage(engine, s);
  const GPUFrameStats& stats = engine.GetLastFrameStats();
  std::printf("%-24s tiles %d, chords %zu, hits counted %zu (walk %zu), coverage fragments %zu, "
              "floor ms %.2f %.2f %.2f, walk %.2f\n",
    what, stats.Tiles, stats.FragmentsTotal, stats.FloorHitFragments, stats.FloorWalkHits,
    stats.FloorRasterFragments, stats.FloorMilliSeconds[0], stats.FloorMilliSeconds[1],
    stats.FloorMilliSeconds[2], stats.FloorWalkMilliSeconds);
  EXPECT_TRUE(Identical(calibrated, plain)) << what;
  EXPECT_GT(stats.FragmentsTotal, 0u) << what;
  EXPECT_EQ(stats.FragmentsTotal, plainStats.FragmentsTotal) << what;
  EXPECT_EQ(stats.FloorHitFragments, stats.FragmentsTotal) << what;
  EXPECT_EQ(stats.FloorWalkHits, stats.FragmentsTotal) << what << ": the walk's chords";
  EXPECT_GE(stats.FloorRasterFragments, stats.FragmentsTotal) << what;
  // The coverage polygons (tetsetup.glsl, CoveragePolygon) hug the tets: here 1.18
  // fragments per chord; bounding rectangles took 2.27 at 64^3 and 512^2.
  EXPECT_LE(stats.FloorRasterFragments, 1.3 * stats.FragmentsTotal) << what;
  if (stats.Tiles > 1)
  {
    EXPECT_EQ(stats.MilliSeconds,
      stats.PassMilliSeconds[0] + stats.PassMilliSeconds[1] + stats.PassMilliSeconds[2])
      << what << ": a tiled frame's time without the calibration of its tiles";
  }
  for (double ms : stats.FloorMilliSeconds)
  {
    EXPECT_GE(ms, 0.0) << what;
  }
  EXPECT_GE(stats.SetUpMilliSeconds, 0.0) << what;
  EXPECT_GE(stats.FloorWalkMilliSeconds, 0.0) << what;
  EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR)) << what;
}

} // namespace

TEST(GLFloorCalibration, CountsTheFramesChordsAndLeavesTheImage)
{
  auto engine = MakeEngine();
  const Snapshot& snap = LoadSnapshot(3);
  SetLagrangian(*engine, snap);
  engine->SetTransferFunction(DefaultTransferFunction(snap.MeanDensity, snap.Box / 32));
  const glm::dvec3 centre(0.5 * snap.Box);
  engine->SetCamera(MakeCamera(centre, { 1.7, 1.2, 1.4 }, 2.6 * snap.Box, false, 0.0, 30.0));
  GPURenderSettings s = Settings(64, 48, RenderMode::EmissionAbsorption, 4, 16);
  ExpectCalibrationOfFrame(*engine, s, "untiled, K = 4");
  // A budget that forces tiles: the floors add up over them.
  s.MemoryBudgetBytes = engine->EstimateBytes(s, true) - 64 * 48 * 200;
  ExpectCalibrationOfFrame(*engine, s, "tiled, K = 4");
  EXPECT_GT(engine->GetLastFrameStats().Tiles, 1);
  engine->ReleaseGraphicsResources();
}
