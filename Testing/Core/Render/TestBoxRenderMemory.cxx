// What box mode holds during a frame (counting allocator): nothing per point (the explicit
// mode's view-space points, 24 bytes each), and tile lists of cells rather than tets, so
// that beyond the image it allocates a few bytes per particle; the images stay the same.
#include "Core/ICs/ZeldovichGenerator.h"
#include "Core/Mesh/LagrangianBlock.h"
#include "Core/Mesh/LagrangianBoxes.h"
#include "Core/Mesh/LagrangianGrid.h"
#include "Core/Mesh/PhaseSpaceMesh.h"
#include "Core/Render/ReferenceRenderer.h"
#include "Core/Render/TransferFunctionPresets.h"
#include "Testing/Core/Render/CountingAllocator.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>

using namespace darksheet;

namespace
{

/// The image and the bytes allocated during the frame at most, beyond what was live.
struct Frame
{
  ReferenceImage Image;
  std::size_t PeakBytes = 0;
};

Frame RenderFrame(const TetMeshView& mesh, const Camera& camera, const TransferFunction& tf,
  const ReferenceRenderSettings& settings)
{
  Frame frame;
  const std::size_t before = countingallocator::LiveBytes();
  countingallocator::ResetPeak();
  frame.Image = RenderReferenceExact(mesh, camera, tf, settings);
  frame.PeakBytes = countingallocator::PeakBytes() - before;
  return frame;
}

} // namespace

TEST(BoxRenderMemory, BoxModeHoldsNoViewPointsAndAFewBytesPerParticle)
{
  ZeldovichParameters parameters;
  parameters.GridSize = 32;
  parameters.BoxSize = 100000.0;
  ParticleSet particles = GenerateZeldovich(parameters);
  const LagrangianGrid grid = SortIntoLagrangianOrder(particles, { 0, 0, 0 }, "zeldovich");
  const PhaseSpaceMesh mesh = BuildPhaseSpaceMesh(particles, grid);
  const LagrangianBoxSet boxes =
    BoxesOfBlock(reinterpret_cast<const float*>(particles.Positions.data()), grid,
      WholeGridBlock(grid), particles.BoxSize, particles.ParticleMass, 8);
  const double box = parameters.BoxSize;
  const TransferFunction tf = SampleTransferFunctionPreset("cosmic-web",
    particles.ParticleMass * grid.NumberOfPoints() / (box * box * box), box / 32);
  Camera camera;
  camera.Position = { 1.9 * box, 0.7 * box, 1.35 * box };
  camera.FocalPoint = glm::dvec3(0.5 * box);
  camera.ViewUp = { 0.0, 0.0, 1.0 };
  camera.ViewAngleDegrees = 38.0;
  ReferenceRenderSettings settings;
  settings.Width = settings.Height = 128;
  settings.NumberOfThreads = 2;
  // The ray integral without compositing: no per-pixel event lists, whose size follows the
  // depth of the scene rather than the particle count.
  settings.Mode = RenderMode::ColumnDensity;

  // Warm up the threads' scratch, then measure.
  RenderFrame(mesh.View(), camera, tf, settings);
  RenderFrame(ViewOfBoxes(boxes), camera, tf, settings);
  const Frame explicitFrame = RenderFrame(mesh.View(), camera, tf, settings);
  const Frame boxFrame = RenderFrame(ViewOfBoxes(boxes), camera, tf, settings);

  const double particles3 = static_cast<double>(grid.NumberOfPoints());
  const std::size_t imageBytes = static_cast<std::size_t>(settings.Width) * settings.Height *
    (sizeof(glm::dvec4) + sizeof(double));
  const std::size_t viewPointBytes = sizeof(glm::dvec3) * (mesh.Points.size() / 3);
  std::printf("frame peak beyond the image: explicit %.1f B/particle (of which view points "
              "%.1f), boxes %.1f B/particle\n",
    (explicitFrame.PeakBytes - imageBytes) / particles3, viewPointBytes / particles3,
    (boxFrame.PeakBytes - imageBytes) / particles3);
  EXPECT_LE(boxFrame.PeakBytes + viewPointBytes, explicitFrame.PeakBytes)
    << "box mode holds no view-space points";
  // Beyond the image and the view points, a frame holds its tile lists: 4 bytes per tet
  // and tile it meets, or in box mode per cell (6 tets) and tile, whose footprint is larger
  // than a tet's but not 3 times as large in tiles.
  const std::size_t explicitLists = explicitFrame.PeakBytes - imageBytes - viewPointBytes;
  EXPECT_LE(boxFrame.PeakBytes - imageBytes, explicitLists / 2)
    << "box mode bins cells: its lists are a fraction of the explicit tet lists";
  ASSERT_EQ(boxFrame.Image.ColumnDensity.size(), explicitFrame.Image.ColumnDensity.size());
  EXPECT_EQ(boxFrame.Image.Events, explicitFrame.Image.Events);
  double largest = 0.0, difference = 0.0;
  for (std::size_t i = 0; i < boxFrame.Image.ColumnDensity.size(); ++i)
  {
    largest = std::max(largest, std::abs(explicitFrame.Image.ColumnDensity[i]));
    difference = std::max(difference,
      std::abs(explicitFrame.Image.ColumnDensity[i] - boxFrame.Image.ColumnDensity[i]));
  }
  EXPECT_GT(largest, 0.0);
  EXPECT_LE(difference, 1e-9 * largest);
}
