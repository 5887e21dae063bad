// The set-up pre-pass (GPURenderSettings::SetUpPrePass: tets built in a compute pass, drawn
// as their grown convex hulls without a geometry shader) against the geometry shader it
// replaces, which draws bounding rectangles. Both build each tet with the same functions
// (tetsetup.glsl) and draw in the same order, and both coverages hold every pixel centre
// whose ray meets the tet (the fragment's exact test drops the rest), so on llvmpipe, whose
// per-pixel fragment order follows the draw order, the images must be bit-identical: Lagrangian and
// generic meshes, perspective (eye outside, and inside the mesh, where tets straddle the eye plane
// and cover the whole tile) and parallel cameras, the k-buffer with and without overflow, column
// density, tiles, level of detail, a mesh big enough to need several set-up batches, and tets made
// to test the hull's margin (corners and edges on pixel centres, slivers).
#include "GLTestUtilities.h"

#include "Core/ICs/ZeldovichGenerator.h"
#include "EngineLayout.h"

#include <epoxy/gl.h>

#include <cstring>
#include <random>

using namespace dstest;

namespace
{

/// Renders with the geometry shader and with the pre-pass; both must agree bit for bit,
/// and the frame must not be empty (so the comparison means something).
void ExpectSameAsGeometryShader(PhaseSpaceGLEngine& engine, GPURenderSettings s, const char* what)
{
  const FramesOffAndOn frames = RenderOffAndOn(engine, s, &GPURenderSettings::SetUpPrePass);
  const Image& reference = frames.Off;
  const GPUFrameStats& referenceStats = frames.OffStats;
  const Image& image = frames.On;
  const GPUFrameStats& stats = frames.OnStats;
  const bool same = Identical(image, reference);
  const double mass = Sum(image.ColumnDensity);
  std::printf("%-48s tiles %d, fragments %zu, column sum %.6g, identical %s\n", what, stats.Tiles,
    stats.FragmentsTotal, mass, same ? "yes" : "no");
  EXPECT_TRUE(same) << what;
  EXPECT_GT(mass, 0.0) << what;
  EXPECT_EQ(stats.Tiles, referenceStats.Tiles) << what;
  if (s.Mode == RenderMode::EmissionAbsorption)
  {
    EXPECT_GT(stats.FragmentsTotal, 0u) << what;
    EXPECT_EQ(stats.FragmentsTotal, referenceStats.FragmentsTotal) << what;
    EXPECT_EQ(stats.EventsOverflowed, referenceStats.EventsOverflowed) << what;
    EXPECT_EQ(stats.MaxEventsPerPixel, referenceStats.MaxEventsPerPixel) << what;
  }
  EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR)) << what;
}

void ExpectModesSame(PhaseSpaceGLEngine& engine, const std::string& what)
{
  ExpectSameAsGeometryShader(engine, Settings(64, 48, RenderMode::EmissionAbsorption, 512, 32),
    (what + ", EA K=512").c_str());
  ExpectSameAsGeometryShader(engine, Settings(64, 48, RenderMode::EmissionAbsorption, 4, 16),
    (what + ", EA K=4 (overflow)").c_str());
  ExpectSameAsGeometryShader(engine, Settings(64, 48, RenderMode::ColumnDensity, 16, 16),
    (what + ", column density").c_str());
}

} // namespace

TEST(GLSetUpPrePass, CapabilityPresentHere)
{
  // Mesa llvmpipe and NVIDIA both have it; without it the engine falls back silently, so
  // the comparisons below would compare the geometry shader with itself.
  auto engine = MakeEngine();
  EXPECT_TRUE(engine->GetCapabilities().SetUpPrePass) << engine->GetCapabilities().Renderer;
  engine->ReleaseGraphicsResources();
}

TEST(GLSetUpPrePass, SnapshotMatchesGeometryShader)
{
  auto engine = MakeEngine();
  const Snapshot& snap = LoadSnapshot(3);
  const glm::dvec3 centre(0.5 * snap.Box);
  for (bool lagrangian : { true, false })
  {
    if (lagrangian)
    {
      SetLagrangian(*engine, snap);
    }
    else
    {
      SetGeneric(*engine, snap);
    }
    engine->SetTransferFunction(DefaultTransferFunction(snap.MeanDensity, snap.Box / 32));
    const std::string kind = lagrangian ? "Lagrangian" : "generic";
    engine->SetCamera(MakeCamera(centre, { 1.7, 1.2, 1.4 }, 2.6 * snap.Box, false, 0.0, 30.0));
    ExpectModesSame(*engine, kind + " perspective");
    // The eye inside the box: tets straddling the eye plane cover the whole tile.
    engine->SetCamera(MakeCamera(centre, { 0.3, -0.2, 0.9 }, 0.2 * snap.Box, false, 0.0, 60.0));
    ExpectModesSame(*engine, kind + " eye inside");
    engine->SetCamera(
      MakeCamera(centre, { -0.45, 0.8, 0.35 }, 2.5 * snap.Box, true, 0.72 * snap.Box));
    ExpectSameAsGeometryShader(*engine, Settings(64, 48, RenderMode::EmissionAbsorption, 8, 16),
      (kind + " parallel, EA K=8").c_str());
  }
  engine->ReleaseGraphicsResources();
}

TEST(GLSetUpPrePass, TilesAndLevelOfDetailMatchGeometryShader)
{
  auto engine = MakeEngine();
  const Snapshot& snap = LoadSnapshot(2);
  ShowSnapshot(*engine, snap, { 0.6, 1.1, -0.7 }, 2.4);
  GPURenderSettings s = Settings(80, 64, RenderMode::EmissionAbsorption, 8, 16);
  GPURenderSettings none = s;
  none.Width = none.Height = 0;
  const std::size_t fixed = engine->EstimateBytes(none, true);
  GPURenderSettings tiled = s;
  tiled.MemoryBudgetBytes = fixed + (engine->EstimateBytes(s, true) - fixed) / 5;
  ExpectSameAsGeometryShader(*engine, tiled, "tiled, EA K=8");
  EXPECT_GE(engine->GetLastFrameStats().Tiles, 4);
  GPURenderSettings lod = s;
  lod.LodPixelError = 6.0;
  ExpectSameAsGeometryShader(*engine, lod, "LOD 6 px, EA K=8");
  std::size_t coarse = 0;
  for (std::size_t l = 1; l < engine->GetLastFrameStats().TetsDrawnPerLevel.size(); ++l)
  {
    coarse += engine->GetLastFrameStats().TetsDrawnPerLevel[l];
  }
  EXPECT_GT(coarse, 0u) << "the LOD case should draw coarse levels";
  lod.MemoryBudgetBytes = tiled.MemoryBudgetBytes;
  ExpectSameAsGeometryShader(*engine, lod, "LOD 6 px, tiled, EA K=8");
  engine->ReleaseGraphicsResources();
}

// 64^3 particles: 1.57 M tets, more than one set-up batch (at most 2^19 tets), so the
// k-buffer pass sets its batches up again after the depth-range pass.
TEST(GLSetUpPrePass, SeveralBatchesMatchGeometryShader)
{
  ZeldovichParameters parameters;
  parameters.GridSize = 64;
  parameters.ScaleFactor = 0.5; // z = 1
  ParticleSet particles = GenerateZeldovich(parameters);
  // Sorts the particles into Lagrangian order in place.
  const LagrangianGrid grid = SortIntoLagrangianOrder(particles, { 0, 0, 0 }, "Zel'dovich");
  const int dims[3] = { grid.Dims[0], grid.Dims[1], grid.Dims[2] };
  auto engine = MakeEngine();
  const double box = particles.BoxSize[0];
  const double tetMass = particles.ParticleMass / TetsPerCell;
  engine->SetLagrangianParticles(
    reinterpret_cast<const float*>(particles.Positions.data()), dims, particles.BoxSize, tetMass);
  const double mean = particles.ParticleMass * particles.Size() / (box * box * box);
  engine->SetTransferFunction(DefaultTransferFunction(mean, box / 64));
  engine->SetCamera(
    MakeCamera(glm::dvec3(0.5 * box), { 0.8, -0.55, 0.43 }, 2.5 * box, false, 0.0, 30.0));
  ExpectSameAsGeometryShader(
    *engine, Settings(32, 24, RenderMode::EmissionAbsorption, 4, 16), "Zel'dovich 64^3, EA K=4");
  engine->ReleaseGraphicsResources();
}

// Tets whose projections put corners exactly on pixel centres and edges through rows of
// them, slivers a fraction of a pixel thin and needles: where a coverage polygon without
// its margin, or with a wrong hull, would lose pixels. A parallel camera down -z over the
// unit square at 64 x 64 puts pixel centres at (i + 0.5) / 64, exact in float.
TEST(GLSetUpPrePass, CoverageHullKeepsPixelCentresOnItsEdges)
{
  std::mt19937_64 random(20261224);
  std::uniform_int_distribution<int> cell(4, 59), step(-6, 6);
  std::uniform_real_distribution<double> depth(0.2, 0.8), unit(0.0, 1.0);
  const auto centre = [](int i) { return (i + 0.5) / 64.0; };
  Mesh mesh;
  for (int t = 0; t < 400; ++t)
  {
    const int i = cell(random), j = cell(random);
    glm::dvec3 corners[4];
    corners[0] = { centre(i), centre(j), depth(random) };
    corners[1] = { centre(i + step(random)), centre(j + step(random)), depth(random) };
    corners[2] = { centre(i + step(random)), centre(j + step(random)), depth(random) };
    const int kind = t % 4;
    if (kind == 0) // all four corners on pixel centres
    {
      corners[3] = { centre(i + step(random)), centre(j + step(random)), depth(random) };
    }
    else if (kind == 1) // a sliver: the fourth corner 1e-7 to 1e-1 of the size off the face
    {
      const glm::dvec3 normal =
        glm::normalize(glm::cross(corners[1] - corners[0], corners[2] - corners[0]));
      const double a = unit(random), b = unit(random) * (1.0 - a);
      corners[3] = corners[0] + a * (corners[1] - corners[0]) + b * (corners[2] - corners[0]) +
        0.1 * std::pow(10.0, -6.0 * unit(random)) * normal;
    }
    else if (kind == 2) // the fourth corner projects onto corner 0 (a triangle's hull)
    {
      corners[3] = { corners[0].x, corners[0].y, depth(random) };
    }
    else // a needle: three corners close together on a pixel centre, one far
    {
      corners[1] = corners[0] + glm::dvec3(2e-5, -1e-5, 0.1);
      corners[2] = corners[0] + glm::dvec3(-1e-5, 3e-5, 0.2);
      corners[3] = { centre(i + 2 * step(random)), centre(j + 2 * step(random)), depth(random) };
    }
    if (std::abs(glm::dot(corners[1] - corners[0],
          glm::cross(corners[2] - corners[0], corners[3] - corners[0]))) > 1e-14)
    {
      mesh.AddTet(corners, 0.5 + 4.0 * unit(random));
    }
  }
  auto engine = MakeEngine();
  SetMesh(*engine, mesh);
  engine->SetTransferFunction(SyntheticTransferFunction());
  engine->SetCamera(
    MakeCamera({ 0.5, 0.5, 0.5 }, { 0.0, 0.0, 1.0 }, 2.0, true, 0.5, 30.0, { 0.0, 1.0, 0.0 }));
  ExpectSameAsGeometryShader(*engine, Settings(64, 64, RenderMode::EmissionAbsorption, 512, 16),
    "pixel-centre tets, parallel, EA K=512");
  ExpectSameAsGeometryShader(*engine, Settings(64, 64, RenderMode::EmissionAbsorption, 2, 16),
    "pixel-centre tets, parallel, EA K=2 (overflow)");
  // Perspective from straight above: the corners no longer sit on centres exactly, but the
  // slivers and needles stay.
  engine->SetCamera(
    MakeCamera({ 0.5, 0.5, 0.5 }, { 0.0, 0.0, 1.0 }, 2.0, false, 0.0, 28.0, { 0.0, 1.0, 0.0 }));
  ExpectSameAsGeometryShader(*engine, Settings(64, 64, RenderMode::EmissionAbsorption, 512, 16),
    "pixel-centre tets, perspective, EA K=512");
  engine->ReleaseGraphicsResources();
}

// The set-up batches the memory budget holds (TetRasterizer::SetSpareSetUpBytes). With
// room for all of them the k-buffer pass's two draws reuse the depth-range pass's records,
// so each tile sets every batch up once; with room for the first batch only, each of the
// three tet draws sets every batch up again; in between the first batches are kept. The
// frames must be bit-identical whatever the budget, and the engine must stay within it.
TEST(GLSetUpPrePass, HeldBatchesDrawTheSameFrame)
{
  const Snapshot& snap = LoadSnapshot(2);
  auto engine = MakeEngine();
  // Storage buffers of 4 set-up work groups: 32^3 cells in 32 batches of 1024 cells (the
  // 384 KiB of positions still fit one buffer).
  const std::size_t groupCells = layout::SetUpGroup;
  const std::size_t batchBytes = 4 * groupCells * TetsPerCell * layout::SetUpRecordBytes;
  engine->SetMaximumStorageBufferBytes(batchBytes);
  ShowSnapshot(*engine, snap, { 0.6, 1.1, -0.7 }, 2.4);
  const std::size_t batches = snap.Particles.Size() / (4 * groupCells);
  ASSERT_EQ(batches, 32u);
  GPURenderSettings s = Settings(64, 48, RenderMode::EmissionAbsorption, 8, 16);
  // Every tile sets up the whole grid (no culling of its nodes per tile), so that each tile
  // has all 32 batches.
  s.CullFullResolutionPerTile = false;
  const Image reference = RenderImage(*engine, s); // the default budget holds every batch
  const GPUFrameStats all = engine->GetLastFrameStats();
  std::printf("default budget: %d tiles, %zu batches run, %zu B held\n", all.Tiles,
    all.SetUpBatchesRun, all.BytesAllocated);
  EXPECT_GT(Sum(reference.ColumnDensity), 0.0);
  EXPECT_EQ(all.SetUpBatchesRun, batches * all.Tiles);
  // From the default frame's bytes down to those of the frame with one batch (a batch is
  // its records and 4 draw commands), five batches at a time.
  const std::size_t batchHeld = batchBytes + 4 * layout::SetUpCommandBytes;
  const std::size_t least = all.BytesAllocated - (batches - 1) * batchHeld;
  std::vector<std::size_t> budgets;
  for (std::size_t dropped = 0; dropped + 1 < batches; dropped += 5)
  {
    budgets.push_back(all.BytesAllocated - dropped * batchHeld);
  }
  budgets.push_back(least);
  std::size_t most = 0;
  bool between = false;
  int frames = 0;
  for (const std::size_t budget : budgets)
  {
    s.MemoryBudgetBytes = budget;
    const Image image = RenderImage(*engine, s);
    ++frames;
    const GPUFrameStats& stats = engine->GetLastFrameStats();
    const std::size_t once = batches * static_cast<std::size_t>(stats.Tiles);
    std::printf("%zu B: %d tiles, %zu batches run, %zu B held\n", budget, stats.Tiles,
      stats.SetUpBatchesRun, stats.BytesAllocated);
    EXPECT_TRUE(Identical(image, reference)) << budget << " B";
    EXPECT_LE(stats.BytesAllocated, budget);
    EXPECT_GE(stats.SetUpBatchesRun, once);
    EXPECT_LE(stats.SetUpBatchesRun, 3 * once);
    between = between || (stats.SetUpBatchesRun > once && stats.SetUpBatchesRun < 3 * once);
    if (stats.SetUpBatchesRun == 3 * once)
    {
      most = stats.SetUpBatchesRun;
    }
  }
  EXPECT_EQ(most, 3 * batches * all.Tiles) << "the least budget must set every batch up per draw";
  EXPECT_GT(frames, 3);
  EXPECT_TRUE(between) << "no budget kept some batches but not all";
  EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR));
  engine->ReleaseGraphicsResources();
}
