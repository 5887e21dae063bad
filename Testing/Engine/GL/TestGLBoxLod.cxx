// Level of detail of Lagrangian boxes on the GPU engine (SetLagrangianBoxes with
// GPURenderSettings::LodPixelError > 0: each box's octree, Core/Mesh/BoxLod.h): a whole-grid
// box set of the grid LOD's root size (16^3) draws the grid LOD's frame bit for bit (same
// tree, same tets, same order); a box set of 8^3 cells in x slabs (what ranks hold) draws
// the CPU box LOD mesh's frame (the exact reference of BuildBoxLodMesh, K above the depth
// complexity) within the tolerances of GLBoxes; mass is conserved; tiles and the
// geometry shader draw the same frame.
#include "GLTestUtilities.h"

#include "Core/Mesh/BoxLod.h"
#include "Core/Mesh/LagrangianBlock.h"
#include "Core/Mesh/LagrangianBoxes.h"
#include "PhaseSpaceLodMesh.h" // the CPU engine's LOD mesh (Rendering, VTK-free)

#include <cstring>

using namespace dstest;

namespace
{

const Snapshot& Scene() { return LoadSnapshot(1); } // z = 3: depth complexity <= 392

/// The snapshot's particles in slab `piece` of `pieces`, as boxes of `edge` cells.
LagrangianBoxSet Boxes(const Snapshot& s, int piece, int pieces, int edge)
{
  const LagrangianBlock block =
    pieces == 1 ? WholeGridBlock(s.Grid) : SlabOfPiece(s.Grid, piece, pieces);
  std::vector<float> xyz(3 * BlockParticleCount(s.Grid, block));
  for (std::size_t local = 0; local < xyz.size() / 3; ++local)
  {
    const glm::vec3& x = s.Particles.Positions[BlockLagrangianIndex(s.Grid, block, local)];
    xyz[3 * local] = x.x;
    xyz[3 * local + 1] = x.y;
    xyz[3 * local + 2] = x.z;
  }
  return BoxesOfBlock(
    xyz.data(), s.Grid, block, s.Particles.BoxSize, s.Particles.ParticleMass, edge);
}

/// All slabs' boxes in one set (a union of ranks' boxes).
LagrangianBoxSet SlabBoxes(const Snapshot& s, int pieces, int edge)
{
  LagrangianBoxSet all = Boxes(s, 0, pieces, edge);
  for (int piece = 1; piece < pieces; ++piece)
  {
    const LagrangianBoxSet more = Boxes(s, piece, pieces, edge);
    for (std::size_t b = 0; b < more.Boxes.size(); ++b)
    {
      all.Append(more.Boxes[b], more.Points.data() + 3 * more.FirstPoint[b]);
    }
  }
  return all;
}

Camera PerspectiveView(const Snapshot& s)
{
  return MakeCamera(glm::dvec3(0.5 * s.Box), { 1.7, 1.2, 1.4 }, 2.6 * s.Box, false, 0.0, 30.0);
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

GPURenderSettings LodSettings(int size, RenderMode mode, double pixelError, int k = 64)
{
  GPURenderSettings s = Settings(size, size, mode, k, 32);
  s.LodPixelError = pixelError;
  return s;
}

} // namespace

TEST(GLBoxLod, WholeGridBoxesDrawTheGridLodsFrame)
{
  const Snapshot& s = Scene();
  auto engine = MakeEngine();
  engine->SetTransferFunction(DefaultTransferFunction(s.MeanDensity, s.Box / 32));
  engine->SetCamera(PerspectiveView(s));
  const LagrangianBoxSet boxes = Boxes(s, 0, 1, 16);
  for (double error : { 4.0, 16.0 })
  {
    const GPURenderSettings settings = LodSettings(64, RenderMode::EmissionAbsorption, error);
    SetLagrangian(*engine, s);
    const Image grid = RenderImage(*engine, settings);
    const std::string gridLevels = Levels(engine->GetLastFrameStats());
    engine->SetLagrangianBoxes(boxes);
    const Image box = RenderImage(*engine, settings);
    const GPUFrameStats stats = engine->GetLastFrameStats();
    const Image full =
      RenderImage(*engine, LodSettings(64, RenderMode::EmissionAbsorption, 0.0));
    const ImageError e = CompareRGBA(box, full);
    std::printf("LodPixelError %g: 16^3 boxes tets per level %s, grid %s, identical %s; box "
                "LOD vs box full %.1f dB\n",
      error, Levels(stats).c_str(), gridLevels.c_str(), Identical(box, grid) ? "yes" : "no",
      e.PSNR);
    EXPECT_EQ(Levels(stats), gridLevels);
    EXPECT_GT(CoarseTets(stats), 0u);
    EXPECT_TRUE(Identical(box, grid)) << error;
    EXPECT_LT(e.PSNR, 60.0) << "the LOD frame must differ from full resolution";
  }
  engine->ReleaseGraphicsResources();
}

// Slabs of 8^3 boxes (2 and 3 slabs: remainder boxes of 5 and 6 planes, whose octrees allow
// fewer levels): the GPU frame against the exact reference of the CPU engine's LOD mesh of
// the same selection, with K above the depth complexity.
TEST(GLBoxLod, SlabBoxesMatchTheCpuBoxLodMesh)
{
  const Snapshot& s = Scene();
  auto engine = MakeEngine();
  const Camera camera = PerspectiveView(s);
  const TransferFunction transfer = DefaultTransferFunction(s.MeanDensity, s.Box / 32);
  engine->SetTransferFunction(transfer);
  engine->SetCamera(camera);
  for (int pieces : { 2, 3 })
  {
    const LagrangianBoxSet boxes = SlabBoxes(s, pieces, 8);
    engine->SetLagrangianBoxes(boxes);
    GPURenderSettings settings = LodSettings(64, RenderMode::EmissionAbsorption, 8.0, 512);
    settings.CollectStatistics = true;
    const Image gpu = RenderImage(*engine, settings);
    const GPUFrameStats stats = engine->GetLastFrameStats();
    EXPECT_EQ(stats.EventsOverflowed, 0u);

    // The CPU engine's mesh of the same choice (its projection, as FrameMesh makes it).
    const BoxLodTree tree = BuildBoxLodTree(boxes);
    const CameraFrame frame = CameraFrame::Make(camera, 64, 64);
    LodProjection projection;
    projection.Eye = frame.Eye;
    projection.Forward = frame.Forward;
    projection.Parallel = frame.Parallel;
    projection.PixelsPerUnit = frame.Height / (2.0 * frame.HalfHeight);
    const LodMesh mesh = BuildBoxLodMesh(boxes, tree, SelectLod(tree.Tree, projection, 8.0));
    ReferenceRenderSettings cpu;
    cpu.Width = cpu.Height = 64;
    const Image reference = RenderReference(mesh.View(), camera, transfer, cpu);
    const ImageError e = CompareRGBA(gpu, reference);
    std::size_t drawn = 0;
    for (std::size_t l = 0; l < stats.TetsDrawnPerLevel.size(); ++l)
    {
      drawn += stats.TetsDrawnPerLevel[l];
    }
    std::printf("%d slabs of 8^3 boxes (%zu boxes), LOD 8 px: tets per level %s (CPU mesh %zu "
                "tets); GPU vs CPU box LOD %.1f dB, %.4f within 1/255\n",
      pieces, boxes.Boxes.size(), Levels(stats).c_str(), mesh.Density.size(), e.PSNR,
      e.FractionWithin1Of255);
    EXPECT_GT(CoarseTets(stats), 0u);
    // The GPU skips nodes outside the view (the CPU mesh has every selected node).
    EXPECT_LE(drawn, mesh.Density.size());
    EXPECT_GT(drawn, mesh.Density.size() * 9 / 10);
    EXPECT_GT(e.PSNR, 45.0);
    EXPECT_GE(e.FractionWithin1Of255, 0.99);
  }
  engine->ReleaseGraphicsResources();
}

// Mass: the parallel column density of a view holding everything, at full resolution and
// at coarse levels, is the particles' mass (each coarse cell carries its fine cells' mass).
TEST(GLBoxLod, MassIsConserved)
{
  const Snapshot& s = Scene();
  auto engine = MakeEngine();
  const Camera camera =
    MakeCamera(glm::dvec3(0.5 * s.Box), { -0.45, 0.8, 0.35 }, 2.5 * s.Box, true, 1.1 * s.Box, 30.0);
  engine->SetCamera(camera);
  engine->SetLagrangianBoxes(SlabBoxes(s, 2, 8));
  const int size = 32;
  const double pixelArea = std::pow(2.0 * camera.ParallelScale / size, 2);
  for (double error : { 0.0, 8.0, 64.0 })
  {
    const double mass =
      Sum(RenderImage(*engine, LodSettings(size, RenderMode::ColumnDensity, error)).ColumnDensity) *
      pixelArea;
    const GPUFrameStats& stats = engine->GetLastFrameStats();
    std::printf("LodPixelError %g: mass rel %+.2e, tets per level %s\n", error,
      mass / s.TotalMass - 1.0, Levels(stats).c_str());
    EXPECT_LT(std::abs(mass / s.TotalMass - 1.0), 1e-3) << error;
    if (error >= 64.0)
    {
      EXPECT_GT(CoarseTets(stats), 0u);
    }
  }
  engine->ReleaseGraphicsResources();
}

// Per tile the nodes are culled from the same whole-image choice: tiles equal the untiled
// frame; and the geometry shader (no set-up pre-pass) builds the same tets.
TEST(GLBoxLod, TiledAndGeometryShaderFramesEqualTheFrame)
{
  const Snapshot& s = Scene();
  auto engine = MakeEngine();
  engine->SetTransferFunction(DefaultTransferFunction(s.MeanDensity, s.Box / 32));
  engine->SetCamera(PerspectiveView(s));
  engine->SetLagrangianBoxes(SlabBoxes(s, 2, 8));
  GPURenderSettings settings = LodSettings(64, RenderMode::EmissionAbsorption, 8.0);
  const Image whole = RenderImage(*engine, settings);
  GPURenderSettings tiled = settings;
  tiled.MemoryBudgetBytes = BudgetForTiles(*engine, settings, 6);
  const Image tiles = RenderImage(*engine, tiled);
  const int tileCount = engine->GetLastFrameStats().Tiles;
  GPURenderSettings geometry = settings;
  geometry.SetUpPrePass = false;
  const Image shader = RenderImage(*engine, geometry);
  std::printf("box LOD: %d tiles identical %s; geometry shader identical %s (%.1f dB)\n",
    tileCount, Identical(tiles, whole) ? "yes" : "no", Identical(shader, whole) ? "yes" : "no",
    CompareRGBA(shader, whole).PSNR);
  EXPECT_GE(tileCount, 4);
  EXPECT_TRUE(Identical(tiles, whole));
  EXPECT_GT(CompareRGBA(shader, whole).PSNR, 60.0);
  engine->ReleaseGraphicsResources();
}
