// The GPU engine's brick of a distributed render (GPURenderSettings::Brick): the real
// z = 0 snapshot cut into four bricks, each rendered with its brick and K covering the
// depth complexity, composited front to back per pixel in the order its ray enters the
// bricks (what IceT does with the ranks' images), equals the single frame; without the
// clip (every brick's tets drawn whole) it does not. Also: the bricked frames on the CPU
// reference agree with the GPU's, and a bad brick fails with a message.
#include "GLTestUtilities.h"

#include "Core/Render/RayBrick.h"
#include "Testing/Core/Render/BrickCompositing.h"


using namespace dstest;

using bricktest::CompositeBricks;
using bricktest::FourBricks;

TEST(GLBrick, BrickedFramesCompositeToTheWholeFrame)
{
  auto engine = MakeEngine();
  const Snapshot& s = LoadSnapshot(3);
  const Camera camera = ShowSnapshot(*engine, s, { 0.8, -0.55, 0.43 }, 2.2);
  // K covers the depth complexity, so every frame is exact up to float rounding.
  const GPURenderSettings settings = Settings(96, 80, RenderMode::EmissionAbsorption, 512);
  const Image whole = RenderImage(*engine, settings);
  const std::vector<RayBrick> bricks = FourBricks(0.43 * s.Box, 0.58 * s.Box);
  std::vector<Image> clipped, drawnWhole;
  for (const RayBrick& brick : bricks)
  {
    GPURenderSettings bricked = settings;
    bricked.Brick = brick;
    clipped.push_back(RenderImage(*engine, bricked));
    bricked.Brick.Enabled = false;
    drawnWhole.push_back(RenderImage(*engine, bricked));
  }
  const ImageError e = CompareRGBA(CompositeBricks(clipped, bricks, camera, 96, 80), whole);
  const ImageError control =
    CompareRGBA(CompositeBricks(drawnWhole, bricks, camera, 96, 80), whole);
  std::printf("four bricks vs the whole frame: %.1f dB, max %.2e, %.4f within 1/255; "
              "drawn whole (no clip): %.1f dB\n",
    e.PSNR, e.MaxAbs, e.FractionWithin1Of255, control.PSNR);
  EXPECT_GT(e.PSNR, 60.0);
  EXPECT_GE(e.FractionWithin1Of255, 0.98); // float event depths at the cut: measured 0.988
  EXPECT_LT(control.PSNR, 40.0);
}

TEST(GLBrick, BrickedFrameMatchesTheReference)
{
  auto engine = MakeEngine();
  const Snapshot& s = LoadSnapshot(3);
  const Camera camera = ShowSnapshot(*engine, s, { -0.3, 0.7, 0.61 }, 2.0);
  GPURenderSettings settings = Settings(80, 72, RenderMode::EmissionAbsorption, 512);
  settings.Brick = FourBricks(0.5 * s.Box, 0.37 * s.Box)[1];
  const Image gpu = RenderImage(*engine, settings);
  ReferenceRenderSettings cpu;
  cpu.Width = 80;
  cpu.Height = 72;
  cpu.Brick = settings.Brick;
  const Image reference = RenderReference(s.Tets.View(), camera,
    DefaultTransferFunction(s.MeanDensity, s.Box / 32), cpu);
  const ImageError e = CompareRGBA(gpu, reference);
  std::printf("one brick, GPU vs reference: %.1f dB, %.4f within 1/255\n", e.PSNR,
    e.FractionWithin1Of255);
  EXPECT_GT(e.PSNR, 45.0);
  EXPECT_GE(e.FractionWithin1Of255, 0.99);
}

TEST(GLBrick, BadBrickFailsWithAMessage)
{
  auto engine = MakeEngine();
  const Snapshot& s = LoadSnapshot(3);
  ShowSnapshot(*engine, s, { 0.8, -0.55, 0.43 }, 2.2);
  GPURenderSettings settings = Settings(32, 32, RenderMode::EmissionAbsorption, 16);
  settings.Brick.Enabled = true;
  settings.Brick.Min = { 1.0, 0.0, 0.0 };
  settings.Brick.Max = { 0.0, 1.0, 1.0 };
  Image image;
  std::string error;
  EXPECT_FALSE(engine->RenderToImage(settings, image, error));
  EXPECT_NE(error.find("brick"), std::string::npos) << error;
}
