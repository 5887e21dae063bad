// The brick of a distributed render (Core/Render/RayBrick.h): a Zel'dovich cosmic web cut
// into bricks, each rendered by the exact renderer with its brick, the segments composited
// front to back in ray order, equals the single image. Without the brick (every "rank"
// drawing its tets whole) it does not: the check can fail.
#include "Core/Common/Error.h"
#include "Core/ICs/ZeldovichGenerator.h"
#include "Core/Mesh/LagrangianGrid.h"
#include "Core/Mesh/PhaseSpaceMesh.h"
#include "Core/Render/RayBrick.h"
#include "Core/Render/ReferenceRenderer.h"
#include "Core/Render/TransferFunctionPresets.h"
#include "Testing/Core/Render/BrickCompositing.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

using namespace darksheet;

namespace
{

constexpr double Box = 100000.0;
constexpr double Inf = std::numeric_limits<double>::infinity();

struct Web
{
  PhaseSpaceMesh Mesh;
  TransferFunction Transfer;
};

const Web& CosmicWeb()
{
  static const Web web = []
  {
    ZeldovichParameters parameters;
    parameters.GridSize = 16;
    parameters.BoxSize = Box;
    parameters.ScaleFactor = 1.0;
    ParticleSet particles = GenerateZeldovich(parameters);
    const LagrangianGrid grid = SortIntoLagrangianOrder(particles, { 0, 0, 0 }, "zeldovich");
    Web w;
    w.Mesh = BuildPhaseSpaceMesh(particles, grid);
    const double mean = particles.ParticleMass * grid.NumberOfPoints() / (Box * Box * Box);
    w.Transfer = SampleTransferFunctionPreset("cosmic-web", mean, Box / 16);
    return w;
  }();
  return web;
}

Camera Perspective(const glm::dvec3& eye)
{
  Camera camera;
  camera.Position = eye;
  camera.FocalPoint = glm::dvec3(0.5 * Box);
  camera.ViewUp = { 0.0, 0.0, 1.0 };
  camera.ViewAngleDegrees = 40.0;
  return camera;
}

ReferenceRenderSettings Settings(RenderMode mode)
{
  ReferenceRenderSettings settings;
  settings.Width = 48;
  settings.Height = 40;
  settings.Mode = mode;
  settings.NumberOfThreads = 2;
  return settings;
}

/// The bricked images composited front to back per ray (BrickCompositing.h), with their
/// column densities summed.
ReferenceImage CompositeBricks(const std::vector<ReferenceImage>& images,
  const std::vector<RayBrick>& bricks, const Camera& camera, int width, int height)
{
  ReferenceImage result = bricktest::CompositeBricks(images, bricks, camera, width, height);
  for (std::size_t pixel = 0; pixel < result.ColumnDensity.size(); ++pixel)
  {
    double column = 0.0;
    for (const ReferenceImage& image : images)
    {
      column += image.ColumnDensity[pixel];
    }
    result.ColumnDensity[pixel] = column;
  }
  return result;
}

struct Difference
{
  double Colour = 0.0; ///< largest |RGBA| difference
  double Column = 0.0; ///< largest relative column difference
};

Difference Compare(const ReferenceImage& a, const ReferenceImage& b)
{
  Difference d;
  for (std::size_t i = 0; i < a.RGBA.size(); ++i)
  {
    for (int c = 0; c < 4; ++c)
    {
      d.Colour = std::max(d.Colour, std::abs(a.RGBA[i][c] - b.RGBA[i][c]));
    }
    const double scale = std::max(std::abs(a.ColumnDensity[i]), 1e-300);
    d.Column = std::max(d.Column, std::abs(a.ColumnDensity[i] - b.ColumnDensity[i]) / scale);
  }
  return d;
}

/// Renders each brick's segment of every ray; `clip` false renders every brick's tets
/// whole (the negative control). Each "rank" gets every tet, which is what holding every
/// tet that meets its brick amounts to.
Difference BricksAgainstWhole(const Camera& camera, const std::vector<RayBrick>& bricks, bool clip)
{
  const Web& web = CosmicWeb();
  const TetMeshView mesh = web.Mesh.View();
  const ReferenceRenderSettings settings = Settings(RenderMode::EmissionAbsorption);
  const ReferenceImage whole = RenderReferenceExact(mesh, camera, web.Transfer, settings);
  std::vector<ReferenceImage> images;
  for (const RayBrick& brick : bricks)
  {
    ReferenceRenderSettings bricked = settings;
    bricked.Brick = brick;
    bricked.Brick.Enabled = clip;
    images.push_back(RenderReferenceExact(mesh, camera, web.Transfer, bricked));
  }
  return Compare(
    whole, CompositeBricks(images, bricks, camera, settings.Width, settings.Height));
}

} // namespace

TEST(RayBrick, IntervalsOfNeighbouringBricksMeetExactly)
{
  const std::vector<RayBrick> bricks = bricktest::FourBricks(0.37 * Box, 0.61 * Box);
  const CameraFrame frame = CameraFrame::Make(Perspective({ 2.3 * Box, 1.4 * Box, 1.7 * Box }), 31, 29);
  for (int py = 0; py < 29; ++py)
  {
    for (int px = 0; px < 31; ++px)
    {
      const Ray ray = frame.RayThrough(px + 0.5, py + 0.5);
      std::vector<std::pair<double, double>> segments;
      for (const RayBrick& brick : bricks)
      {
        double t0, t1;
        BrickInterval(brick, ray, t0, t1);
        if (t0 < t1)
        {
          segments.emplace_back(t0, t1);
        }
      }
      std::sort(segments.begin(), segments.end());
      ASSERT_FALSE(segments.empty());
      EXPECT_EQ(segments.front().first, -Inf);
      EXPECT_EQ(segments.back().second, Inf);
      for (std::size_t s = 1; s < segments.size(); ++s)
      {
        EXPECT_EQ(segments[s - 1].second, segments[s].first) << "pixel " << px << ", " << py;
      }
    }
  }
}

TEST(RayBrick, DisabledBrickIsUnboundedAndMissIsEmpty)
{
  Ray ray;
  ray.Origin = { 0.0, 0.0, 0.0 };
  ray.Direction = { 1.0, 0.0, 0.0 };
  double t0, t1;
  BrickInterval(RayBrick{}, ray, t0, t1);
  EXPECT_EQ(t0, -Inf);
  EXPECT_EQ(t1, Inf);
  RayBrick brick;
  brick.Enabled = true;
  brick.Min = { -1.0, 1.0, -1.0 }; // the ray runs along y = 0, below the brick
  brick.Max = { 1.0, 2.0, 1.0 };
  BrickInterval(brick, ray, t0, t1);
  EXPECT_GE(t0, t1);
  brick.Min = { 2.0, -1.0, -1.0 };
  brick.Max = { 5.0, 1.0, 1.0 };
  BrickInterval(brick, ray, t0, t1);
  EXPECT_EQ(t0, 2.0);
  EXPECT_EQ(t1, 5.0);
}

TEST(RayBrick, BrickedPerspectiveImagesCompositeToTheWholeImage)
{
  const Camera camera = Perspective({ 2.3 * Box, 1.4 * Box, 1.7 * Box });
  const Difference d = BricksAgainstWhole(camera, bricktest::FourBricks(0.37 * Box, 0.61 * Box), true);
  EXPECT_LT(d.Colour, 1e-9);
  EXPECT_LT(d.Column, 1e-9);
  // The same bricks drawn whole (no clip) count every tet four times.
  const Difference control = BricksAgainstWhole(camera, bricktest::FourBricks(0.37 * Box, 0.61 * Box), false);
  EXPECT_GT(control.Colour, 0.05);
}

TEST(RayBrick, BrickedImagesWithTheEyeInsideTheWeb)
{
  const Camera camera = Perspective({ 0.45 * Box, 0.3 * Box, 0.55 * Box });
  const Difference d = BricksAgainstWhole(camera, bricktest::FourBricks(0.5 * Box, 0.42 * Box), true);
  EXPECT_LT(d.Colour, 1e-9);
  EXPECT_LT(d.Column, 1e-9);
}

TEST(RayBrick, BrickedParallelImagesCompositeToTheWholeImage)
{
  Camera camera = Perspective({ 2.3 * Box, 1.4 * Box, 1.7 * Box });
  camera.Parallel = true;
  camera.ParallelScale = 0.8 * Box;
  const Difference d = BricksAgainstWhole(camera, bricktest::FourBricks(0.37 * Box, 0.61 * Box), true);
  EXPECT_LT(d.Colour, 1e-9);
  EXPECT_LT(d.Column, 1e-9);
}

TEST(RayBrick, BadBricksThrow)
{
  const Web& web = CosmicWeb();
  ReferenceRenderSettings settings = Settings(RenderMode::EmissionAbsorption);
  settings.Brick.Enabled = true;
  settings.Brick.Min = { 1.0, 0.0, 0.0 };
  settings.Brick.Max = { 0.0, 1.0, 1.0 };
  const Camera camera = Perspective({ 2.3 * Box, 1.4 * Box, 1.7 * Box });
  EXPECT_THROW(RenderReferenceExact(web.Mesh.View(), camera, web.Transfer, settings), Error);
  settings.Brick.Min = { 0.0, 0.0, 0.0 };
  settings.Mode = RenderMode::ColumnDensity;
  Camera parallel = camera;
  parallel.Parallel = true;
  parallel.ParallelScale = Box;
  EXPECT_THROW(RenderReferenceExact(web.Mesh.View(), parallel, web.Transfer, settings), Error);
}
