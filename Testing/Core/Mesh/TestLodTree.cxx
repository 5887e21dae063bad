// The level-of-detail octree (LagrangianLod.h), no GL needed: for any camera and pixel
// error the selected nodes cover every full-resolution cell exactly once (so the drawn
// mesh carries the whole mass: each node at level l has (cells / 2^l)^3 cells of 8^l times
// the mass), each at a level its cell counts allow; a pixel error of 0 keeps everything at
// full resolution; and a far camera coarsens.
#include "Core/Mesh/LagrangianLod.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

using namespace darksheet;

namespace
{

/// A perturbed, periodic particle grid (positions wrapped into the box).
std::vector<float> Particles(const int dims[3], const double box[3], unsigned seed)
{
  std::mt19937 random(seed);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<float> positions;
  for (int i = 0; i < dims[0]; ++i)
  {
    for (int j = 0; j < dims[1]; ++j)
    {
      for (int k = 0; k < dims[2]; ++k)
      {
        const int ijk[3] = { i, j, k };
        for (int a = 0; a < 3; ++a)
        {
          const double spacing = box[a] / dims[a];
          double x = (ijk[a] + 0.5 + noise(random)) * spacing;
          x -= std::floor(x / box[a]) * box[a];
          positions.push_back(static_cast<float>(x));
        }
      }
    }
  }
  return positions;
}

/// Number of times each full-resolution cell is covered by the items.
std::vector<int> Coverage(const LodTree& tree, const std::vector<LodDrawItem>& items,
  const int dims[3], double& massInCells)
{
  std::vector<int> covered(static_cast<std::size_t>(dims[0]) * dims[1] * dims[2], 0);
  massInCells = 0.0;
  for (const LodDrawItem& item : items)
  {
    const LodNode& node = tree.Nodes[item.Node];
    const int stride = 1 << item.Level;
    EXPECT_LE(item.Level, node.MaxLevel);
    for (int a = 0; a < 3; ++a)
    {
      EXPECT_EQ(node.Cells[a] % stride, 0);
    }
    massInCells += static_cast<double>(node.Cells[0] / stride) * (node.Cells[1] / stride) *
      (node.Cells[2] / stride) * stride * stride * stride;
    for (int i = 0; i < node.Cells[0]; ++i)
    {
      for (int j = 0; j < node.Cells[1]; ++j)
      {
        for (int k = 0; k < node.Cells[2]; ++k)
        {
          const std::size_t c =
            (static_cast<std::size_t>(node.Origin[0] + i) * dims[1] + node.Origin[1] + j) *
              dims[2] +
            node.Origin[2] + k;
          ++covered[c];
        }
      }
    }
  }
  return covered;
}

} // namespace

TEST(LodTree, SelectionCoversEveryCellOnceAtAllowedLevels)
{
  const int shapes[][3] = { { 32, 32, 32 }, { 24, 16, 40 }, { 6, 6, 6 }, { 36, 20, 12 } };
  std::mt19937 random(5);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (const auto& dims : shapes)
  {
    const double box[3] = { 100.0, 80.0, 120.0 };
    const std::vector<float> positions = Particles(dims, box, 11);
    const LodTree tree = BuildLodTree(positions.data(), dims, box, 16);
    const double cells = static_cast<double>(dims[0]) * dims[1] * dims[2];
    int coarse = 0;
    for (int trial = 0; trial < 12; ++trial)
    {
      LodProjection p;
      p.Parallel = trial % 3 == 0;
      // Some cameras sit inside the box (nodes reaching the eye plane).
      const double distance = trial < 4 ? 0.3 : 1.0 + 2.0 * trial;
      p.Forward = glm::normalize(glm::dvec3(unit(random), unit(random), unit(random)));
      p.Eye = glm::dvec3(50.0, 40.0, 60.0) - distance * 100.0 * p.Forward;
      p.PixelsPerUnit = 500.0;
      const double pixelError = trial % 4 == 1 ? 0.0 : std::pow(2.0, trial % 7);
      const std::vector<LodDrawItem> items = SelectLod(tree, p, pixelError);
      double mass = 0.0;
      const std::vector<int> covered = Coverage(tree, items, dims, mass);
      int wrong = 0;
      for (int c : covered)
      {
        wrong += c != 1;
      }
      EXPECT_EQ(wrong, 0) << dims[0] << "x" << dims[1] << "x" << dims[2] << " trial " << trial;
      EXPECT_DOUBLE_EQ(mass, cells);
      for (const LodDrawItem& item : items)
      {
        if (pixelError == 0.0)
        {
          EXPECT_EQ(item.Level, 0);
        }
        coarse += item.Level > 0;
      }
    }
    std::printf("%dx%dx%d: %zu nodes, coarsest level %d, coarse items over the trials %d\n",
      dims[0], dims[1], dims[2], tree.Nodes.size(), tree.MaxLevel, coarse);
    if (tree.MaxLevel > 0)
    {
      EXPECT_GT(coarse, 0);
    }
  }
}

// The cell extents follow the particles: an unperturbed grid has cells of exactly 2^l
// spacings at level l (the periodic unwrapping puts the wrapped corners back in place),
// so at a distance where one coarse cell projects to just under the pixel error that
// level is chosen everywhere.
TEST(LodTree, UnperturbedGridCoarsensUniformly)
{
  const int dims[3] = { 32, 32, 32 };
  const double box[3] = { 32.0, 32.0, 32.0 };
  std::vector<float> positions;
  for (int i = 0; i < 32; ++i)
  {
    for (int j = 0; j < 32; ++j)
    {
      for (int k = 0; k < 32; ++k)
      {
        positions.insert(positions.end(), { i + 0.5f, j + 0.5f, k + 0.5f });
      }
    }
  }
  const LodTree tree = BuildLodTree(positions.data(), dims, box, 16);
  ASSERT_EQ(tree.MaxLevel, 4);
  for (std::size_t n = 0; n < tree.Nodes.size(); ++n)
  {
    for (int l = 1; l <= tree.Nodes[n].MaxLevel; ++l)
    {
      EXPECT_DOUBLE_EQ(tree.CellExtent(n, l), double(1 << l));
    }
  }
  LodProjection p;
  p.Parallel = true;
  p.PixelsPerUnit = 1.0; // a level-l cell spans 2^l pixels
  for (int level = 0; level <= 4; ++level)
  {
    const std::vector<LodDrawItem> items = SelectLod(tree, p, (1 << level) + 0.5);
    for (const LodDrawItem& item : items)
    {
      EXPECT_EQ(item.Level, level);
    }
    // Children that all keep their parent's level merge back into it: the 8 roots.
    EXPECT_EQ(items.size(), 8u);
  }
}

// A full-resolution frame's draw list (FullResolutionItems): level-0 nodes covering every
// cell exactly once, as fine as the item budget allows (nodes of at most 4^3 cells when it
// allows, never more items than the budget needs), in an order that does not change.
TEST(LodTree, FullResolutionItemsCoverEveryCellOnceAtLevelZero)
{
  const int shapes[][3] = { { 32, 32, 32 }, { 24, 16, 40 }, { 6, 6, 6 }, { 36, 20, 12 } };
  for (const auto& dims : shapes)
  {
    const double box[3] = { 100.0, 80.0, 120.0 };
    const std::vector<float> positions = Particles(dims, box, 3);
    const LodTree tree = BuildLodTree(positions.data(), dims, box, 16);
    const std::size_t cells = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
    for (const std::size_t budget : { std::size_t(8), std::size_t(100), std::size_t(1) << 20 })
    {
      const std::vector<LodDrawItem> items = FullResolutionItems(tree, budget);
      double mass = 0.0;
      const std::vector<int> covered = Coverage(tree, items, dims, mass);
      int wrong = 0;
      std::size_t largest = 0;
      for (int c : covered)
      {
        wrong += c != 1;
      }
      for (const LodDrawItem& item : items)
      {
        EXPECT_EQ(item.Level, 0);
        const LodNode& node = tree.Nodes[item.Node];
        largest = std::max<std::size_t>(
          largest, std::size_t(node.Cells[0]) * node.Cells[1] * node.Cells[2]);
        // A node kept whole is a leaf or within the limit.
        EXPECT_TRUE(tree.FirstChild(item.Node) < 0 ||
          std::size_t(node.Cells[0]) * node.Cells[1] * node.Cells[2] <=
            std::max(MinFullResolutionItemCells, cells / budget));
      }
      std::printf("%dx%dx%d, budget %zu: %zu items, largest %zu cells\n", dims[0], dims[1], dims[2],
        budget, items.size(), largest);
      EXPECT_EQ(wrong, 0) << dims[0] << "x" << dims[1] << "x" << dims[2];
      EXPECT_DOUBLE_EQ(mass, static_cast<double>(cells));
      EXPECT_LE(items.size(), std::max(8 * budget, tree.RootCount));
      if (budget >= cells)
      {
        EXPECT_LE(largest, 8 * MinFullResolutionItemCells); // split down to the limit or leaves
        EXPECT_GT(items.size(), tree.RootCount);
      }
      const std::vector<LodDrawItem> again = FullResolutionItems(tree, budget);
      ASSERT_EQ(again.size(), items.size());
      for (std::size_t i = 0; i < items.size(); ++i)
      {
        EXPECT_EQ(again[i].Node, items[i].Node);
      }
    }
  }
}
