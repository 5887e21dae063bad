// View-dependent level of detail for Lagrangian meshes (GPURenderSettings::LodPixelError):
// mass is conserved against full resolution (parallel column density of a view holding the
// whole mesh), the image error against full resolution is measured (PSNR) on the real
// z = 0 snapshot and on a 64^3 Zel'dovich mesh, and LodPixelError = 0 is the untouched
// full-resolution path (bit-identical).
#include "GLTestUtilities.h"

#include "Core/ICs/ZeldovichGenerator.h"

#include <cstring>

using namespace dstest;

namespace
{

/// A Lagrangian mesh that owns its particles (snapshot or Zel'dovich).
struct LagrangianMesh
{
  const char* Name = "";
  std::vector<float> Positions;
  int Dims[3] = { 0, 0, 0 };
  double Box[3] = { 0, 0, 0 };
  double TetMass = 0.0;
  double MeanDensity = 0.0;
  double TotalMass = 0.0;
};

LagrangianMesh FromParticles(
  const char* name, const ParticleSet& particles, const LagrangianGrid& grid)
{
  LagrangianMesh m;
  m.Name = name;
  const float* p = reinterpret_cast<const float*>(particles.Positions.data());
  m.Positions.assign(p, p + 3 * particles.Size());
  for (int a = 0; a < 3; ++a)
  {
    m.Dims[a] = grid.Dims[a];
    m.Box[a] = particles.BoxSize[a];
  }
  m.TetMass = particles.ParticleMass / TetsPerCell;
  m.TotalMass = particles.ParticleMass * static_cast<double>(particles.Size());
  m.MeanDensity = m.TotalMass / (m.Box[0] * m.Box[1] * m.Box[2]);
  return m;
}

const LagrangianMesh& SnapshotMesh()
{
  static LagrangianMesh mesh;
  if (mesh.Positions.empty())
  {
    const Snapshot& s = LoadSnapshot(3);
    mesh = FromParticles("snapshot_003 (32^3, z = 0)", s.Particles, s.Grid);
  }
  return mesh;
}

const LagrangianMesh& ZeldovichMesh()
{
  static LagrangianMesh mesh;
  if (mesh.Positions.empty())
  {
    ZeldovichParameters parameters;
    parameters.GridSize = 64;
    ParticleSet particles = GenerateZeldovich(parameters);
    const LagrangianGrid grid = SortIntoLagrangianOrder(particles, { 0, 0, 0 }, "Zel'dovich");
    mesh = FromParticles("Zel'dovich 64^3 (z = 0)", particles, grid);
  }
  return mesh;
}

void SetMesh(PhaseSpaceGLEngine& engine, const LagrangianMesh& m)
{
  engine.SetLagrangianParticles(m.Positions.data(), m.Dims, m.Box, m.TetMass);
}

GPURenderSettings Settings(int size, RenderMode mode, double lodPixelError)
{
  GPURenderSettings s = dstest::Settings(size, size, mode, 64, 32);
  s.LodPixelError = lodPixelError;
  return s;
}

std::string Levels(const GPUFrameStats& stats)
{
  std::string text;
  for (std::size_t l = 0; l < stats.TetsDrawnPerLevel.size(); ++l)
  {
    text += (l ? " " : "") + std::to_string(stats.TetsDrawnPerLevel[l]);
  }
  return "[" + text + "]";
}

std::size_t CoarseTets(const GPUFrameStats& stats)
{
  std::size_t coarse = 0;
  for (std::size_t l = 1; l < stats.TetsDrawnPerLevel.size(); ++l)
  {
    coarse += stats.TetsDrawnPerLevel[l];
  }
  return coarse;
}

Camera PerspectiveView(const LagrangianMesh& m)
{
  return MakeCamera(
    glm::dvec3(0.5 * m.Box[0]), { 1.7, 1.2, 1.4 }, 2.6 * m.Box[0], false, 0.0, 30.0);
}

/// Parallel view whose image holds the whole mesh (box diagonal plus unwrapped cells).
Camera WholeParallelView(const LagrangianMesh& m)
{
  return MakeCamera(
    glm::dvec3(0.5 * m.Box[0]), { -0.45, 0.8, 0.35 }, 2.5 * m.Box[0], true, 1.1 * m.Box[0], 30.0);
}

} // namespace

TEST(GLLod, ZeroPixelErrorIsFullResolution)
{
  auto engine = MakeEngine();
  const LagrangianMesh& m = SnapshotMesh();
  SetMesh(*engine, m);
  engine->SetTransferFunction(DefaultTransferFunction(m.MeanDensity, m.Box[0] / 32));
  engine->SetCamera(PerspectiveView(m));
  GPURenderSettings s = Settings(48, RenderMode::EmissionAbsorption, 0.0);
  GPURenderSettings defaults;
  defaults.Width = defaults.Height = 48;
  defaults.K = 64;
  defaults.GridSlices = 32;
  const Image a = RenderImage(*engine, defaults);
  const Image b = RenderImage(*engine, s);
  const GPUFrameStats stats = engine->GetLastFrameStats();
  s.LodPixelError = -1.0;
  const Image c = RenderImage(*engine, s);
  const bool same = std::memcmp(a.RGBA.data(), b.RGBA.data(), a.RGBA.size() * 16) == 0 &&
    std::memcmp(a.RGBA.data(), c.RGBA.data(), a.RGBA.size() * 16) == 0 &&
    std::memcmp(a.ColumnDensity.data(), b.ColumnDensity.data(), a.ColumnDensity.size() * 4) == 0;
  std::printf("LodPixelError 0 vs default: identical %s, tets per level %s\n", same ? "yes" : "no",
    Levels(stats).c_str());
  EXPECT_TRUE(same);
  ASSERT_FALSE(stats.TetsDrawnPerLevel.empty());
  EXPECT_EQ(stats.TetsDrawnPerLevel[0], TetsPerCell * 32u * 32u * 32u);
  EXPECT_EQ(CoarseTets(stats), 0u);
  engine->ReleaseGraphicsResources();
}

// Mass in the mesh: the parallel column density of a view holding everything sums to the
// mass of all tets (times the pixel area). Every block carries its exact Lagrangian mass at
// any level, so only clamped tiny tets and dropped flat tets can change it.
TEST(GLLod, MassIsConserved)
{
  auto engine = MakeEngine();
  for (const LagrangianMesh* m : { &SnapshotMesh(), &ZeldovichMesh() })
  {
    SetMesh(*engine, *m);
    const Camera camera = WholeParallelView(*m);
    engine->SetCamera(camera);
    const int size = 32;
    const double pixelArea = std::pow(2.0 * camera.ParallelScale / size, 2);
    auto mass = [&](double error)
    {
      return Sum(RenderImage(*engine, Settings(size, RenderMode::ColumnDensity, error))
                   .ColumnDensity) *
        pixelArea;
    };
    const double full = mass(0.0);
    std::printf("%s: full-resolution mass %.6e (particles %.6e, rel %.2e)\n", m->Name, full,
      m->TotalMass, full / m->TotalMass - 1.0);
    for (double error : { 1e-9, 8.0, 64.0 })
    {
      if (error < 1e-3 && m->Dims[0] > 32)
      {
        continue; // level 0 through the blocks: the snapshot's check suffices (slow here)
      }
      const double relative = mass(error) / full - 1.0;
      const GPUFrameStats& stats = engine->GetLastFrameStats();
      std::printf("  LodPixelError %6g: mass rel %+.2e, tets per level %s\n", error, relative,
        Levels(stats).c_str());
      EXPECT_LT(std::abs(relative), error < 1e-3 ? 1e-5 : 1e-3) << m->Name << " " << error;
      if (error >= 64.0)
      {
        EXPECT_GT(CoarseTets(stats), 0u) << m->Name;
      }
    }
  }
  engine->ReleaseGraphicsResources();
}

// Image error of LOD against full resolution (same K and grid), EA with the default look.
TEST(GLLod, ImageErrorAgainstFullResolution)
{
  auto engine = MakeEngine();
  for (const LagrangianMesh* m : { &SnapshotMesh(), &ZeldovichMesh() })
  {
    SetMesh(*engine, *m);
    engine->SetTransferFunction(DefaultTransferFunction(m->MeanDensity, m->Box[0] / m->Dims[0]));
    engine->SetCamera(PerspectiveView(*m));
    const int size = 64;
    const Image full = RenderImage(*engine, Settings(size, RenderMode::EmissionAbsorption, 0.0));
    std::printf("%s, %d^2 perspective, K 64:\n", m->Name, size);
    for (double error : { 1e-9, 4.0, 8.0, 16.0, 32.0 })
    {
      const auto start = std::chrono::steady_clock::now();
      const Image lod = RenderImage(*engine, Settings(size, RenderMode::EmissionAbsorption, error));
      const double seconds = Seconds(start);
      const GPUFrameStats& stats = engine->GetLastFrameStats();
      const ImageError e = CompareRGBA(lod, full);
      std::printf("  LodPixelError %6g: PSNR %6.1f dB, max %.3f, within 1/255 %.4f, %.2f s, "
                  "tets per level %s\n",
        error, e.PSNR, e.MaxAbs, e.FractionWithin1Of255, seconds, Levels(stats).c_str());
      // Level 0 through the blocks differs only in draw order (float sums); the bounds for
      // coarse levels are loose, just that the image stays recognisable. Measured with the
      // octree (64^2, so 8 px is an eighth of the image): 39.0 / 29.6 dB at 4 px and
      // 27.7 / 24.4 dB at 8 px (snapshot / Zel'dovich); Documentation/benchmarks.md has
      // the larger images.
      const double bound = error < 1e-3 ? 60.0 : error <= 4.0 ? 28.0 : error <= 8.0 ? 22.0 : 12.0;
      EXPECT_GT(e.PSNR, bound) << m->Name << " " << error;
    }
  }
  engine->ReleaseGraphicsResources();
}

// Blocks are culled and their levels chosen per tile, from the same whole-image camera:
// tiled LOD frames equal untiled ones (same level per block, as the level depends on the
// camera only), and the per-level counts sum over the tiles.
TEST(GLLod, TiledEqualsUntiled)
{
  auto engine = MakeEngine();
  for (const LagrangianMesh* m : { &SnapshotMesh(), &ZeldovichMesh() })
  {
    SetMesh(*engine, *m);
    engine->SetTransferFunction(DefaultTransferFunction(m->MeanDensity, m->Box[0] / m->Dims[0]));
    engine->SetCamera(PerspectiveView(*m));
    GPURenderSettings s = Settings(64, RenderMode::EmissionAbsorption, 16.0);
    const Image whole = RenderImage(*engine, s);
    const std::string wholeLevels = Levels(engine->GetLastFrameStats());
    s.MemoryBudgetBytes = BudgetForTiles(*engine, s, 6);
    const Image tiled = RenderImage(*engine, s);
    const GPUFrameStats& stats = engine->GetLastFrameStats();
    const bool same =
      std::memcmp(whole.RGBA.data(), tiled.RGBA.data(), whole.RGBA.size() * 16) == 0;
    std::printf("%s, LodPixelError 16: %d tiles, identical %s, tets per level untiled %s, "
                "tiled %s\n",
      m->Name, stats.Tiles, same ? "yes" : "no", wholeLevels.c_str(), Levels(stats).c_str());
    EXPECT_GE(stats.Tiles, 4);
    EXPECT_TRUE(same) << m->Name;
  }
  engine->ReleaseGraphicsResources();
}

// The draw list of the levels a frame chose (32 bytes a node) counts in its budget: with the
// budget at EstimateBytes (which cannot know the camera's nodes, so leaves them out), the
// frame must plan smaller tiles and hold no more than the budget. (Uncounted, it planned
// one tile and held the list beyond the budget.)
TEST(GLLod, TheLevelsDrawListCountsInTheBudget)
{
  auto engine = MakeEngine();
  const LagrangianMesh& m = ZeldovichMesh();
  SetMesh(*engine, m);
  engine->SetTransferFunction(DefaultTransferFunction(m.MeanDensity, m.Box[0] / m.Dims[0]));
  engine->SetCamera(PerspectiveView(m));
  GPURenderSettings s = Settings(64, RenderMode::EmissionAbsorption, 2.0);
  const Image whole = RenderImage(*engine, s);
  const GPUFrameStats& wholeStats = engine->GetLastFrameStats();
  const std::size_t wholeTiles = static_cast<std::size_t>(wholeStats.Tiles);
  s.MemoryBudgetBytes = engine->EstimateBytes(s, true);
  const Image tiled = RenderImage(*engine, s);
  const GPUFrameStats& stats = engine->GetLastFrameStats();
  std::printf("LOD 2 px, budget %zu (EstimateBytes): %d tile(s) (untiled %zu), %zu bytes held\n",
    s.MemoryBudgetBytes, stats.Tiles, wholeTiles, stats.BytesAllocated);
  EXPECT_EQ(wholeTiles, 1u);
  EXPECT_GE(stats.Tiles, 2);
  EXPECT_LE(stats.BytesAllocated, s.MemoryBudgetBytes);
  EXPECT_EQ(std::memcmp(whole.RGBA.data(), tiled.RGBA.data(), whole.RGBA.size() * 16), 0);
  engine->ReleaseGraphicsResources();
}
