// The GPU engine's Lagrangian boxes (PhaseSpaceGLEngine::SetLagrangianBoxes): a set of
// boxes covering the grid draws what the whole-grid Lagrangian path draws for the same
// cells, for boxes of several edge sizes, some wrapping across the periodic boundary, on
// the real z = 0 snapshot and on a Zel'dovich set: bit-identical where the per-pixel sums
// do not depend on the tets' order (K covering the depth complexity, the parallel mass
// map's integer sums), otherwise to float rounding; and as close to the CPU reference of
// the explicit mesh as the whole-grid path. The same with a brick, tiled == untiled,
// through the geometry shader and with the points split across storage buffers; the mass
// in view equals the mesh's; a set with one box missing does not match (negative control);
// a malformed set fails with a message naming the box.
#include "GLTestUtilities.h"

#include "Core/ICs/ZeldovichGenerator.h"
#include "Core/Mesh/LagrangianBlock.h"
#include "Core/Render/RayBrick.h"
#include "Testing/Core/Render/BrickCompositing.h"

#include <array>
#include <cstdlib>
#include <cstring>

using namespace dstest;

namespace
{

/// A Lagrangian mesh that owns its particles (Lagrangian order) and its explicit tets.
struct GridMesh
{
  const char* Name = "";
  std::vector<float> Positions;
  LagrangianGrid Grid;
  double Box[3] = { 0, 0, 0 };
  double TetMass = 0.0;
  double MeanDensity = 0.0;
  double TotalMass = 0.0;
  PhaseSpaceMesh Tets;
};

GridMesh FromParticles(const char* name, ParticleSet particles)
{
  GridMesh m;
  m.Name = name;
  m.Grid = SortIntoLagrangianOrder(particles, { 0, 0, 0 }, name);
  m.Tets = BuildPhaseSpaceMesh(particles, m.Grid);
  const float* xyz = reinterpret_cast<const float*>(particles.Positions.data());
  m.Positions.assign(xyz, xyz + 3 * particles.Size());
  for (int a = 0; a < 3; ++a)
  {
    m.Box[a] = particles.BoxSize[a];
  }
  m.TetMass = particles.ParticleMass / TetsPerCell;
  m.TotalMass = particles.ParticleMass * static_cast<double>(particles.Size());
  m.MeanDensity = m.TotalMass / (m.Box[0] * m.Box[1] * m.Box[2]);
  return m;
}

/// The explicit mesh's mass: sum of density x |volume| over its tets.
double MeshMass(const PhaseSpaceMesh& mesh)
{
  double mass = 0.0;
  for (std::size_t t = 0; t < mesh.Density.size(); ++t)
  {
    glm::dvec3 c[4];
    for (int v = 0; v < 4; ++v)
    {
      const std::size_t p = mesh.Connectivity[4 * t + v];
      c[v] = { mesh.Points[3 * p], mesh.Points[3 * p + 1], mesh.Points[3 * p + 2] };
    }
    mass += mesh.Density[t] *
      std::abs(glm::dot(c[1] - c[0], glm::cross(c[2] - c[0], c[3] - c[0]))) / 6.0;
  }
  return mass;
}

const GridMesh& SnapshotMesh()
{
  static GridMesh mesh;
  if (mesh.Positions.empty())
  {
    mesh = FromParticles("snapshot_003 (z = 0)",
      ReadSnapshot(std::string(DARKSHEET_TEST_DATA_DIR) + "/gadget4-n32/hdf5/snapshot_003.hdf5"));
  }
  return mesh;
}

const GridMesh& ZeldovichMesh()
{
  static GridMesh mesh;
  if (mesh.Positions.empty())
  {
    ZeldovichParameters parameters;
    parameters.GridSize = 24;
    parameters.BoxSize = 30000.0; // strongly non-linear at z = 0: sheets, filaments, halos
    mesh = FromParticles("Zel'dovich 24^3 (z = 0)", GenerateZeldovich(parameters));
  }
  return mesh;
}

/// The boxes of `edge` cells per axis tiling the whole grid, starting at cell `origin`
/// (so boxes wrap across the periodic boundary unless origin is 0), the last box per axis
/// taking the remainder; `skip` names a box left out (the negative control). Built from
/// LagrangianBoxes.h's documented layout: a box's points are the grid points
/// CellOrigin + (i, j, k) mod n, local index (i (b+1) + j) (c+1) + k.
LagrangianBoxSet CutIntoBoxSet(
  const GridMesh& m, int edge, const std::array<int, 3>& origin, int skip = -1)
{
  LagrangianBoxSet set;
  set.Grid = m.Grid;
  set.BoxSize = { m.Box[0], m.Box[1], m.Box[2] };
  set.TetMass = m.TetMass;
  set.FirstPoint.push_back(0);
  set.FirstTet.push_back(0);
  const std::array<int, 3>& n = m.Grid.Dims;
  std::vector<int> starts[3];
  for (int a = 0; a < 3; ++a)
  {
    for (int s = 0; s < n[a]; s += edge)
    {
      starts[a].push_back(s);
    }
  }
  int index = 0;
  for (int si : starts[0])
    for (int sj : starts[1])
      for (int sk : starts[2])
      {
        LagrangianBox box;
        const int s[3] = { si, sj, sk };
        for (int a = 0; a < 3; ++a)
        {
          box.CellOrigin[a] = (origin[a] + s[a]) % n[a];
          box.Cells[a] = std::min(edge, n[a] - s[a]);
        }
        if (index++ == skip)
        {
          continue;
        }
        for (int i = 0; i <= box.Cells[0]; ++i)
          for (int j = 0; j <= box.Cells[1]; ++j)
            for (int k = 0; k <= box.Cells[2]; ++k)
            {
              const std::size_t p = m.Grid.Index(
                box.CellOrigin[0] + i, box.CellOrigin[1] + j, box.CellOrigin[2] + k);
              set.Points.insert(set.Points.end(), &m.Positions[3 * p], &m.Positions[3 * p + 3]);
            }
        set.Boxes.push_back(box);
        set.FirstPoint.push_back(set.FirstPoint.back() + box.PointCount());
        set.FirstTet.push_back(set.FirstTet.back() + TetsPerCell * box.CellCount());
      }
  return set;
}

/// The box sets every comparison runs over: one box at the origin (the whole grid's cell
/// order), and boxes of 7 and 5 cells starting off the origin, so many wrap.
struct NamedSet
{
  std::string Name;
  LagrangianBoxSet Set;
};

std::vector<NamedSet> BoxSets(const GridMesh& m)
{
  std::vector<NamedSet> sets;
  sets.push_back({ "one box", CutIntoBoxSet(m, m.Grid.Dims[0], { 0, 0, 0 }) });
  sets.push_back({ "7-cell boxes from (5, 3, 11)", CutIntoBoxSet(m, 7, { 5, 3, 11 }) });
  sets.push_back({ "5-cell boxes from (n-2, 0, n-1)",
    CutIntoBoxSet(m, 5, { m.Grid.Dims[0] - 2, 0, m.Grid.Dims[2] - 1 }) });
  return sets;
}

void SetWholeGrid(PhaseSpaceGLEngine& engine, const GridMesh& m)
{
  const int dims[3] = { m.Grid.Dims[0], m.Grid.Dims[1], m.Grid.Dims[2] };
  engine.SetLagrangianParticles(m.Positions.data(), dims, m.Box, m.TetMass);
}

Camera View(const GridMesh& m, const glm::dvec3& direction, bool parallel)
{
  const double box = m.Box[0];
  return MakeCamera(glm::dvec3(0.5 * box), direction, 2.2 * box, parallel, 0.62 * box, 30.0);
}

void Show(PhaseSpaceGLEngine& engine, const GridMesh& m, const Camera& camera)
{
  engine.SetTransferFunction(DefaultTransferFunction(m.MeanDensity, m.Box[0] / m.Grid.Dims[0]));
  engine.SetCamera(camera);
}

/// Box-set frame against the whole-grid frame: bit-identical (`exact`), or the colours
/// within `psnr` and the column density (float sums, whose order follows the tets') within
/// 2e-6 of the peak. Returns the colours' error.
ImageError ExpectSameFrame(const Image& boxes, const Image& whole, bool exact, double psnr,
  const std::string& what)
{
  const bool identical = Identical(boxes, whole);
  const ImageError e = CompareRGBA(boxes, whole);
  const ColumnDifference c = CompareColumns(boxes, whole);
  const double column = c.MaxAbs, peak = c.Peak;
  std::printf("%-58s vs whole grid: identical %s, colours %.1f dB, column max diff %.2e of the "
              "peak\n",
    what.c_str(), identical ? "yes" : "no", e.PSNR, peak > 0.0 ? column / peak : column);
  if (exact)
  {
    EXPECT_TRUE(identical) << what;
  }
  else
  {
    EXPECT_GT(e.PSNR, psnr) << what;
    EXPECT_LT(column, 2e-6 * peak) << what;
  }
  return e;
}

/// K that covers the depth complexity of the test views (measured at most 2740 events per
/// pixel on the snapshot, 1166 on the Zel'dovich set; each frame asserts no overflow): the
/// k-buffer's intervals are then exact and the colours do not depend on the slice placement.
constexpr int ExactK = 3072;

/// An exact frame (ExactK, small): asserts that no event overflowed.
/// The engine's settings with the whole grid drawn in the grid's cell order
/// (CullFullResolutionPerTile off), the order of the boxes' cells: box frames and whole-grid
/// frames then sum each pixel's fragments in the same order and can match bit for bit. (The
/// box frames ignore the setting.)
GPURenderSettings BoxSettings(int w, int h, RenderMode mode, int k, int slices = 64)
{
  GPURenderSettings s = Settings(w, h, mode, k, slices);
  s.CullFullResolutionPerTile = false;
  return s;
}

Image RenderExact(PhaseSpaceGLEngine& engine, const GPURenderSettings& s, const std::string& what)
{
  const Image image = RenderImage(engine, s);
  EXPECT_EQ(engine.GetLastFrameStats().EventsOverflowed, 0u) << what;
  return image;
}

GPURenderSettings ExactSettings()
{
  GPURenderSettings s = BoxSettings(64, 56, RenderMode::EmissionAbsorption, ExactK, 8);
  s.CollectStatistics = true;
  return s;
}

Image Reference(const GridMesh& m, const Camera& camera, const GPURenderSettings& s,
  const RayBrick& brick = RayBrick())
{
  ReferenceRenderSettings cpu;
  cpu.Width = s.Width;
  cpu.Height = s.Height;
  cpu.Brick = brick;
  return RenderReference(m.Tets.View(), camera,
    DefaultTransferFunction(m.MeanDensity, m.Box[0] / m.Grid.Dims[0]), cpu);
}

void ExpectBoxSetsMatchWholeGrid(const GridMesh& m, const glm::dvec3& direction)
{
  auto engine = MakeEngine();
  const Camera camera = View(m, direction, false);
  Show(*engine, m, camera);
  // Exact frames: one box at the origin has the whole grid's tet order, so its frame is
  // the whole grid's bit for bit; other boxes reorder the tets, which only the column's
  // float sums see.
  {
    const GPURenderSettings s = ExactSettings();
    SetWholeGrid(*engine, m);
    const Image whole = RenderExact(*engine, s, m.Name);
    const ImageError wholeError = CompareRGBA(whole, Reference(m, camera, s));
    for (const NamedSet& set : BoxSets(m))
    {
      engine->SetLagrangianBoxes(set.Set);
      const std::string what = std::string(m.Name) + ", " + set.Name + ", exact";
      const Image boxes = RenderExact(*engine, s, what);
      ExpectSameFrame(boxes, whole, set.Name == "one box", 90.0, what);
      const ImageError e = CompareRGBA(boxes, Reference(m, camera, s));
      std::printf("%-58s vs reference: %.1f dB, %.4f within 1/255 (whole grid %.1f dB, %.4f)\n",
        what.c_str(), e.PSNR, e.FractionWithin1Of255, wholeError.PSNR,
        wholeError.FractionWithin1Of255);
      EXPECT_GT(e.PSNR, 45.0) << what;
      EXPECT_GE(e.FractionWithin1Of255, 0.99) << what;
    }
  }
  // K = 16: the overflow grid's slices are placed over the scene's depth range, which for
  // boxes spans their cells' unwrapped corners and for the whole grid those of every LOD
  // level too (wider); so the frames differ by the placement, and each box frame must be as
  // close to the reference as the whole grid's.
  {
    const GPURenderSettings s = BoxSettings(96, 80, RenderMode::EmissionAbsorption, 16, 32);
    SetWholeGrid(*engine, m);
    const Image whole = RenderImage(*engine, s);
    const Image reference = Reference(m, camera, s);
    const ImageError wholeError = CompareRGBA(whole, reference);
    for (const NamedSet& set : BoxSets(m))
    {
      engine->SetLagrangianBoxes(set.Set);
      const std::string what = std::string(m.Name) + ", " + set.Name + ", K = 16";
      const ImageError e = CompareRGBA(RenderImage(*engine, s), reference);
      std::printf("%-58s vs reference: %.1f dB, %.4f within 1/255 (whole grid %.1f dB, %.4f)\n",
        what.c_str(), e.PSNR, e.FractionWithin1Of255, wholeError.PSNR,
        wholeError.FractionWithin1Of255);
      EXPECT_GT(e.PSNR, wholeError.PSNR - 0.5) << what;
      EXPECT_GE(e.FractionWithin1Of255, wholeError.FractionWithin1Of255 - 0.01) << what;
    }
  }
  engine->ReleaseGraphicsResources();
}

} // namespace

TEST(GLBoxes, SnapshotBoxesDrawTheWholeGridsFrame)
{
  ExpectBoxSetsMatchWholeGrid(SnapshotMesh(), { 0.8, -0.55, 0.43 });
}

TEST(GLBoxes, ZeldovichBoxesDrawTheWholeGridsFrame)
{
  ExpectBoxSetsMatchWholeGrid(ZeldovichMesh(), { -0.3, 0.7, 0.61 });
}

// The geometry shader (no set-up pre-pass) and the points split across four storage
// buffers build the same tets.
TEST(GLBoxes, GeometryShaderAndSplitPositionsDrawTheSameFrame)
{
  const GridMesh& m = SnapshotMesh();
  auto engine = MakeEngine();
  Show(*engine, m, View(m, { 0.8, -0.55, 0.43 }, false));
  const LagrangianBoxSet set = CutIntoBoxSet(m, 7, { 5, 3, 11 });
  GPURenderSettings s = BoxSettings(80, 64, RenderMode::EmissionAbsorption, 16, 16);
  engine->SetLagrangianBoxes(set);
  const Image prePass = RenderImage(*engine, s);
  s.SetUpPrePass = false;
  ExpectSameFrame(RenderImage(*engine, s), prePass, true, 0.0, "7-cell boxes, geometry shader");
  s.SetUpPrePass = true;
  auto split = MakeEngine();
  Show(*split, m, View(m, { 0.8, -0.55, 0.43 }, false));
  split->SetMaximumStorageBufferBytes(set.Points.size() * sizeof(float) / 3 + 1024);
  split->SetLagrangianBoxes(set);
  ExpectSameFrame(RenderImage(*split, s), prePass, true, 0.0, "7-cell boxes, positions in 3 buffers");
  split->SetMaximumStorageBufferBytes(set.Points.size() * sizeof(float) / 5);
  split->SetLagrangianBoxes(set);
  Image image;
  std::string error;
  EXPECT_FALSE(split->RenderToImage(s, image, error));
  std::printf("points over 4 buffers: %s\n", error.c_str());
  EXPECT_NE(error.find("GL_MAX_SHADER_STORAGE_BLOCK_SIZE"), std::string::npos) << error;
  split->ReleaseGraphicsResources();
  engine->ReleaseGraphicsResources();
}

// A rank's brick: the box set clipped to a brick equals the whole grid clipped to it (exact
// frames), the four bricked frames composite to the unclipped one, and a bricked frame
// agrees with the CPU reference's bricked frame of the explicit mesh.
TEST(GLBoxes, BrickedBoxesMatchTheBrickedWholeGrid)
{
  const GridMesh& m = SnapshotMesh();
  auto engine = MakeEngine();
  const Camera camera = View(m, { 0.8, -0.55, 0.43 }, false);
  Show(*engine, m, camera);
  const LagrangianBoxSet set = CutIntoBoxSet(m, 7, { 5, 3, 11 });
  const GPURenderSettings settings = ExactSettings();
  engine->SetLagrangianBoxes(set);
  const Image unclipped = RenderExact(*engine, settings, "unclipped");
  const std::vector<RayBrick> bricks =
    bricktest::FourBricks(0.43 * m.Box[0], 0.58 * m.Box[0]);
  std::vector<Image> clipped;
  for (std::size_t b = 0; b < bricks.size(); ++b)
  {
    const std::string what = "7-cell boxes, brick " + std::to_string(b);
    GPURenderSettings bricked = settings;
    bricked.Brick = bricks[b];
    SetWholeGrid(*engine, m);
    const Image whole = RenderExact(*engine, bricked, what);
    engine->SetLagrangianBoxes(set);
    clipped.push_back(RenderExact(*engine, bricked, what));
    ExpectSameFrame(clipped.back(), whole, false, 90.0, what);
  }
  const ImageError e = CompareRGBA(
    bricktest::CompositeBricks(clipped, bricks, camera, settings.Width, settings.Height),
    unclipped);
  std::printf("four bricked box frames composited vs the unclipped one: %.1f dB, %.4f within "
              "1/255\n",
    e.PSNR, e.FractionWithin1Of255);
  EXPECT_GT(e.PSNR, 60.0);
  EXPECT_GE(e.FractionWithin1Of255, 0.98);
  const ImageError cpu = CompareRGBA(clipped[1], Reference(m, camera, settings, bricks[1]));
  std::printf("brick 1, boxes vs the bricked reference: %.1f dB, %.4f within 1/255\n", cpu.PSNR,
    cpu.FractionWithin1Of255);
  EXPECT_GT(cpu.PSNR, 45.0);
  EXPECT_GE(cpu.FractionWithin1Of255, 0.99);
  engine->ReleaseGraphicsResources();
}

// Tiles under the memory budget: each tile draws the boxes that may touch it; the frame is
// the untiled one (bit-identical on llvmpipe, as for the whole grid; TestGLTiles).
TEST(GLBoxes, TiledEqualsUntiled)
{
  const GridMesh& m = SnapshotMesh();
  auto engine = MakeEngine();
  Show(*engine, m, View(m, { 0.8, -0.55, 0.43 }, false));
  const LagrangianBoxSet set = CutIntoBoxSet(m, 5, { 30, 0, 31 });
  engine->SetLagrangianBoxes(set);
  // Emission-absorption, the perspective column and the parallel mass map.
  for (int frame = 0; frame < 3; ++frame)
  {
    const RenderMode mode = frame == 0 ? RenderMode::EmissionAbsorption : RenderMode::ColumnDensity;
    engine->SetCamera(View(m, { 0.8, -0.55, 0.43 }, frame == 2));
    const GPURenderSettings whole = BoxSettings(96, 80, mode, 16, 32);
    const Image untiled = RenderImage(*engine, whole);
    GPURenderSettings tiled = whole;
    tiled.MemoryBudgetBytes = BudgetForTiles(*engine, whole, 5);
    const Image image = RenderImage(*engine, tiled);
    const GPUFrameStats& stats = engine->GetLastFrameStats();
    // Each tile draws only the boxes that may touch it.
    const double drawnPerTile =
      static_cast<double>(stats.TetsDrawnPerLevel[0]) / stats.Tiles / set.NumberOfTets();
    std::printf("5-cell boxes, %s: %d tiles, identical %s, a tile draws %.2f of the tets\n",
      frame == 0 ? "emission-absorption" : frame == 1 ? "perspective column" : "parallel mass map",
      stats.Tiles, Identical(image, untiled) ? "yes" : "no", drawnPerTile);
    EXPECT_LT(drawnPerTile, 0.8);
    EXPECT_GE(stats.Tiles, 4);
    EXPECT_LE(stats.BytesAllocated, tiled.MemoryBudgetBytes);
    EXPECT_TRUE(Identical(image, untiled));
  }
  engine->ReleaseGraphicsResources();
}

// Column density: the parallel mass map of the box set is the whole grid's, bit for bit
// (integer sums), matches the CPU reference of the explicit mesh per pixel, and its mass
// is the mesh's; the perspective map agrees with the whole grid's to float rounding.
// Negative control: one box missing loses that box's mass and the frame no longer matches.
TEST(GLBoxes, ColumnMassInViewIsTheMeshsMass)
{
  for (const GridMesh* mesh : { &SnapshotMesh(), &ZeldovichMesh() })
  {
    const GridMesh& m = *mesh;
    auto engine = MakeEngine();
    const double box = m.Box[0];
    const Camera camera = MakeCamera(
      glm::dvec3(0.5 * box), { 0.3, -0.5, 0.81 }, 3.0 * box, true, 1.1 * box, 30.0, { 1, 0, 0 });
    Show(*engine, m, camera);
    const GPURenderSettings s = BoxSettings(128, 112, RenderMode::ColumnDensity, 1);
    SetWholeGrid(*engine, m);
    const Image whole = RenderImage(*engine, s);
    ReferenceRenderSettings cpu;
    cpu.Width = s.Width;
    cpu.Height = s.Height;
    cpu.Mode = RenderMode::ColumnDensity;
    const ReferenceImage reference =
      RenderReferenceExact(m.Tets.View(), camera, TransferFunction(), cpu);
    const double pixel = 2.0 * 1.1 * box / s.Height;
    for (const NamedSet& set : BoxSets(m))
    {
      const std::string what = std::string(m.Name) + ", " + set.Name;
      engine->SetLagrangianBoxes(set.Set);
      const Image boxes = RenderImage(*engine, s);
      ExpectSameFrame(boxes, whole, true, 0.0, what + ", parallel mass map");
      double worst = 0.0, peak = 0.0;
      for (std::size_t p = 0; p < reference.ColumnDensity.size(); ++p)
      {
        worst = std::max(worst, std::abs(boxes.ColumnDensity[p] - reference.ColumnDensity[p]));
        peak = std::max(peak, std::abs(reference.ColumnDensity[p]));
      }
      const double mass = Sum(boxes.ColumnDensity) * pixel * pixel;
      std::printf("%-58s mass in view / mesh mass - 1 = %.2e, per pixel max %.2e of the peak "
                  "vs reference\n",
        what.c_str(), mass / MeshMass(m.Tets) - 1.0, worst / peak);
      EXPECT_NEAR(mass / MeshMass(m.Tets), 1.0, 1e-6) << what;
      EXPECT_LT(worst, 1e-6 * peak) << what;
    }
    // Perspective: additive float blending, order dependent.
    engine->SetCamera(View(m, { 0.3, -0.5, 0.81 }, false));
    SetWholeGrid(*engine, m);
    const Image perspectiveWhole = RenderImage(*engine, s);
    for (const NamedSet& set : BoxSets(m))
    {
      engine->SetLagrangianBoxes(set.Set);
      ExpectSameFrame(RenderImage(*engine, s), perspectiveWhole, set.Name == "one box", 0.0,
        std::string(m.Name) + ", " + set.Name + ", perspective column");
    }
    // Negative control: a box missing.
    engine->SetCamera(camera);
    const LagrangianBoxSet missing = CutIntoBoxSet(m, 7, { 5, 3, 11 }, 13);
    engine->SetLagrangianBoxes(missing);
    const Image without = RenderImage(*engine, s);
    const double lost = 1.0 - Sum(without.ColumnDensity) / Sum(whole.ColumnDensity);
    const double expected = 1.0 -
      static_cast<double>(missing.NumberOfTets()) / (TetsPerCell * m.Grid.NumberOfPoints());
    std::printf("%-58s mass lost %.4f (the box's share of the tets %.4f), identical %s\n",
      (std::string(m.Name) + ", one 7-cell box missing").c_str(), lost, expected,
      Identical(without, whole) ? "yes" : "no");
    EXPECT_FALSE(Identical(without, whole));
    EXPECT_GT(lost, 0.2 * expected);
    engine->ReleaseGraphicsResources();
  }
}

// Emission-absorption negative control: with a box missing, the exact frame fails the
// comparisons the box sets pass (with the whole grid's frame and with the reference).
TEST(GLBoxes, MissingBoxFailsTheComparison)
{
  const GridMesh& m = SnapshotMesh();
  auto engine = MakeEngine();
  const Camera camera = View(m, { 0.8, -0.55, 0.43 }, false);
  Show(*engine, m, camera);
  const GPURenderSettings s = ExactSettings();
  SetWholeGrid(*engine, m);
  const Image whole = RenderExact(*engine, s, "whole grid");
  engine->SetLagrangianBoxes(CutIntoBoxSet(m, 7, { 5, 3, 11 }, 62));
  const Image missing = RenderExact(*engine, s, "a box missing");
  const ImageError e = CompareRGBA(missing, whole);
  const ImageError cpu = CompareRGBA(missing, Reference(m, camera, s));
  std::printf("one 7-cell box missing: vs whole grid %.1f dB, %.4f within 1/255; vs reference "
              "%.1f dB, %.4f\n",
    e.PSNR, e.FractionWithin1Of255, cpu.PSNR, cpu.FractionWithin1Of255);
  EXPECT_LT(e.PSNR, 90.0);
  EXPECT_TRUE(cpu.PSNR <= 45.0 || cpu.FractionWithin1Of255 < 0.99);
  engine->ReleaseGraphicsResources();
}

// The producer's sets (Core's BoxesOfBlock, as the representation cuts a rank's slab): the
// boxes of the three slabs of a 3-piece read, drawn as one set, give the whole grid's
// parallel mass map bit for bit; each slab alone gives its share of the mass, and the
// three slabs' maps sum to the whole grid's.
TEST(GLBoxes, CoreBoxSetsOfSlabsSumToTheWholeGrid)
{
  const GridMesh& m = SnapshotMesh();
  auto engine = MakeEngine();
  const double box = m.Box[0];
  const Camera camera = MakeCamera(
    glm::dvec3(0.5 * box), { -0.4, 0.3, 0.87 }, 3.0 * box, true, 1.1 * box, 30.0, { 1, 0, 0 });
  Show(*engine, m, camera);
  const GPURenderSettings s = BoxSettings(96, 88, RenderMode::ColumnDensity, 1);
  const double particleMass = m.TetMass * TetsPerCell;
  const int pieces = 3;
  LagrangianBoxSet all;
  std::vector<Image> slabs;
  const std::size_t plane = static_cast<std::size_t>(m.Grid.Dims[1]) * m.Grid.Dims[2];
  for (int piece = 0; piece < pieces; ++piece)
  {
    const LagrangianBlock block = SlabOfPiece(m.Grid, piece, pieces);
    // The block's particles: its owned planes, then the ghost plane (LagrangianBlock.h).
    std::vector<float> positions;
    for (int p = 0; p < block.ParticlePlanes(); ++p)
    {
      const std::size_t first = 3 * plane * ((block.CellBegin[0] + p) % m.Grid.Dims[0]);
      positions.insert(
        positions.end(), &m.Positions[first], &m.Positions[first] + 3 * plane);
    }
    const LagrangianBoxSet set =
      BoxesOfBlock(positions.data(), m.Grid, block, m.Box, particleMass, 6);
    engine->SetLagrangianBoxes(set);
    slabs.push_back(RenderImage(*engine, s));
    for (std::size_t b = 0; b < set.Boxes.size(); ++b)
    {
      if (all.Boxes.empty())
      {
        all.Grid = set.Grid;
        all.BoxSize = set.BoxSize;
        all.TetMass = set.TetMass;
      }
      all.Append(set.Boxes[b], &set.Points[3 * set.FirstPoint[b]]);
    }
  }
  const int dims[3] = { m.Grid.Dims[0], m.Grid.Dims[1], m.Grid.Dims[2] };
  engine->SetLagrangianParticles(m.Positions.data(), dims, m.Box, all.TetMass);
  const Image whole = RenderImage(*engine, s);
  engine->SetLagrangianBoxes(all);
  ExpectSameFrame(RenderImage(*engine, s), whole, true, 0.0, "3 slabs' boxes as one set");
  double worst = 0.0, peak = 0.0;
  for (std::size_t p = 0; p < whole.ColumnDensity.size(); ++p)
  {
    double sum = 0.0;
    for (const Image& slab : slabs)
    {
      sum += slab.ColumnDensity[p];
    }
    worst = std::max(worst, std::abs(sum - whole.ColumnDensity[p]));
    peak = std::max(peak, double(whole.ColumnDensity[p]));
  }
  std::printf("3 slabs' mass maps summed vs whole grid: max %.2e of the peak\n", worst / peak);
  EXPECT_LT(worst, 1e-6 * peak);
  engine->ReleaseGraphicsResources();
}

// An empty set draws nothing; a malformed one fails the next frame, naming the fault.
TEST(GLBoxes, EmptyAndMalformedSets)
{
  const GridMesh& m = SnapshotMesh();
  auto engine = MakeEngine();
  Show(*engine, m, View(m, { 0.8, -0.55, 0.43 }, false));
  const GPURenderSettings s = BoxSettings(48, 40, RenderMode::EmissionAbsorption, 16, 16);
  LagrangianBoxSet empty = CutIntoBoxSet(m, 7, { 0, 0, 0 });
  empty.Boxes.clear();
  empty.Points.clear();
  empty.FirstPoint = { 0 };
  empty.FirstTet = { 0 };
  engine->SetLagrangianBoxes(empty);
  const Image nothing = RenderImage(*engine, s);
  EXPECT_EQ(Sum(nothing.ColumnDensity), 0.0);

  const auto expectError = [&](LagrangianBoxSet set, const char* needle)
  {
    engine->SetLagrangianBoxes(set);
    Image image;
    std::string error;
    EXPECT_FALSE(engine->RenderToImage(s, image, error)) << needle;
    std::printf("malformed set: %s\n", error.c_str());
    EXPECT_NE(error.find(needle), std::string::npos) << error;
  };
  LagrangianBoxSet shortPoints = CutIntoBoxSet(m, 7, { 0, 0, 0 });
  shortPoints.Points.resize(shortPoints.Points.size() - 3);
  expectError(shortPoints, "Points");
  LagrangianBoxSet outside = CutIntoBoxSet(m, 7, { 0, 0, 0 });
  outside.Boxes[3].CellOrigin[1] = m.Grid.Dims[1];
  expectError(outside, "box 3");
  LagrangianBoxSet noMass = CutIntoBoxSet(m, 7, { 0, 0, 0 });
  noMass.TetMass = 0.0;
  expectError(noMass, "tet mass");
  LagrangianBoxSet notFinite = CutIntoBoxSet(m, 7, { 0, 0, 0 });
  notFinite.Points[3 * notFinite.FirstPoint[5] + 4] = std::nanf("");
  expectError(notFinite, "box 5 has a position that is not finite");
  engine->ReleaseGraphicsResources();
}

// The shaders' 32-bit indices: a box set past them (a small range stands in for 2^32)
// fails with the whole grid's message, through the pre-pass and the geometry shader.
TEST(GLBoxes, BoxesPastTheIndexRangeFailWithAClearMessage)
{
  const GridMesh& m = SnapshotMesh();
  auto engine = MakeEngine();
  Show(*engine, m, View(m, { 0.8, -0.55, 0.43 }, false));
  const LagrangianBoxSet set = CutIntoBoxSet(m, 7, { 5, 3, 11 });
  engine->SetLagrangianBoxes(set);
  GPURenderSettings s = BoxSettings(48, 40, RenderMode::EmissionAbsorption, 16, 16);
  for (bool prePass : { true, false })
  {
    s.SetUpPrePass = prePass;
    engine->SetIndexRangeForTesting(prePass ? set.NumberOfTets() - 1 : set.NumberOfPoints() - 1);
    Image image;
    std::string error;
    EXPECT_FALSE(engine->RenderToImage(s, image, error));
    std::printf("past the index range (%s): %s\n", prePass ? "pre-pass" : "geometry shader",
      error.c_str());
    EXPECT_NE(error.find(prePass ? "tets, more than" : "particles are more than"), std::string::npos)
      << error;
  }
  engine->SetIndexRangeForTesting(0);
  EXPECT_GT(Sum(RenderImage(*engine, s).ColumnDensity), 0.0);
  engine->ReleaseGraphicsResources();
}

// Timing, not a check (run by hand: --gtest_also_run_disabled_tests
// --gtest_filter=GLBoxes.DISABLED_TimeZeldovich64At512): GPU pass times of the whole-grid
// path and of box sets of several edges, Zel'dovich 64^3 at z = 1 (the embedded default),
// 512^2, K = 16, 64 slices, perspective, and the parallel mass map. DARKSHEET_BOX_FRAMES
// rounds (default 2), each drawing every configuration once in turn (so a busy machine
// slows them alike); the fastest frame of each is reported.
TEST(GLBoxes, DISABLED_TimeZeldovich64At512)
{
  ZeldovichParameters parameters;
  parameters.GridSize = 64;
  parameters.ScaleFactor = 0.5;
  const GridMesh m = FromParticles("Zel'dovich 64^3 (z = 1)", GenerateZeldovich(parameters));
  const char* framesText = std::getenv("DARKSHEET_BOX_FRAMES");
  const int rounds = framesText ? std::max(1, std::atoi(framesText)) : 2;
  auto engine = MakeEngine();
  std::printf("[ context  ] %s, %s\n", engine->GetCapabilities().Renderer.c_str(),
    engine->GetCapabilities().KBufferSynchronisation.c_str());
  const double box = m.Box[0];
  const std::vector<int> edges = { 0, 64, 16, 8, 4 }; // 0: the whole grid
  std::vector<LagrangianBoxSet> sets;
  for (int edge : edges)
  {
    sets.push_back(edge ? CutIntoBoxSet(m, edge, { 0, 0, 0 }) : LagrangianBoxSet());
  }
  for (bool parallel : { false, true })
  {
    const Camera camera = parallel
      ? MakeCamera(glm::dvec3(0.5 * box), { 0.8, -0.55, 0.43 }, 3.0 * box, true, 0.75 * box, 30.0)
      : View(m, { 0.8, -0.55, 0.43 }, false);
    Show(*engine, m, camera);
    const GPURenderSettings s = parallel ? Settings(512, 512, RenderMode::ColumnDensity, 1)
                                         : Settings(512, 512, RenderMode::EmissionAbsorption, 16);
    std::vector<double> best(edges.size(), 1e300);
    std::vector<std::array<double, 3>> passes(edges.size());
    for (int round = 0; round < rounds; ++round)
    {
      for (std::size_t c = 0; c < edges.size(); ++c)
      {
        if (edges[c] == 0)
        {
          SetWholeGrid(*engine, m);
        }
        else
        {
          engine->SetLagrangianBoxes(sets[c]);
        }
        RenderImage(*engine, s);
        const GPUFrameStats& stats = engine->GetLastFrameStats();
        if (stats.MilliSeconds < best[c])
        {
          best[c] = stats.MilliSeconds;
          std::copy(stats.PassMilliSeconds, stats.PassMilliSeconds + 3, passes[c].begin());
        }
      }
    }
    for (std::size_t c = 0; c < edges.size(); ++c)
    {
      const std::string name = edges[c] == 0 ? std::string("whole grid")
                                             : std::to_string(sets[c].Boxes.size()) + " boxes of " +
          std::to_string(edges[c]) + "^3 cells";
      // Column-density frames time their one pass in the first slot.
      if (parallel)
      {
        std::printf("mass map, %-26s GPU %9.1f ms (column pass %8.1f)\n", name.c_str(), best[c],
          passes[c][0]);
      }
      else
      {
        std::printf("EA K=16,  %-26s GPU %9.1f ms (depth range %8.1f, k-buffer %8.1f, resolve "
                    "%6.1f)\n",
          name.c_str(), best[c], passes[c][0], passes[c][1], passes[c][2]);
      }
      std::fflush(stdout);
    }
  }
  engine->ReleaseGraphicsResources();
}
