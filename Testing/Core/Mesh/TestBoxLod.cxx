// Level of detail of Lagrangian boxes (Core/Mesh/BoxLod.h): a box's coarse tets are the
// grid LOD's tets of the same coarse cells bit for bit (BuildBoxLodMesh of a whole-grid box
// set against BuildLodMesh of the grid, roots as large as the boxes); level 0 is the box
// set's own implicit tets; every selection carries the whole mass; and a box's level does
// not depend on which other boxes a rank holds (the distributed image is the one-rank one).
#include "Core/ICs/ZeldovichGenerator.h"
#include "Core/IO/SnapshotIO.h"
#include "Core/Mesh/BoxLod.h"
#include "Core/Mesh/LagrangianBlock.h"
#include "Core/Mesh/LagrangianBoxes.h"
#include "Core/Mesh/LagrangianGrid.h"
#include "Core/Mesh/PhaseSpaceMesh.h"
#include "Core/Mesh/TetMeshView.h"
#include "Core/Render/Camera.h"
#include "Core/Render/ReferenceRenderer.h"
#include "Core/Render/TransferFunctionPresets.h"
#include "PhaseSpaceLodMesh.h" // Rendering's VTK-free LOD mesh builder (the grid's reference)

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <vector>

using namespace darksheet;

namespace
{

struct Particles
{
  std::string Name;
  ParticleSet Set;
  LagrangianGrid Grid;
  std::vector<float> Positions; ///< xyz in Lagrangian order
};

Particles Make(std::string name, ParticleSet set)
{
  Particles p;
  p.Name = std::move(name);
  p.Set = std::move(set);
  p.Grid = SortIntoLagrangianOrder(p.Set, { 0, 0, 0 }, p.Name);
  const float* xyz = reinterpret_cast<const float*>(p.Set.Positions.data());
  p.Positions.assign(xyz, xyz + 3 * p.Set.Size());
  return p;
}

/// The z = 0 GADGET-4 snapshot: shell-crossed, particles wrapped across the box.
const Particles& Snapshot()
{
  static const Particles p = Make("snapshot_003",
    ReadSnapshot(std::string(DARKSHEET_TEST_DATA_DIR) + "/gadget4-n32/hdf5/snapshot_003.hdf5"));
  return p;
}

const Particles& Zeldovich()
{
  static const Particles p = []
  {
    ZeldovichParameters parameters;
    parameters.GridSize = 32;
    parameters.BoxSize = 50000.0;
    parameters.Seed = 7;
    return Make("zeldovich 32^3", GenerateZeldovich(parameters));
  }();
  return p;
}

/// The particles of `block` in block order, as a reader delivers them.
std::vector<float> BlockPositions(const Particles& p, const LagrangianBlock& block)
{
  std::vector<float> xyz(3 * BlockParticleCount(p.Grid, block));
  for (std::size_t local = 0; local < xyz.size() / 3; ++local)
  {
    std::memcpy(&xyz[3 * local], &p.Positions[3 * BlockLagrangianIndex(p.Grid, block, local)],
      3 * sizeof(float));
  }
  return xyz;
}

LagrangianBoxSet BoxesOf(const Particles& p, const LagrangianBlock& block, int edge)
{
  return BoxesOfBlock(BlockPositions(p, block).data(), p.Grid, block, p.Set.BoxSize,
    p.Set.ParticleMass, edge);
}

LodGrid GridOf(const Particles& p, double tetMass)
{
  LodGrid grid;
  grid.Positions = p.Positions.data();
  for (int a = 0; a < 3; ++a)
  {
    grid.Dims[a] = p.Grid.Dims[a];
    grid.Box[a] = p.Set.BoxSize[a];
  }
  grid.TetMass = tetMass;
  return grid;
}

bool SameBits(const std::vector<float>& a, const std::vector<float>& b)
{
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

/// Cameras around the box: parallel and perspective, some inside it.
std::vector<LodProjection> Cameras(const double box[3])
{
  std::mt19937 random(3);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const glm::dvec3 centre(0.5 * box[0], 0.5 * box[1], 0.5 * box[2]);
  std::vector<LodProjection> cameras;
  for (int trial = 0; trial < 10; ++trial)
  {
    LodProjection p;
    p.Parallel = trial % 3 == 0;
    const double distance = trial < 3 ? 0.2 : 0.8 + trial;
    p.Forward = glm::normalize(glm::dvec3(unit(random), unit(random), unit(random)));
    p.Eye = centre - distance * box[0] * p.Forward;
    // A 400-pixel-high view: 30 degrees, or a parallel scale of the camera's distance.
    p.PixelsPerUnit = p.Parallel ? 400.0 / (distance * box[0]) : 400.0 / (2.0 * std::tan(0.2618));
    cameras.push_back(p);
  }
  return cameras;
}

/// Every full-resolution cell of the grid must be drawn exactly once by the items; returns
/// how many are not (and adds up the fine cells the coarse ones replace).
std::size_t MiscoveredCells(const LagrangianBoxSet& boxes, const BoxLodTree& tree,
  const std::vector<LodDrawItem>& items, double& fineCells)
{
  const std::array<int, 3>& n = boxes.Grid.Dims;
  std::vector<int> covered(boxes.Grid.NumberOfPoints(), 0);
  fineCells = 0.0;
  for (const LodDrawItem& item : items)
  {
    const LodNode& node = tree.Tree.Nodes[static_cast<std::size_t>(item.Node)];
    const double stride = 1 << item.Level;
    fineCells += BoxLodTetCount(tree, item) / 6.0 * stride * stride * stride;
    for (int i = 0; i < node.Cells[0]; ++i)
    {
      for (int j = 0; j < node.Cells[1]; ++j)
      {
        for (int k = 0; k < node.Cells[2]; ++k)
        {
          ++covered[boxes.Grid.Index((node.Origin[0] + i) % n[0], (node.Origin[1] + j) % n[1],
            (node.Origin[2] + k) % n[2])];
        }
      }
    }
  }
  return static_cast<std::size_t>(
    std::count_if(covered.begin(), covered.end(), [](int c) { return c != 1; }));
}

/// Node n of tree a and of tree b: the same block, bounds, extents and children.
bool SameNode(const LodTree& a, const LodTree& b, std::size_t n)
{
  const LodNode& x = a.Nodes[n];
  const LodNode& y = b.Nodes[n];
  bool same = std::memcmp(x.Origin, y.Origin, sizeof(x.Origin)) == 0 &&
    std::memcmp(x.Cells, y.Cells, sizeof(x.Cells)) == 0 && x.MaxLevel == y.MaxLevel &&
    x.Lo == y.Lo && x.Hi == y.Hi && a.LeastLeafExtent(n) == b.LeastLeafExtent(n) &&
    a.FirstChild(n) == b.FirstChild(n) && x.ChildCount == y.ChildCount;
  for (int l = 1; same && l <= x.MaxLevel; ++l)
  {
    same = a.CellExtent(n, l) == b.CellExtent(n, l);
  }
  return same;
}

} // namespace

// The acceptance rule: a whole-grid box set cut at edge e and the grid's octree with roots
// of e cells are the same tree (each box split and measured as the grid splits and measures
// a root), so for any camera they select the same nodes and levels, and the boxes' coarse
// tets, drawn from the boxes' points, are the grid LOD's, drawn from the particle grid, bit
// for bit; the same for every level forced on every root.
TEST(BoxLod, CoarseTetsAreTheGridLodsBitForBit)
{
  for (const Particles* p : { &Snapshot(), &Zeldovich() })
  {
    for (int edge : { 8, 16 })
    {
      const LagrangianBoxSet boxes = BoxesOf(*p, WholeGridBlock(p->Grid), edge);
      const BoxLodTree boxTree = BuildBoxLodTree(boxes);
      const LodTree gridTree =
        BuildLodTree(p->Positions.data(), p->Grid.Dims.data(), p->Set.BoxSize, edge);
      ASSERT_EQ(boxTree.Tree.RootCount, gridTree.RootCount) << p->Name;
      ASSERT_EQ(boxTree.Tree.Nodes.size(), gridTree.Nodes.size());
      ASSERT_EQ(boxTree.Tree.MaxLevel, gridTree.MaxLevel);
      std::size_t differentNodes = 0;
      for (std::size_t n = 0; n < gridTree.Nodes.size(); ++n)
      {
        differentNodes += !SameNode(boxTree.Tree, gridTree, n);
      }
      EXPECT_EQ(differentNodes, 0u) << p->Name << " edge " << edge;
      const LodGrid grid = GridOf(*p, boxes.TetMass);

      // Every level on every root that allows it.
      int levels = 0;
      for (int level = 0; level <= boxTree.Tree.MaxLevel; ++level)
      {
        std::vector<LodDrawItem> items;
        for (std::size_t r = 0; r < boxTree.Tree.RootCount; ++r)
        {
          if (level <= boxTree.Tree.Nodes[r].MaxLevel)
          {
            items.push_back({ static_cast<int>(r), level });
          }
        }
        if (items.empty())
        {
          continue;
        }
        ++levels;
        const LodMesh fromBoxes = BuildBoxLodMesh(boxes, boxTree, items);
        const LodMesh fromGrid = BuildLodMesh(grid, gridTree, items);
        EXPECT_GT(fromBoxes.Density.size(), 0u);
        EXPECT_TRUE(SameBits(fromBoxes.Points, fromGrid.Points))
          << p->Name << " edge " << edge << " level " << level;
        EXPECT_TRUE(SameBits(fromBoxes.Density, fromGrid.Density))
          << p->Name << " edge " << edge << " level " << level;
        EXPECT_EQ(fromBoxes.Connectivity, fromGrid.Connectivity);
      }
      EXPECT_EQ(levels - 1, edge == 8 ? 3 : 4) << "every level of these boxes compared";

      // The selections of cameras around and inside the box.
      std::size_t coarse = 0, largestMesh = 0;
      for (const LodProjection& camera : Cameras(p->Set.BoxSize))
      {
        const std::vector<LodDrawItem> items = SelectLod(boxTree.Tree, camera, 8.0);
        const std::vector<LodDrawItem> gridItems = SelectLod(gridTree, camera, 8.0);
        ASSERT_EQ(items.size(), gridItems.size());
        for (std::size_t i = 0; i < items.size(); ++i)
        {
          ASSERT_EQ(items[i].Node, gridItems[i].Node);
          ASSERT_EQ(items[i].Level, gridItems[i].Level);
          coarse += items[i].Level > 0;
        }
        const LodMesh fromBoxes = BuildBoxLodMesh(boxes, boxTree, items);
        const LodMesh fromGrid = BuildLodMesh(grid, gridTree, gridItems);
        largestMesh = std::max(largestMesh,
          4 * (fromBoxes.Points.size() + fromBoxes.Connectivity.size() + fromBoxes.Density.size()));
        EXPECT_TRUE(SameBits(fromBoxes.Points, fromGrid.Points) &&
          SameBits(fromBoxes.Density, fromGrid.Density))
          << p->Name << " edge " << edge;
      }
      std::printf("%s, edge %d: %zu boxes, %zu nodes, levels 0..%d and the selections of 10 "
                  "cameras (%zu coarse items) equal the grid LOD's tets\n",
        p->Name.c_str(), edge, boxes.Boxes.size(), boxTree.Tree.Nodes.size(), levels - 1,
        coarse);
      // What the CPU engine holds for a LOD frame of boxes, per particle (the box set itself
      // holds 12 B per point).
      const double particles = static_cast<double>(p->Grid.NumberOfPoints());
      std::printf("  memory per particle: box set %.1f B, LOD tree %.1f B (%zu B a node, %zu B "
                  "more an inner one), "
                  "largest LOD mesh of these cameras at 8 px %.1f B\n",
        4.0 * boxes.Points.size() / particles, boxTree.Tree.HostBytes() / particles,
        sizeof(LodNode), sizeof(LodInnerNode), largestMesh / particles);
      EXPECT_GT(coarse, 0u);
    }
  }
}

// Level 0 of a box is its own implicit tets (LagrangianBoxes.h), corners and densities bit
// for bit: full resolution through the LOD path is the box path's full resolution. Slabs
// with their ghost planes and remainder boxes (edge 5 does not divide 32) included.
TEST(BoxLod, LevelZeroIsTheBoxSetsOwnTets)
{
  for (const Particles* p : { &Snapshot(), &Zeldovich() })
  {
    for (int piece = 0; piece < 3; ++piece)
    {
      const LagrangianBoxSet boxes = BoxesOf(*p, SlabOfPiece(p->Grid, piece, 3), 5);
      const BoxLodTree tree = BuildBoxLodTree(boxes);
      std::size_t tets = 0, differing = 0;
      for (std::size_t b = 0; b < boxes.Boxes.size(); ++b)
      {
        const LodDrawItem whole{ static_cast<int>(b), 0 };
        EXPECT_EQ(BoxLodTetCount(tree, whole), boxes.FirstTet[b + 1] - boxes.FirstTet[b]);
        std::size_t boxTet = 0;
        ForEachBoxLodTet(boxes, tree, whole,
          [&](const glm::dvec3 corners[4], float density)
          {
            float own[4][3];
            const float ownDensity = BoxTetCornersAndDensity(boxes, b, boxTet++, own);
            bool same = std::memcmp(&density, &ownDensity, sizeof(float)) == 0;
            for (int v = 0; v < 4; ++v)
            {
              for (int a = 0; a < 3; ++a)
              {
                const float x = static_cast<float>(corners[v][a]);
                same = same && std::memcmp(&x, &own[v][a], sizeof(float)) == 0 &&
                  static_cast<double>(x) == corners[v][a];
              }
            }
            differing += !same;
            ++tets;
          });
      }
      EXPECT_EQ(tets, boxes.NumberOfTets());
      EXPECT_EQ(differing, 0u) << p->Name << " piece " << piece;
    }
  }
}

// Whatever the camera and pixel error, the selection draws every fine cell exactly once, at
// levels the nodes allow, with the whole mass: s^3 fine cells per coarse cell, and the
// tets' mass (density times volume) summing to the particles' mass; a pixel error of 0
// keeps full resolution, and some cameras coarsen.
TEST(BoxLod, EverySelectionCarriesTheWholeMass)
{
  for (const Particles* p : { &Snapshot(), &Zeldovich() })
  {
    const LagrangianBoxSet boxes = BoxesOf(*p, WholeGridBlock(p->Grid), 8);
    const BoxLodTree tree = BuildBoxLodTree(boxes);
    const double particlesMass =
      p->Set.ParticleMass * static_cast<double>(p->Grid.NumberOfPoints());
    int coarse = 0;
    for (const LodProjection& camera : Cameras(p->Set.BoxSize))
    {
      for (double pixelError : { 0.0, 2.0, 8.0, 64.0 })
      {
        const std::vector<LodDrawItem> items = SelectLod(tree.Tree, camera, pixelError);
        double fineCells = 0.0, mass = 0.0;
        EXPECT_EQ(MiscoveredCells(boxes, tree, items, fineCells), 0u);
        EXPECT_EQ(fineCells, static_cast<double>(p->Grid.NumberOfPoints()));
        for (const LodDrawItem& item : items)
        {
          EXPECT_LE(item.Level, tree.Tree.Nodes[static_cast<std::size_t>(item.Node)].MaxLevel);
          if (pixelError == 0.0)
          {
            EXPECT_EQ(item.Level, 0);
          }
          coarse += item.Level > 0;
          ForEachBoxLodTet(boxes, tree, item,
            [&](const glm::dvec3 c[4], float density)
            {
              const double volume =
                std::abs(glm::dot(c[1] - c[0], glm::cross(c[2] - c[0], c[3] - c[0]))) / 6.0;
              mass += density * volume;
            });
        }
        EXPECT_NEAR(mass / particlesMass, 1.0, 1e-6) << p->Name << " at " << pixelError << " px";
      }
    }
    std::printf("%s: %d coarse items over the cameras\n", p->Name.c_str(), coarse);
    EXPECT_GT(coarse, 0);
  }
}

// A rank holds only the boxes meeting its brick; each box's nodes and levels must be those
// it gets in the whole set, or the ranks' images would not composite into the one-rank
// image. (Two slabs' selections together are the whole set's, item for item.)
TEST(BoxLod, ABoxsSelectionDoesNotDependOnTheOtherBoxes)
{
  const Particles& p = Snapshot();
  const LagrangianBoxSet whole = BoxesOf(p, WholeGridBlock(p.Grid), 8);
  const BoxLodTree wholeTree = BuildBoxLodTree(whole);
  using Drawn = std::array<int, 7>; // origin, cells, level
  const auto drawn = [](const BoxLodTree& tree, const std::vector<LodDrawItem>& items)
  {
    std::vector<Drawn> out;
    for (const LodDrawItem& item : items)
    {
      const LodNode& n = tree.Tree.Nodes[static_cast<std::size_t>(item.Node)];
      out.push_back({ n.Origin[0], n.Origin[1], n.Origin[2], n.Cells[0], n.Cells[1], n.Cells[2],
        item.Level });
    }
    return out;
  };
  for (const LodProjection& camera : Cameras(p.Set.BoxSize))
  {
    const std::vector<Drawn> all = drawn(wholeTree, SelectLod(wholeTree.Tree, camera, 8.0));
    std::vector<Drawn> parts;
    for (int piece = 0; piece < 2; ++piece)
    {
      const LagrangianBoxSet slab = BoxesOf(p, SlabOfPiece(p.Grid, piece, 2), 8);
      const BoxLodTree tree = BuildBoxLodTree(slab);
      const std::vector<Drawn> part = drawn(tree, SelectLod(tree.Tree, camera, 8.0));
      parts.insert(parts.end(), part.begin(), part.end());
    }
    // Both in box order (x outermost), the slabs' boxes in the whole set's order.
    EXPECT_EQ(parts, all);
  }
}

// Nodes whose cell counts stride 2 does not divide (edge 5 leaves a 2-cell remainder of a
// 32-cell axis, and 5 itself is odd) stay at full resolution; a grid whose dims allow no
// level keeps every box at level 0 even where the box's own counts would allow one.
TEST(BoxLod, LevelsFollowTheCellCountsAndTheGrid)
{
  const Particles& p = Zeldovich();
  const LagrangianBoxSet boxes = BoxesOf(p, WholeGridBlock(p.Grid), 5);
  for (const LagrangianBox& box : boxes.Boxes)
  {
    int expected = 0;
    while (expected < 4 && box.Cells[0] % (2 << expected) == 0 &&
      box.Cells[1] % (2 << expected) == 0 && box.Cells[2] % (2 << expected) == 0)
    {
      ++expected;
    }
    EXPECT_EQ(BoxLodMaxLevel(boxes, box.Cells), expected);
  }
  LagrangianBoxSet odd = boxes;
  odd.Grid.Dims = { 33, 32, 32 }; // CoarsestLodLevel 0: no coarse spacing of the grid
  for (const LagrangianBox& box : boxes.Boxes)
  {
    EXPECT_EQ(BoxLodMaxLevel(odd, box.Cells), 0);
  }
}

// The implicit selection (BoxLodSelection, what the CPU engine draws a box LOD frame from,
// 16 B per item) has the explicit LOD mesh's tets in its order, bit for bit (the mesh
// leaves out tets without a positive finite density; the selection gives them density 0),
// and the exact renderer draws it as that mesh, bit for bit, at a fraction of the memory.
TEST(BoxLod, ImplicitSelectionIsTheExplicitLodMesh)
{
  const Particles& p = Snapshot();
  auto boxes = std::make_shared<const LagrangianBoxSet>(
    BoxesOf(p, SlabOfPiece(p.Grid, 0, 2), 8)); // rank 0's of 2
  auto tree = std::make_shared<const BoxLodTree>(BuildBoxLodTree(*boxes));
  const double box = p.Set.BoxSize[0];
  Camera camera;
  camera.Position = { 1.9 * box, 0.7 * box, 1.35 * box };
  camera.FocalPoint = glm::dvec3(0.5 * box);
  camera.ViewUp = { 0.0, 0.0, 1.0 };
  camera.ViewAngleDegrees = 30.0;
  ReferenceRenderSettings settings;
  settings.Width = 96;
  settings.Height = 80;
  settings.NumberOfThreads = 2;
  const double meanDensity =
    p.Set.ParticleMass * p.Grid.NumberOfPoints() / (box * box * box);
  const TransferFunction tf = SampleTransferFunctionPreset("cosmic-web", meanDensity, box / 32);
  const CameraFrame frame = CameraFrame::Make(camera, settings.Width, settings.Height);
  LodProjection projection;
  projection.Eye = frame.Eye;
  projection.Forward = frame.Forward;
  projection.Parallel = frame.Parallel;
  projection.PixelsPerUnit = frame.Height / (2.0 * frame.HalfHeight);
  std::size_t coarseItems = 0;
  for (double pixelError : { 2.0, 8.0, 16.0 })
  {
    std::vector<LodDrawItem> items = SelectLod(tree->Tree, projection, pixelError);
    const LodMesh mesh = BuildBoxLodMesh(*boxes, *tree, items);
    const BoxLodSelection selection = SelectBoxLodTets(boxes, tree, items);
    for (const LodDrawItem& item : items)
    {
      coarseItems += item.Level > 0;
    }
    // Tet by tet.
    std::size_t explicitTet = 0, mismatches = 0, item = 0;
    for (std::size_t tet = 0; tet < selection.NumberOfTets(); ++tet)
    {
      item = selection.ItemOfTet(tet, item);
      float corners[4][3];
      const float density = selection.Tet(item, tet - selection.FirstTet[item], corners);
      if (density == 0.0f)
      {
        continue;
      }
      ASSERT_LT(explicitTet, mesh.Density.size());
      mismatches += std::memcmp(corners, &mesh.Points[12 * explicitTet], sizeof corners) != 0 ||
        std::memcmp(&density, &mesh.Density[explicitTet], sizeof density) != 0;
      ++explicitTet;
    }
    EXPECT_EQ(explicitTet, mesh.Density.size()) << pixelError << " px";
    EXPECT_EQ(mismatches, 0u) << pixelError << " px";
    // Rendered.
    const ReferenceImage fromMesh = RenderReferenceExact(mesh.View(), camera, tf, settings);
    const ReferenceImage fromSelection =
      RenderReferenceExact(ViewOfBoxLod(selection), camera, tf, settings);
    ASSERT_EQ(fromMesh.RGBA.size(), fromSelection.RGBA.size());
    EXPECT_EQ(std::memcmp(fromMesh.RGBA.data(), fromSelection.RGBA.data(),
                fromMesh.RGBA.size() * sizeof(glm::dvec4)),
      0)
      << pixelError << " px: the implicit selection renders as the explicit LOD mesh";
    const std::size_t meshBytes = 4 *
      (mesh.Points.size() + mesh.Connectivity.size() + mesh.Density.size());
    const std::size_t selectionBytes = selection.Items.size() * sizeof(LodDrawItem) +
      selection.FirstTet.size() * sizeof(std::size_t);
    std::printf("%.0f px: %zu items, %zu tets; explicit LOD mesh %zu B, implicit selection "
                "%zu B (%.2f B per box point)\n",
      pixelError, items.size(), mesh.Density.size(), meshBytes, selectionBytes,
      static_cast<double>(selectionBytes) / boxes->NumberOfPoints());
    EXPECT_LT(selectionBytes * 10, meshBytes);
  }
  EXPECT_GT(coarseItems, 0u) << "some node drawn coarser than full resolution";
}
