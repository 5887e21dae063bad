// Unit tests of the CPU model of the GPU's overflow grid (OverflowGridModel.h) on the real
// z = 0 snapshot's exact per-pixel events: exact where K holds every event, mass conserved
// for any K and slice count, and closer to the exact image as the slices grow.
#include "Core/Common/Error.h"
#include "Core/IO/SnapshotIO.h"
#include "Core/Mesh/LagrangianGrid.h"
#include "Core/Mesh/PhaseSpaceMesh.h"
#include "Core/Render/Camera.h"
#include "Core/Render/Compositing.h"
#include "Core/Render/ImageCompare.h"
#include "Core/Render/OverflowGridModel.h"
#include "Core/Render/ReferenceRenderer.h"
#include "Core/Render/TransferFunctionPresets.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

using namespace darksheet;

namespace
{

/// The z = 0 snapshot seen from outside, 48 x 48, with every pixel's sorted events.
struct Scene
{
  TransferFunction Transfer;
  Camera View;
  int Size = 48;
  std::vector<std::vector<DensityEvent>> Events;
  Image Exact;
  OverflowGridSettings Overflow;
};

const Scene& LoadScene()
{
  static const Scene scene = []
  {
    Scene s;
    ParticleSet particles =
      ReadSnapshot(std::string(DARKSHEET_TEST_DATA_DIR) + "/gadget4-n32/hdf5/snapshot_003.hdf5");
    const LagrangianGrid grid = SortIntoLagrangianOrder(particles, { 0, 0, 0 }, "snapshot_003");
    const PhaseSpaceMesh mesh = BuildPhaseSpaceMesh(particles, grid);
    const double box = particles.BoxSize[0];
    const double mean = particles.ParticleMass * particles.Size() / (box * box * box);
    s.Transfer = SampleTransferFunctionPreset("cosmic-web", mean, box / grid.Dims[0]);
    s.View.FocalPoint = glm::dvec3(0.5 * box);
    s.View.Position = s.View.FocalPoint + 2.6 * box * glm::normalize(glm::dvec3(1.7, 1.2, 1.4));
    s.View.ViewUp = glm::dvec3(0.0, 0.0, 1.0);
    s.Events.resize(static_cast<std::size_t>(s.Size) * s.Size);
    ReferenceRenderSettings settings;
    settings.Width = settings.Height = s.Size;
    settings.PixelEvents = [&s](int px, int py, const std::vector<DensityEvent>& events)
    { s.Events[static_cast<std::size_t>(py) * s.Size + px] = events; };
    s.Exact = RenderReference(mesh.View(), s.View, s.Transfer, settings);
    glm::dvec3 lo(1e300), hi(-1e300);
    for (std::size_t p = 0; p + 2 < mesh.Points.size(); p += 3)
    {
      const glm::dvec3 x(mesh.Points[p], mesh.Points[p + 1], mesh.Points[p + 2]);
      lo = glm::min(lo, x);
      hi = glm::max(hi, x);
    }
    BoxDepthRange(CameraFrame::Make(s.View, s.Size, s.Size), lo, hi, s.Overflow.HistogramNear,
      s.Overflow.HistogramFar);
    return s;
  }();
  return scene;
}

/// The exact integral of the summed density along one pixel's sorted events.
double ExactColumn(const std::vector<DensityEvent>& events)
{
  double column = 0.0, density = 0.0;
  int open = 0;
  for (std::size_t k = 0; k + 1 < events.size(); ++k)
  {
    open += events[k].Delta > 0.0 ? 1 : -1;
    density = open > 0 ? density + events[k].Delta : 0.0;
    column += std::max(density, 0.0) * (events[k + 1].T - events[k].T);
  }
  return column;
}

Image ModelImage(const Scene& scene, int k, int slices)
{
  OverflowGridSettings settings = scene.Overflow;
  settings.K = k;
  settings.Slices = slices;
  Image image;
  image.Width = image.Height = scene.Size;
  for (const std::vector<DensityEvent>& events : scene.Events)
  {
    image.RGBA.push_back(
      glm::vec4(CompositeWithOverflowGrid(events, scene.Transfer, settings).RGBA));
  }
  return image;
}

} // namespace

TEST(OverflowGridModel, TheEventsAreThoseOfTheReference)
{
  const Scene& scene = LoadScene();
  std::size_t most = 0;
  for (std::size_t p = 0; p < scene.Events.size(); ++p)
  {
    std::vector<DensityEvent> events = scene.Events[p];
    most = std::max(most, events.size());
    const glm::dvec4 again = CompositeEvents(events, scene.Transfer);
    for (int c = 0; c < 4; ++c)
    {
      ASSERT_FLOAT_EQ(static_cast<float>(again[c]), scene.Exact.RGBA[p][c]) << "pixel " << p;
    }
  }
  EXPECT_GT(most, 1000u) << "a deep enough scene for the grid to matter";
}

TEST(OverflowGridModel, ExactWhenTheKBufferHoldsEveryEvent)
{
  const Scene& scene = LoadScene();
  const ColorAgreement e = CompareColors(ModelImage(scene, 1 << 20, 64), scene.Exact);
  EXPECT_EQ(e.FractionWithin1Of255, 1.0) << "PSNR " << e.PSNR;
}

TEST(OverflowGridModel, ConservesMassForAnyKAndSlices)
{
  const Scene& scene = LoadScene();
  for (int k : { 1, 4, 16 })
  {
    for (int slices : { 1, 7, 64, 256 })
    {
      OverflowGridSettings settings = scene.Overflow;
      settings.K = k;
      settings.Slices = slices;
      double worst = 0.0;
      for (const std::vector<DensityEvent>& events : scene.Events)
      {
        const double exact = ExactColumn(events);
        const double model = CompositeWithOverflowGrid(events, scene.Transfer, settings).Column;
        if (exact > 0.0)
        {
          worst = std::max(worst, std::abs(model - exact) / exact);
        }
      }
      EXPECT_LT(worst, 1e-9) << "K = " << k << ", " << slices << " slices";
    }
  }
}

TEST(OverflowGridModel, MoreSlicesComeCloserToTheExactImage)
{
  const Scene& scene = LoadScene();
  double previous = 0.0;
  for (int slices : { 4, 16, 64, 256 })
  {
    const ColorAgreement e = CompareColors(ModelImage(scene, 16, slices), scene.Exact);
    std::printf("K = 16, %3d slices: PSNR %.1f dB, %.4f of pixels within 1/255\n", slices, e.PSNR,
      e.FractionWithin1Of255);
    EXPECT_GT(e.PSNR, previous + 1.0) << slices << " slices";
    previous = e.PSNR;
  }
}

TEST(OverflowGridModel, BadSettingsThrow)
{
  const Scene& scene = LoadScene();
  OverflowGridSettings settings = scene.Overflow;
  settings.K = 0;
  EXPECT_THROW(CompositeWithOverflowGrid(scene.Events[0], scene.Transfer, settings), Error);
  settings.K = 4;
  settings.Slices = 0;
  EXPECT_THROW(CompositeWithOverflowGrid(scene.Events[0], scene.Transfer, settings), Error);
}
