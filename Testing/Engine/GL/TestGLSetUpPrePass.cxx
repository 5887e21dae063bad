// The set-up pre-pass (GPURenderSettings::SetUpPrePass: tets built in a compute pass, drawn
// as rectangles without a geometry shader) against the geometry shader it replaces. Both
// build each tet with the same functions (tetsetup.glsl) and draw the same rectangles in
// the same order, so on llvmpipe, whose per-pixel fragment order follows the draw order,
// the images must be bit-identical: Lagrangian and generic meshes, perspective (eye
// outside, and inside the mesh, where tets straddle the eye plane and cover the whole
// tile) and parallel cameras, the k-buffer with and without overflow, column density,
// tiles, level of detail, and a mesh big enough to need several set-up batches.
#include "GLTestUtilities.h"

#include "Core/ICs/ZeldovichGenerator.h"

#include <epoxy/gl.h>

#include <cstring>

using namespace dstest;

namespace
{

/// Renders with the geometry shader and with the pre-pass; both must agree bit for bit,
/// and the frame must not be empty (so the comparison means something).
void ExpectSameAsGeometryShader(PhaseSpaceGLEngine& engine, GPURenderSettings s, const char* what)
{
  s.SetUpPrePass = false;
  const Image reference = RenderImage(engine, s);
  const GPUFrameStats referenceStats = engine.GetLastFrameStats();
  s.SetUpPrePass = true;
  const Image image = RenderImage(engine, s);
  const GPUFrameStats& stats = engine.GetLastFrameStats();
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
