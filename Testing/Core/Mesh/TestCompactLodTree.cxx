// The compact level-of-detail octree (LagrangianLod.h, BoxLod.h; issue 11 §4): the host
// memory a rank holds for it stays at most 10 B per cell (so that the box path holds at
// most 64 B per particle with its octree), and its float numbers are conservative and
// tight: every node's float bounds contain the exact double AABB of its cells' unwrapped
// corners at every level it allows, its float extents are at least the exact ones, and
// each is the nearest float on its side (no float lies between it and the exact number).
#include "Core/Common/Error.h"
#include "Core/IO/SnapshotIO.h"
#include "Core/Mesh/BoxLod.h"
#include "Core/Mesh/LagrangianBlock.h"
#include "Core/Mesh/LagrangianBoxes.h"
#include "Core/Mesh/LagrangianGrid.h"
#include "Core/Mesh/LagrangianLod.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

using namespace darksheet;

namespace
{

/// The budget of issue 11 §4 left to the octree: 64 B per particle held, of which the box
/// path itself holds up to 53 B (Documentation/distributed.md).
constexpr double MaxOctreeBytesPerCell = 10.0;

/// The engines' root size of the grid's tree (Engine/EngineLayout.h, layout::LodRootCells).
constexpr int GridRootCells = 16;

struct Snapshot
{
  ParticleSet Set;
  LagrangianGrid Grid;
  std::vector<float> Positions; ///< xyz in Lagrangian order
};

/// The 32^3 GADGET-4 snapshot (z = 0, shell-crossed, particles wrapped across the box).
const Snapshot& Snapshot32()
{
  static const Snapshot s = []
  {
    Snapshot out;
    const std::string file =
      std::string(DARKSHEET_TEST_DATA_DIR) + "/gadget4-n32/hdf5/snapshot_003.hdf5";
    out.Set = ReadSnapshot(file);
    out.Grid = SortIntoLagrangianOrder(out.Set, { 0, 0, 0 }, file);
    const float* xyz = reinterpret_cast<const float*>(out.Set.Positions.data());
    out.Positions.assign(xyz, xyz + 3 * out.Set.Size());
    return out;
  }();
  return s;
}

/// The boxes of `block` at edge `edge`, from the block's particles as a reader delivers them.
LagrangianBoxSet BoxesOf(const Snapshot& s, const LagrangianBlock& block, int edge)
{
  std::vector<float> xyz(3 * BlockParticleCount(s.Grid, block));
  for (std::size_t local = 0; local < xyz.size() / 3; ++local)
  {
    std::memcpy(&xyz[3 * local], &s.Positions[3 * BlockLagrangianIndex(s.Grid, block, local)],
      3 * sizeof(float));
  }
  return BoxesOfBlock(xyz.data(), s.Grid, block, s.Set.BoxSize, s.Set.ParticleMass, edge);
}

double CellsOf(const LagrangianBoxSet& boxes)
{
  double cells = 0.0;
  for (const LagrangianBox& box : boxes.Boxes)
  {
    cells += static_cast<double>(box.CellCount());
  }
  return cells;
}

/// What a node's cells measure exactly (double, before any rounding), from the box set's
/// coarse cell corners (BoxLodCellCorners, the corners the tets are drawn from).
struct ExactMeasure
{
  double Lo[3], Hi[3];
  double Extent[MaxLodLevels + 1] = {};
};

ExactMeasure Measure(const LagrangianBoxSet& boxes, std::size_t box, const LodNode& node)
{
  ExactMeasure m;
  std::fill(m.Lo, m.Lo + 3, std::numeric_limits<double>::infinity());
  std::fill(m.Hi, m.Hi + 3, -std::numeric_limits<double>::infinity());
  const std::array<int, 3>& origin = boxes.Boxes[box].CellOrigin;
  for (int level = 0; level <= node.MaxLevel; ++level)
  {
    const int stride = 1 << level;
    for (int i = 0; i < node.Cells[0]; i += stride)
    {
      for (int j = 0; j < node.Cells[1]; j += stride)
      {
        for (int k = 0; k < node.Cells[2]; k += stride)
        {
          const int base[3] = { node.Origin[0] - origin[0] + i, node.Origin[1] - origin[1] + j,
            node.Origin[2] - origin[2] + k };
          glm::dvec3 corners[8];
          BoxLodCellCorners(boxes, box, base, level, corners);
          for (int a = 0; a < 3; ++a)
          {
            double lo = corners[0][a], hi = corners[0][a];
            for (const glm::dvec3& c : corners)
            {
              lo = std::min(lo, c[a]);
              hi = std::max(hi, c[a]);
            }
            m.Lo[a] = std::min(m.Lo[a], lo);
            m.Hi[a] = std::max(m.Hi[a], hi);
            m.Extent[level] = std::max(m.Extent[level], hi - lo);
          }
        }
      }
    }
  }
  return m;
}

/// `f` is at most `exact` with no float in between (`below`), or at least it (else).
bool NearestFloatOnItsSide(float f, double exact, bool below)
{
  const float inf = std::numeric_limits<float>::infinity();
  return below ? f <= exact && std::nextafter(f, inf) > exact
               : f >= exact && std::nextafter(f, -inf) < exact;
}

struct BoundsCheck
{
  std::size_t Nodes = 0, Wrong = 0, RoundedExtents = 0;
};

/// Checks every node of `tree` against the exact measures of its cells in `boxes` (node n of
/// the tree is a block of box BoxOfNode(n)).
template <typename BoxOfNode>
BoundsCheck CheckBounds(const LagrangianBoxSet& boxes, const LodTree& tree, BoxOfNode boxOfNode)
{
  BoundsCheck check;
  std::vector<float> leastLeaf(tree.Nodes.size(), std::numeric_limits<float>::infinity());
  for (std::size_t n = tree.Nodes.size(); n-- > 0;)
  {
    const LodNode& node = tree.Nodes[n];
    const ExactMeasure m = Measure(boxes, boxOfNode(n), node);
    bool ok = true;
    for (int a = 0; a < 3; ++a)
    {
      ok = ok && NearestFloatOnItsSide(node.Lo[a], m.Lo[a], true) &&
        NearestFloatOnItsSide(node.Hi[a], m.Hi[a], false);
    }
    for (int l = 1; l <= node.MaxLevel; ++l)
    {
      const double extent = tree.CellExtent(n, l);
      ok = ok && NearestFloatOnItsSide(static_cast<float>(extent), m.Extent[l], false);
      check.RoundedExtents += extent > m.Extent[l];
    }
    // The least leaf extent: the leaves' own level-1 extents (never below the exact ones),
    // infinite for a leaf allowing level 0 only.
    const int firstChild = tree.FirstChild(n);
    if (firstChild < 0)
    {
      leastLeaf[n] = node.MaxLevel >= 1 ? static_cast<float>(tree.CellExtent(n, 1))
                                        : std::numeric_limits<float>::infinity();
    }
    for (int c = firstChild; firstChild >= 0 && c < firstChild + node.ChildCount; ++c)
    {
      leastLeaf[n] = std::min(leastLeaf[n], leastLeaf[c]);
    }
    ok = ok && tree.LeastLeafExtent(n) == leastLeaf[n];
    check.Wrong += !ok;
    ++check.Nodes;
  }
  return check;
}

} // namespace

// Bytes per cell the octree holds (the nodes' and every vector's capacity), for the 32^3
// snapshot's boxes at edge 8 as 1 to 4 ranks hold them (their slabs' boxes; 3 ranks leave
// remainder boxes of 2 and 3 cells, which hold more nodes per cell) and for the grid's tree
// of the whole 32^3 grid.
TEST(CompactLodTree, HoldsAtMostTenBytesPerCell)
{
  const Snapshot& s = Snapshot32();
  for (int ranks : { 1, 2, 3, 4 })
  {
    for (int piece = 0; piece < ranks; ++piece)
    {
      const LagrangianBoxSet boxes = BoxesOf(s, SlabOfPiece(s.Grid, piece, ranks), 8);
      const BoxLodTree tree = BuildBoxLodTree(boxes);
      const double perCell = tree.Tree.HostBytes() / CellsOf(boxes);
      std::printf("boxes at edge 8, %d rank(s), piece %d: %zu boxes, %zu nodes of %zu B, %zu "
                  "inner of %zu B more, %zu B: %.2f B per cell\n",
        ranks, piece, boxes.Boxes.size(), tree.Tree.Nodes.size(), sizeof(LodNode),
        tree.Tree.Inners.size(), sizeof(LodInnerNode), tree.Tree.HostBytes(), perCell);
      EXPECT_LE(perCell, MaxOctreeBytesPerCell) << ranks << " ranks, piece " << piece;
    }
  }
  const int* dims = s.Grid.Dims.data();
  const LodTree grid = BuildLodTree(s.Positions.data(), dims, s.Set.BoxSize, GridRootCells);
  const double cells = static_cast<double>(s.Grid.NumberOfPoints()); // periodic: one per particle
  const double perCell = grid.HostBytes() / cells;
  std::printf("grid tree of 32^3, roots of %d cells: %zu nodes, %zu inner, %zu B: %.2f B per "
              "cell\n",
    GridRootCells, grid.Nodes.size(), grid.Inners.size(), grid.HostBytes(), perCell);
  EXPECT_LE(perCell, MaxOctreeBytesPerCell);
  // HostBytes counts what is held: the vectors are exactly sized.
  EXPECT_EQ(grid.HostBytes(),
    grid.Nodes.size() * sizeof(LodNode) + grid.Inners.size() * sizeof(LodInnerNode) +
      grid.RootCount * sizeof(std::uint32_t));
}

// Conservative and tight: checked against the exact measures of every node of the box trees
// (the whole grid at edge 8, and slabs cut at edge 6: remainder boxes, odd counts below) and of
// the grid's tree (its node n is node n of the whole-grid box tree of edge 16, TestBoxLod,
// so box BoxOf(n) of that set holds its cells).
TEST(CompactLodTree, FloatBoundsContainTheExactOnes)
{
  const Snapshot& s = Snapshot32();
  std::vector<LagrangianBoxSet> sets;
  sets.push_back(BoxesOf(s, WholeGridBlock(s.Grid), 8));
  for (int piece = 0; piece < 3; ++piece)
  {
    sets.push_back(BoxesOf(s, SlabOfPiece(s.Grid, piece, 3), 6));
  }
  for (const LagrangianBoxSet& boxes : sets)
  {
    const BoxLodTree tree = BuildBoxLodTree(boxes);
    const BoundsCheck check =
      CheckBounds(boxes, tree.Tree, [&](std::size_t n) { return tree.BoxOf(n); });
    std::printf("box tree, %zu boxes: %zu nodes, %zu wrong, %zu extents rounded up\n",
      boxes.Boxes.size(), check.Nodes, check.Wrong, check.RoundedExtents);
    EXPECT_EQ(check.Nodes, tree.Tree.Nodes.size());
    EXPECT_EQ(check.Wrong, 0u);
  }
  const LagrangianBoxSet whole16 = BoxesOf(s, WholeGridBlock(s.Grid), GridRootCells);
  const BoxLodTree boxTree16 = BuildBoxLodTree(whole16);
  const LodTree grid =
    BuildLodTree(s.Positions.data(), s.Grid.Dims.data(), s.Set.BoxSize, GridRootCells);
  ASSERT_EQ(grid.Nodes.size(), boxTree16.Tree.Nodes.size());
  const BoundsCheck check =
    CheckBounds(whole16, grid, [&](std::size_t n) { return boxTree16.BoxOf(n); });
  std::printf("grid tree: %zu nodes, %zu wrong, %zu extents rounded up\n", check.Nodes, check.Wrong,
    check.RoundedExtents);
  EXPECT_EQ(check.Wrong, 0u);
  // The check can fail: extents are differences of floats, most of them not floats, so the
  // rounding is exercised; and a node's bounds moved inward by one float are caught.
  EXPECT_GT(check.RoundedExtents, 0u);
  LodTree shrunk = grid;
  LodNode& node = shrunk.Nodes[shrunk.Nodes.size() / 2];
  node.Hi.y = std::nextafter(node.Hi.y, -std::numeric_limits<float>::infinity());
  EXPECT_EQ(
    CheckBounds(whole16, shrunk, [&](std::size_t n) { return boxTree16.BoxOf(n); }).Wrong, 1u);
}

// The rounding itself: the nearest float on the asked side, exact floats unchanged.
TEST(CompactLodTree, RoundingIsOutward)
{
  for (double x : { 0.1, -0.1, 1.0 / 3.0, -2.0 / 3.0, 1e-30, 50000.0 / 3.0, 0.5, -7.0, 0.0 })
  {
    EXPECT_TRUE(NearestFloatOnItsSide(LodFloatAtMost(x), x, true)) << x;
    EXPECT_TRUE(NearestFloatOnItsSide(LodFloatAtLeast(x), x, false)) << x;
  }
  EXPECT_EQ(LodFloatAtMost(0.5), 0.5f);
  EXPECT_EQ(LodFloatAtLeast(-7.0), -7.0f);
  EXPECT_EQ(LodFloatAtLeast(std::numeric_limits<double>::infinity()),
    std::numeric_limits<float>::infinity());
}

// Blocks past the 16-bit cell coordinates are refused with an error naming the input, not
// truncated.
TEST(CompactLodTree, TooLargeBlocksAreAnError)
{
  LodBlock block;
  block.Origin = { 65530, 0, 0 };
  block.Cells = { 8, 8, 8 };
  try
  {
    LodTreeOfBlocks({ block }, 3, "test boxes");
    ADD_FAILURE() << "no error";
  }
  catch (const Error& e)
  {
    EXPECT_NE(std::string(e.what()).find("test boxes"), std::string::npos) << e.what();
  }
  block.Origin = { 65527, 0, 0 };
  EXPECT_EQ(LodTreeOfBlocks({ block }, 3, "test boxes").Nodes.size(), 73u);
}
