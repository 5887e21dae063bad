// Tile-based rendering under GPURenderSettings::MemoryBudgetBytes: a budget that forces
// several tiles gives the same image as the whole-image frame (every pixel keeps its ray;
// bit-identical on llvmpipe, whose per-pixel fragment order does not depend on the tile),
// holds no more than the budget, and a budget below one pixel row fails clearly.
#include "GLTestUtilities.h"
#include "HostFramebuffer.h"

#include <epoxy/gl.h>

#include <cstring>

using namespace dstest;

namespace
{

/// A budget that leaves room for about 1/`parts` of the image's per-pixel buffers.
std::size_t BudgetForParts(
  const PhaseSpaceGLEngine& engine, GPURenderSettings s, bool offscreen, int parts)
{
  const std::size_t whole = engine.EstimateBytes(s, offscreen);
  s.Width = s.Height = 0;
  const std::size_t fixed = engine.EstimateBytes(s, offscreen);
  return fixed + (whole - fixed) / parts;
}

/// Renders whole and tiled (budget for ~1/parts of the pixels) and compares.
void ExpectTiledIdentical(
  PhaseSpaceGLEngine& engine, const GPURenderSettings& whole, int parts, const char* what)
{
  const Image reference = RenderImage(engine, whole);
  const GPUFrameStats wholeStats = engine.GetLastFrameStats();
  EXPECT_EQ(wholeStats.Tiles, 1) << what;
  GPURenderSettings tiled = whole;
  tiled.MemoryBudgetBytes = BudgetForParts(engine, whole, true, parts);
  const Image image = RenderImage(engine, tiled);
  const GPUFrameStats& stats = engine.GetLastFrameStats();
  const bool same = Identical(image, reference);
  std::printf("%-40s tiles %d, bytes %zu (budget %zu, untiled %zu), identical %s\n", what,
    stats.Tiles, stats.BytesAllocated, tiled.MemoryBudgetBytes, wholeStats.BytesAllocated,
    same ? "yes" : "no");
  EXPECT_GE(stats.Tiles, 4) << what;
  EXPECT_LE(stats.Tiles, 9) << what;
  EXPECT_LE(stats.BytesAllocated, tiled.MemoryBudgetBytes) << what;
  EXPECT_TRUE(same) << what;
  if (whole.Mode == RenderMode::EmissionAbsorption)
  {
    EXPECT_EQ(stats.MaxEventsPerPixel, wholeStats.MaxEventsPerPixel) << what;
    EXPECT_EQ(stats.FragmentsTotal, wholeStats.FragmentsTotal) << what;
    EXPECT_EQ(stats.EventsOverflowed, wholeStats.EventsOverflowed) << what;
  }
  if (!same)
  {
    double worst = 0.0;
    for (std::size_t p = 0; p < image.ColumnDensity.size(); ++p)
    {
      worst =
        std::max(worst, std::abs(double(image.ColumnDensity[p]) - reference.ColumnDensity[p]));
    }
    std::printf(
      "  max column difference %.3e, RGBA PSNR %.1f\n", worst, CompareRGBA(image, reference).PSNR);
  }
}

Camera Perspective()
{
  return MakeCamera(glm::dvec3(0.5), { 0.8, -0.55, 0.43 }, 2.5, false, 0.6, 35.0);
}

Camera Parallel()
{
  return MakeCamera(glm::dvec3(0.5), { -0.3, 0.7, 0.61 }, 2.0, true, 0.62, 30.0, { 0.1, 0.0, 1.0 });
}

} // namespace

TEST(GLTiles, SyntheticTiledEqualsUntiled)
{
  auto engine = MakeEngine();
  const Mesh mesh = RandomMesh(400, 7, 0.15);
  SetMesh(*engine, mesh);
  engine->SetTransferFunction(SyntheticTransferFunction());
  for (const Camera& camera : { Perspective(), Parallel() })
  {
    engine->SetCamera(camera);
    const char* kind = camera.Parallel ? "parallel" : "perspective";
    // EA with K covering the depth complexity, and with overflow into the grid.
    ExpectTiledIdentical(*engine, Settings(96, 80, RenderMode::EmissionAbsorption, 256, 32), 6,
      (std::string("EA K=256 ") + kind).c_str());
    ExpectTiledIdentical(*engine, Settings(96, 80, RenderMode::EmissionAbsorption, 4, 32), 6,
      (std::string("EA K=4 (overflow) ") + kind).c_str());
    ExpectTiledIdentical(*engine, Settings(96, 80, RenderMode::ColumnDensity, 16, 16), 5,
      (std::string("column density ") + kind).c_str());
    GPURenderSettings faces = Settings(96, 80, RenderMode::EmissionAbsorption, 256, 32);
    faces.RectangleCoverage = false;
    const Image whole = RenderImage(*engine, faces);
    faces.MemoryBudgetBytes = BudgetForParts(*engine, faces, true, 6);
    const Image tiled = RenderImage(*engine, faces);
    // Front faces go through the rasteriser's snapping in the tile's coordinates: not
    // promised bit-identical, only equal to within the snapping's slivers.
    const ImageError e = CompareRGBA(tiled, whole);
    std::printf("front faces %-12s: tiles %d, identical %s, PSNR %.1f, within 1/255 %.5f\n", kind,
      engine->GetLastFrameStats().Tiles, Identical(tiled, whole) ? "yes" : "no", e.PSNR,
      e.FractionWithin1Of255);
    EXPECT_GE(e.FractionWithin1Of255, 0.999);
  }
  engine->ReleaseGraphicsResources();
}

TEST(GLTiles, SnapshotLagrangianTiledEqualsUntiled)
{
  auto engine = MakeEngine();
  const Snapshot& snap = LoadSnapshot(1);
  ShowSnapshot(*engine, snap, { 1.7, 1.2, 1.4 }, 2.6);
  const glm::dvec3 centre(0.5 * snap.Box);
  ExpectTiledIdentical(*engine, Settings(48, 40, RenderMode::EmissionAbsorption, 512, 32), 8,
    "snapshot_001 Lagrangian EA K=512");
  engine->SetCamera(
    MakeCamera(centre, { -0.45, 0.8, 0.35 }, 2.5 * snap.Box, true, 0.72 * snap.Box));
  ExpectTiledIdentical(*engine, Settings(48, 40, RenderMode::ColumnDensity, 16, 16), 8,
    "snapshot_001 Lagrangian column (parallel)");
  engine->ReleaseGraphicsResources();
}

// A full-resolution Lagrangian frame draws the grid as its fixed level-0 nodes, each tile
// those whose bounds may touch it (GPURenderSettings::CullFullResolutionPerTile): the tiles
// submit fewer tets than every tile drawing the grid, the frame is the untiled one bit for
// bit (TiledEqualsUntiled above), and the nodes' order changes only the float sums' order
// against the grid's cell order: the same chords, colours within 1/255, columns within 1e-6.
TEST(GLTiles, TilesDrawOnlyTheGridNodesThatMayTouchThem)
{
  auto engine = MakeEngine();
  const Snapshot& snap = LoadSnapshot(1);
  ShowSnapshot(*engine, snap, { 1.7, 1.2, 1.4 }, 2.6);
  GPURenderSettings s = Settings(64, 56, RenderMode::EmissionAbsorption, 512, 32);
  s.CollectStatistics = true;
  GPURenderSettings tiled = s;
  tiled.MemoryBudgetBytes = BudgetForParts(*engine, s, true, 6);
  const Image culled = RenderImage(*engine, tiled);
  const int tiles = engine->GetLastFrameStats().Tiles;
  const std::size_t culledTets = TetsSubmitted(engine->GetLastFrameStats());
  const GPUFrameStats culledStats = engine->GetLastFrameStats();
  tiled.CullFullResolutionPerTile = false;
  const Image everyCell = RenderImage(*engine, tiled);
  const std::size_t everyTets = TetsSubmitted(engine->GetLastFrameStats());
  const GPUFrameStats everyStats = engine->GetLastFrameStats();
  // Its own tiles: without the nodes' draw list (32 bytes a node) the budget may leave room
  // for fewer.
  const int everyTiles = everyStats.Tiles;
  const ImageError e = CompareRGBA(culled, everyCell);
  const ColumnDifference column = CompareColumns(culled, everyCell);
  std::printf("%d tiles: %zu tets submitted with the nodes culled per tile; %d tiles, %zu "
              "without; colours %.1f dB, %.5f within 1/255, column max diff %.2e of the peak\n",
    tiles, culledTets, everyTiles, everyTets, e.PSNR, e.FractionWithin1Of255,
    column.MaxAbs / column.Peak);
  EXPECT_GE(tiles, 4);
  EXPECT_GE(everyTiles, 4);
  EXPECT_EQ(everyTets, static_cast<std::size_t>(everyTiles) * TetsPerCell * 32u * 32u * 32u);
  EXPECT_LT(culledTets, everyTets * 3 / 4);
  EXPECT_EQ(culledStats.FragmentsTotal, everyStats.FragmentsTotal);
  EXPECT_EQ(culledStats.MaxEventsPerPixel, everyStats.MaxEventsPerPixel);
  EXPECT_EQ(e.FractionWithin1Of255, 1.0);
  EXPECT_LT(column.MaxAbs, 1e-6 * column.Peak);
  engine->ReleaseGraphicsResources();
}

// Render() into a host framebuffer at a viewport offset: tiles resolve into their own
// rectangles of the viewport; the result is the untiled frame's.
TEST(GLTiles, OnScreenTiledEqualsUntiled)
{
  auto engine = MakeEngine();
  const Mesh mesh = RandomMesh(400, 7, 0.15);
  SetMesh(*engine, mesh);
  engine->SetTransferFunction(SyntheticTransferFunction());
  engine->SetCamera(Perspective());
  const int fw = 120, fh = 100;
  HostFramebuffer host(fw, fh);
  auto frame = [&](RenderMode mode, bool tiled, int& tiles)
  {
    const float grey[4] = { 0.2f, 0.3f, 0.4f, 1.0f };
    host.BindAndClear(grey);
    GPURenderSettings s = Settings(96, 80, mode, 256, 32);
    s.ViewportX = 13;
    s.ViewportY = 7;
    if (tiled)
    {
      s.MemoryBudgetBytes = BudgetForParts(*engine, s, false, 6);
    }
    std::string error;
    EXPECT_TRUE(engine->Render(s, error)) << error;
    tiles = engine->GetLastFrameStats().Tiles;
    EXPECT_LE(engine->GetLastFrameStats().BytesAllocated, s.MemoryBudgetBytes);
    return host.Read();
  };
  for (RenderMode mode : { RenderMode::EmissionAbsorption, RenderMode::ColumnDensity })
  {
    int wholeTiles = 0, tiles = 0;
    const std::vector<glm::vec4> whole = frame(mode, false, wholeTiles);
    const std::vector<glm::vec4> tiled = frame(mode, true, tiles);
    const bool same =
      std::memcmp(whole.data(), tiled.data(), whole.size() * sizeof(glm::vec4)) == 0;
    std::printf("Render() %s: tiles %d vs %d, identical %s\n",
      mode == RenderMode::ColumnDensity ? "column" : "EA", tiles, wholeTiles, same ? "yes" : "no");
    EXPECT_EQ(wholeTiles, 1);
    EXPECT_GE(tiles, 4);
    EXPECT_TRUE(same);
  }
  engine->ReleaseGraphicsResources();
}

TEST(GLTiles, BudgetBelowOneRowFailsClearly)
{
  auto engine = MakeEngine();
  const Mesh mesh = RandomMesh(50, 3, 0.15);
  SetMesh(*engine, mesh);
  engine->SetTransferFunction(SyntheticTransferFunction());
  engine->SetCamera(Perspective());
  GPURenderSettings s = Settings(96, 80, RenderMode::EmissionAbsorption, 64, 32);
  GPURenderSettings none = s;
  none.Width = none.Height = 0;
  const std::size_t fixed = engine->EstimateBytes(none, true);
  GPURenderSettings oneRow = s;
  oneRow.Height = 1;
  const std::size_t row = engine->EstimateBytes(oneRow, true) - fixed;
  s.MemoryBudgetBytes = fixed + row - 1;
  Image image;
  std::string error;
  EXPECT_FALSE(engine->RenderToImage(s, image, error));
  std::printf("error: %s\n", error.c_str());
  EXPECT_NE(error.find("MemoryBudgetBytes"), std::string::npos);
  EXPECT_NE(error.find("pixel row"), std::string::npos);
  // Exactly one row fits: 80 tiles of one row each, same image as untiled.
  s.MemoryBudgetBytes = fixed + row;
  EXPECT_TRUE(engine->RenderToImage(s, image, error)) << error;
  EXPECT_EQ(engine->GetLastFrameStats().Tiles, 80);
  GPURenderSettings whole = s;
  whole.MemoryBudgetBytes = GPURenderSettings().MemoryBudgetBytes;
  EXPECT_TRUE(Identical(image, RenderImage(*engine, whole)));
  EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR));
  engine->ReleaseGraphicsResources();
}

// A storage-buffer limit far below the mesh and the image (the llvmpipe limit, 128 MiB, is
// what stops 256^3 particles in one buffer): the positions are split across buffers, the
// image is tiled and the set-up pre-pass runs in small batches, and the result is the same
// image, with the pre-pass and with the geometry shader. Over 4 position buffers the
// geometry is refused with a message that says why.
TEST(GLTiles, SmallStorageBuffersGiveTheSameImage)
{
  const Snapshot& snap = LoadSnapshot(2);
  const std::size_t positionBytes = 12 * snap.Particles.Size(); // 384 KiB
  auto whole = MakeEngine();
  auto split = MakeEngine();
  // 2 position buffers; one set-up work group of records (144 KiB) per batch.
  split->SetMaximumStorageBufferBytes(positionBytes / 2 + 1024);
  for (PhaseSpaceGLEngine* engine : { whole.get(), split.get() })
  {
    ShowSnapshot(*engine, snap, { 0.6, 1.1, -0.7 }, 2.4);
  }
  for (bool prePass : { true, false })
  {
    for (RenderMode mode : { RenderMode::EmissionAbsorption, RenderMode::ColumnDensity })
    {
      GPURenderSettings s = Settings(64, 48, mode, 8, 16);
      s.SetUpPrePass = prePass;
      const Image reference = RenderImage(*whole, s);
      const Image image = RenderImage(*split, s);
      const int tiles = split->GetLastFrameStats().Tiles;
      const bool same = Identical(image, reference);
      std::printf("%s, %s: split tiles %d, column sum %.6g, identical %s\n",
        prePass ? "pre-pass" : "geometry shader",
        mode == RenderMode::ColumnDensity ? "column" : "EA", tiles, Sum(image.ColumnDensity),
        same ? "yes" : "no");
      EXPECT_TRUE(same);
      EXPECT_GT(Sum(image.ColumnDensity), 0.0);
      if (mode == RenderMode::EmissionAbsorption)
      {
        EXPECT_GE(tiles, 2); // 448 B of grid per pixel: 3 k pixels do not fit 193 KiB
      }
    }
  }
  EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR));

  auto tooSmall = MakeEngine();
  tooSmall->SetMaximumStorageBufferBytes(positionBytes / 5); // would need 6 buffers
  SetLagrangian(*tooSmall, snap);
  tooSmall->SetTransferFunction(DefaultTransferFunction(snap.MeanDensity, snap.Box / 32));
  tooSmall->SetCamera(
    MakeCamera(glm::dvec3(0.5 * snap.Box), { 0.6, 1.1, -0.7 }, 2.4 * snap.Box, false, 0.0, 30.0));
  Image image;
  std::string error;
  EXPECT_FALSE(
    tooSmall->RenderToImage(Settings(16, 16, RenderMode::ColumnDensity, 8, 16), image, error));
  std::printf("over 4 buffers: %s\n", error.c_str());
  EXPECT_NE(error.find("particle positions"), std::string::npos);
  EXPECT_NE(error.find("storage buffer"), std::string::npos);
  for (PhaseSpaceGLEngine* engine : { whole.get(), split.get(), tooSmall.get() })
  {
    engine->ReleaseGraphicsResources();
  }
}
