// The parallel column pass (Engine/shaders/columnmass.comp): every pixel's exact mass
// against the CPU reference's "Column masses" (Core/Render/ReferenceRenderer.cxx, in
// double), the image's mass against the mesh's, on random tets, on a grid whose vertices
// and edges lie on pixel lines (the tie rules), on tets the camera plane cuts, and on the
// real z = 0 snapshot in both mesh forms.
#include "GLTestUtilities.h"

#include "Core/Render/ReferenceRenderer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

using namespace darksheet;
using namespace dstest;

namespace
{

struct PixelAgreement
{
  double OfPeak = 0.0; ///< max |GPU - CPU| / max |CPU|
  double OfOwn = 0.0;  ///< max |GPU - CPU| / |CPU| over pixels above 1e-3 of the peak
  double GPUSum = 0.0, CPUSum = 0.0;
};

PixelAgreement Compare(const Image& gpu, const ReferenceImage& cpu)
{
  PixelAgreement a;
  double peak = 0.0;
  for (double v : cpu.ColumnDensity)
  {
    peak = std::max(peak, std::abs(v));
    a.CPUSum += v;
  }
  for (std::size_t p = 0; p < cpu.ColumnDensity.size(); ++p)
  {
    const double difference = std::abs(double(gpu.ColumnDensity[p]) - cpu.ColumnDensity[p]);
    a.GPUSum += gpu.ColumnDensity[p];
    a.OfPeak = std::max(a.OfPeak, difference / peak);
    if (std::abs(cpu.ColumnDensity[p]) > 1e-3 * peak)
    {
      a.OfOwn = std::max(a.OfOwn, difference / std::abs(cpu.ColumnDensity[p]));
    }
  }
  return a;
}

ReferenceImage CpuColumns(const TetMeshView& mesh, const Camera& camera, int w, int h)
{
  ReferenceRenderSettings s;
  s.Width = w;
  s.Height = h;
  s.Mode = RenderMode::ColumnDensity;
  return RenderReferenceExact(mesh, camera, TransferFunction(), s);
}

/// GPU against CPU per pixel; returns the GPU image. The GPU writes floats, so 2^-24 of
/// each pixel is the floor; the bounds allow rounding of a few tets' sums on top.
Image ExpectExactColumns(PhaseSpaceGLEngine& engine, const TetMeshView& mesh, const Camera& camera,
  int w, int h, const char* what)
{
  engine.SetCamera(camera);
  const Image gpu = RenderImage(engine, Settings(w, h, RenderMode::ColumnDensity, 1));
  const PixelAgreement a = Compare(gpu, CpuColumns(mesh, camera, w, h));
  std::printf("%-44s per pixel: max %.2e of the peak, %.2e of its own value; sums GPU / CPU - 1 "
              "= %.2e\n",
    what, a.OfPeak, a.OfOwn, a.GPUSum / a.CPUSum - 1.0);
  EXPECT_LT(a.OfPeak, 1e-6) << what;
  EXPECT_LT(a.OfOwn, 1e-5) << what;
  EXPECT_NEAR(a.GPUSum / a.CPUSum, 1.0, 1e-7) << what;
  return gpu;
}

/// Unit cubes of a grid, each split into 6 tets around its main diagonal, corners at
/// integers (seen with a pixel of 1/4 unit along an axis, every vertex and every axis-
/// parallel edge lies on pixel lines).
Mesh LatticeMesh(int n)
{
  Mesh mesh;
  const int split[6][4] = { { 0, 1, 3, 7 }, { 0, 5, 1, 7 }, { 0, 3, 2, 7 }, { 0, 2, 6, 7 },
    { 0, 4, 5, 7 }, { 0, 6, 4, 7 } };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        for (int t = 0; t < 6; ++t)
        {
          glm::dvec3 corners[4];
          for (int v = 0; v < 4; ++v)
          {
            const int c = split[t][v];
            corners[v] = glm::dvec3(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
          }
          mesh.AddTet(corners, 1.0 + 0.1 * ((i + 2 * j + 3 * k + t) % 7));
        }
  return mesh;
}

} // namespace

TEST(GLColumnMass, RandomTetsMatchTheReferencePerPixel)
{
  auto engine = MakeEngine();
  const Mesh mesh = RandomMesh(400, 11, 0.15);
  SetMesh(*engine, mesh);
  const Camera camera =
    MakeCamera(glm::dvec3(0.5), { 0.3, -0.5, 0.81 }, 3.0, true, 0.9, 30.0, { 1, 0, 0 });
  const Image gpu = ExpectExactColumns(*engine, mesh.View(), camera, 90, 70, "random tets");
  const double pixel = 2.0 * 0.9 / 70;
  EXPECT_NEAR(Sum(gpu.ColumnDensity) * pixel * pixel / mesh.Mass(), 1.0, 1e-6);
  engine->ReleaseGraphicsResources();
}

// Vertices on pixel corners, edges along pixel lines, faces seen edge-on: the cut lines
// run through vertices and along edges, where an edge must be counted once.
TEST(GLColumnMass, GridAlignedWithPixelsMatchesTheReference)
{
  auto engine = MakeEngine();
  const Mesh mesh = LatticeMesh(4);
  SetMesh(*engine, mesh);
  // 64 pixels over [-2, 6]: 8 pixels per unit, pixel lines at every multiple of 1/8.
  const Camera down = MakeCamera(glm::dvec3(2.0), { 0, 0, 1 }, 10.0, true, 4.0, 30.0, { 0, 1, 0 });
  const Image gpu = ExpectExactColumns(*engine, mesh.View(), down, 64, 64, "lattice down z");
  const double pixel = 8.0 / 64;
  EXPECT_NEAR(Sum(gpu.ColumnDensity) * pixel * pixel / mesh.Mass(), 1.0, 1e-6);
  // A uniform column (every unit column holds the same tets): the interior pixels of a
  // unit cell's column all hold the same mass.
  const Camera side = MakeCamera(glm::dvec3(2.0), { 1, 0, 0 }, 10.0, true, 4.0, 30.0, { 0, 0, 1 });
  ExpectExactColumns(*engine, mesh.View(), side, 64, 64, "lattice along x");
  engine->ReleaseGraphicsResources();
}

// A parallel camera whose plane (w = 0) cuts through the tets: only their parts with
// w >= 0 count (the faces are clipped to w >= 0 and swept twice).
TEST(GLColumnMass, TetsCutByTheCameraPlaneMatchTheReference)
{
  auto engine = MakeEngine();
  const Mesh mesh = RandomMesh(300, 5, 0.2);
  SetMesh(*engine, mesh);
  const Camera camera =
    MakeCamera(glm::dvec3(0.5), { -0.4, 0.3, 0.87 }, 0.05, true, 0.8, 30.0, { 1, 0, 0 });
  const Image gpu = ExpectExactColumns(*engine, mesh.View(), camera, 72, 64, "camera plane cuts");
  const double pixel = 2.0 * 0.8 / 64;
  const double mass = Sum(gpu.ColumnDensity) * pixel * pixel;
  EXPECT_LT(mass, 0.8 * mesh.Mass()); // the part behind the plane is gone
  EXPECT_GT(mass, 0.2 * mesh.Mass());
  engine->ReleaseGraphicsResources();
}

TEST(GLColumnMass, SnapshotMatchesTheReferenceInBothMeshForms)
{
  auto engine = MakeEngine();
  const Snapshot& snap = LoadSnapshot(3);
  const double box = snap.Box;
  const Camera camera = MakeCamera(
    glm::dvec3(0.5 * box), { 0.3, -0.5, 0.81 }, 3.0 * box, true, 0.6 * box, 30.0, { 1, 0, 0 });
  SetLagrangian(*engine, snap);
  ExpectExactColumns(*engine, snap.Tets.View(), camera, 128, 112, "snapshot_003 Lagrangian");
  SetGeneric(*engine, snap);
  ExpectExactColumns(*engine, snap.Tets.View(), camera, 128, 112, "snapshot_003 generic");
  engine->ReleaseGraphicsResources();
}

// The sums are integers: the same image whatever the order the tets are added in, so two
// frames are bit-identical on any GPU.
TEST(GLColumnMass, RepeatedFramesAreBitIdentical)
{
  auto engine = MakeEngine();
  const Snapshot& snap = LoadSnapshot(2);
  SetLagrangian(*engine, snap);
  engine->SetCamera(MakeCamera(glm::dvec3(0.5 * snap.Box), { -0.7, 0.2, -0.4 }, 3.0 * snap.Box,
    true, 0.7 * snap.Box, 30.0, { 0, 0, 1 }));
  const GPURenderSettings s = Settings(80, 64, RenderMode::ColumnDensity, 1);
  const Image first = RenderImage(*engine, s);
  for (int frame = 0; frame < 3; ++frame)
  {
    EXPECT_TRUE(Identical(RenderImage(*engine, s), first)) << "frame " << frame;
  }
  EXPECT_GT(Sum(first.ColumnDensity), 0.0);
  engine->ReleaseGraphicsResources();
}
