// Frames that run the resolve alone (Engine/RayState.h): after a transfer-function edit the
// engine reuses the previous frame's k-buffer, grid and column, and the image is the one a
// fresh engine draws with the new transfer function, bit for bit. Anything the ray passes
// read (camera, geometry, K, slices, LOD, tiles) makes the next frame a full one.
#include "GLTestUtilities.h"

using namespace dstest;
using namespace darksheet;

namespace
{

constexpr int W = 80, H = 60;

TransferFunction Edited(TransferFunction tf)
{
  // A different colour ramp and opacity scale: every pixel's colour changes.
  for (glm::vec3& color : tf.Colors)
  {
    color = glm::vec3(color.z, color.x, color.y);
  }
  for (float& opacity : tf.Opacities)
  {
    opacity = std::min(1.0f, 1.7f * opacity);
  }
  return tf;
}

struct Scene
{
  const Snapshot& Data = LoadSnapshot(2);
  Camera View;
  TransferFunction First, Second;
};

Scene MakeScene(PhaseSpaceGLEngine& engine)
{
  Scene scene;
  scene.View = ShowSnapshot(engine, scene.Data, glm::dvec3(0.4, -0.3, -1.0), 1.7);
  scene.First = DefaultTransferFunction(scene.Data.MeanDensity, scene.Data.Box / 32);
  scene.Second = Edited(scene.First);
  return scene;
}

/// The test helper's settings with ReuseRayPasses back on (its default), every tile
/// submitting every tet (no culling of the grid's nodes per tile: the tiled test counts a
/// tile resolved alone as one tile's share of the submitted tets).
GPURenderSettings Reusing(int w, int h, RenderMode mode, int k)
{
  GPURenderSettings s = Settings(w, h, mode, k);
  s.ReuseRayPasses = true;
  s.CullFullResolutionPerTile = false;
  return s;
}

Image Draw(PhaseSpaceGLEngine& engine, const GPURenderSettings& s, bool expectResolveOnly)
{
  const Image image = RenderImage(engine, s);
  EXPECT_EQ(engine.GetLastFrameStats().ResolveOnly(), expectResolveOnly);
  return image;
}

} // namespace

TEST(GLResolveOnly, ATransferFunctionEditRunsTheResolveAloneAndDrawsTheFreshImage)
{
  auto engine = MakeEngine();
  const Scene scene = MakeScene(*engine);
  const GPURenderSettings s = Reusing(W, H, RenderMode::EmissionAbsorption, 8);
  const Image first = Draw(*engine, s, false);
  const GPUFrameStats full = engine->GetLastFrameStats();
  EXPECT_GT(full.EventsOverflowed, 0u); // the grid is in use, so it too is reused
  engine->SetTransferFunction(scene.Second);
  const Image edited = Draw(*engine, s, true);
  const GPUFrameStats reused = engine->GetLastFrameStats();
  EXPECT_EQ(reused.EventsOverflowed, full.EventsOverflowed);
  EXPECT_EQ(reused.FragmentsTotal, full.FragmentsTotal);
  EXPECT_LT(reused.PassMilliSeconds[1], 0.25 * full.PassMilliSeconds[1] + 1.0);
  EXPECT_FALSE(Identical(first, edited)); // the edit shows

  auto fresh = MakeEngine();
  MakeScene(*fresh);
  fresh->SetTransferFunction(scene.Second);
  const Image reference = Draw(*fresh, s, false);
  EXPECT_TRUE(Identical(edited, reference));
  // Back to the first transfer function: the first image again.
  engine->SetTransferFunction(scene.First);
  EXPECT_TRUE(Identical(Draw(*engine, s, true), first));
  // Settings only the resolve reads keep the rays.
  GPURenderSettings fromEvents = s;
  fromEvents.ColumnFromEvents = true;
  fromEvents.CollectStatistics = true;
  Draw(*engine, fromEvents, true);
  // Turned off, the same frame runs every pass.
  GPURenderSettings off = s;
  off.ReuseRayPasses = false;
  EXPECT_TRUE(Identical(Draw(*engine, off, false), first));
  fresh->ReleaseGraphicsResources();
  engine->ReleaseGraphicsResources();
}

TEST(GLResolveOnly, WhatTheRayPassesReadMakesAFullFrame)
{
  auto engine = MakeEngine();
  const Scene scene = MakeScene(*engine);
  const GPURenderSettings s = Reusing(W, H, RenderMode::EmissionAbsorption, 8);
  const Image first = Draw(*engine, s, false);
  Draw(*engine, s, true);
  // The camera.
  Camera moved = scene.View;
  moved.Position += glm::dvec3(0.01 * scene.Data.Box, 0.0, 0.0);
  engine->SetCamera(moved);
  Draw(*engine, s, false);
  engine->SetCamera(scene.View);
  EXPECT_TRUE(Identical(Draw(*engine, s, false), first));
  // K, slices, the depth-test split, the image size.
  GPURenderSettings other = s;
  other.K = 4;
  Draw(*engine, other, false);
  Draw(*engine, s, false);
  other = s;
  other.GridSlices = 32;
  Draw(*engine, other, false);
  Draw(*engine, s, false);
  other = s;
  other.DepthTestRejection = false;
  Draw(*engine, other, false);
  other = s;
  other.Width = W + 2;
  Draw(*engine, other, false);
  // The geometry, even the same particles again.
  Draw(*engine, s, false);
  Draw(*engine, s, true);
  SetLagrangian(*engine, scene.Data);
  EXPECT_TRUE(Identical(Draw(*engine, s, false), first));
  // A column-density frame in between.
  Draw(*engine, Reusing(W, H, RenderMode::ColumnDensity, 8), false);
  Draw(*engine, s, false);
  engine->ReleaseGraphicsResources();
}

// A tiled frame: the previous frame's last tile, whose rays the buffers still hold, runs the
// resolve alone and goes first; the image is a fresh engine's, tile order aside.
TEST(GLResolveOnly, ATiledFrameResolvesItsHeldTileAloneAndCalibratedFramesNone)
{
  auto engine = MakeEngine();
  const Scene scene = MakeScene(*engine);
  GPURenderSettings tiled = Reusing(W, H, RenderMode::EmissionAbsorption, 8);
  // Room for half the rows beside what is held whatever the image.
  GPURenderSettings oneRowLess = tiled;
  oneRowLess.Height = H - 1;
  const std::size_t whole = engine->EstimateBytes(tiled, true);
  tiled.MemoryBudgetBytes = whole - (whole - engine->EstimateBytes(oneRowLess, true)) * H / 2;
  const auto submitted = [&] { return TetsSubmitted(engine->GetLastFrameStats()); };
  const Image first = Draw(*engine, tiled, false);
  const int tiles = engine->GetLastFrameStats().Tiles;
  ASSERT_GT(tiles, 1);
  EXPECT_EQ(engine->GetLastFrameStats().TilesResolvedAlone, 0);
  const std::size_t everyTile = submitted();
  EXPECT_TRUE(Identical(Draw(*engine, tiled, false), first)); // the same frame again
  EXPECT_EQ(engine->GetLastFrameStats().TilesResolvedAlone, 1);
  // The tile resolved alone submitted nothing (each tile draws every tet here).
  EXPECT_GT(everyTile, 0u);
  EXPECT_EQ(submitted(), everyTile - everyTile / static_cast<std::size_t>(tiles));
  engine->SetTransferFunction(scene.Second);
  const Image edited = Draw(*engine, tiled, false);
  EXPECT_EQ(engine->GetLastFrameStats().TilesResolvedAlone, 1);
  EXPECT_EQ(engine->GetLastFrameStats().Tiles, tiles);
  auto fresh = MakeEngine();
  MakeScene(*fresh);
  fresh->SetTransferFunction(scene.Second);
  EXPECT_TRUE(Identical(edited, Draw(*fresh, tiled, false)));
  EXPECT_EQ(fresh->GetLastFrameStats().TilesResolvedAlone, 0);
  // Untiled, it is the same image (every pixel keeps its ray).
  EXPECT_TRUE(
    Identical(edited, Draw(*fresh, Reusing(W, H, RenderMode::EmissionAbsorption, 8), false)));
  GPURenderSettings calibrated = Reusing(W, H, RenderMode::EmissionAbsorption, 8);
  calibrated.CalibrateFloor = true;
  Draw(*engine, calibrated, false);
  Draw(*engine, calibrated, false); // the calibration overwrote the buffers
  EXPECT_EQ(engine->GetLastFrameStats().TilesResolvedAlone, 0);
  Draw(*engine, Reusing(W, H, RenderMode::EmissionAbsorption, 8), false);
  fresh->ReleaseGraphicsResources();
  engine->ReleaseGraphicsResources();
}
