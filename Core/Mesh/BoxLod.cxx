#include "Core/Mesh/BoxLod.h"

#include <algorithm>

namespace darksheet
{

namespace
{

/// The raw xyz of box point (i, j, k) (LagrangianBoxes.h's local point order).
glm::dvec3 BoxPoint(const LagrangianBoxSet& boxes, std::size_t box, int i, int j, int k)
{
  const LagrangianBox& b = boxes.Boxes[box];
  const std::size_t local =
    (static_cast<std::size_t>(i) * (b.Cells[1] + 1) + j) * (b.Cells[2] + 1) + k;
  const float* p = boxes.Points.data() + 3 * (boxes.FirstPoint[box] + local);
  return glm::dvec3(p[0], p[1], p[2]);
}

/// Appends the children of node `index` as LagrangianLod.h splits a node (LodNodeHalves; no
/// such axis: a leaf), so that a whole-grid box set's tree is the grid's tree node for node.
void Split(const LagrangianBoxSet& boxes, BoxLodTree& tree, std::size_t index)
{
  const LodNode parent = tree.Tree.Nodes[index];
  int halves[3];
  if (!LodNodeHalves(parent.Cells, halves))
  {
    return;
  }
  LodNode& node = tree.Tree.Nodes[index];
  node.FirstChild = static_cast<int>(tree.Tree.Nodes.size());
  node.ChildCount = halves[0] * halves[1] * halves[2];
  for (int x = 0; x < halves[0]; ++x)
  {
    for (int y = 0; y < halves[1]; ++y)
    {
      for (int z = 0; z < halves[2]; ++z)
      {
        LodNode child;
        const int part[3] = { x, y, z };
        std::array<int, 3> cells;
        for (int a = 0; a < 3; ++a)
        {
          cells[a] = child.Cells[a] = parent.Cells[a] / halves[a];
          child.Origin[a] = parent.Origin[a] + part[a] * child.Cells[a];
        }
        child.MaxLevel = BoxLodMaxLevel(boxes, cells);
        tree.Tree.Nodes.push_back(child);
        tree.Box.push_back(tree.Box[index]);
      }
    }
  }
}

/// Measures node `index` from its box's points: per level its coarse cells' largest AABB
/// side, and the AABB of every level's corners.
void Measure(const LagrangianBoxSet& boxes, BoxLodTree& tree, std::size_t index)
{
  LodNode& node = tree.Tree.Nodes[index];
  const std::size_t box = tree.Box[index];
  const std::array<int, 3>& boxOrigin = boxes.Boxes[box].CellOrigin;
  node.Lo = glm::dvec3(1e300);
  node.Hi = glm::dvec3(-1e300);
  for (int level = 0; level <= node.MaxLevel; ++level)
  {
    const int stride = 1 << level;
    double extent = 0.0;
    for (int i = 0; i < node.Cells[0]; i += stride)
    {
      for (int j = 0; j < node.Cells[1]; j += stride)
      {
        for (int k = 0; k < node.Cells[2]; k += stride)
        {
          const int base[3] = { node.Origin[0] - boxOrigin[0] + i,
            node.Origin[1] - boxOrigin[1] + j, node.Origin[2] - boxOrigin[2] + k };
          glm::dvec3 corners[8];
          BoxLodCellCorners(boxes, box, base, level, corners);
          glm::dvec3 lo = corners[0], hi = corners[0];
          for (int c = 1; c < 8; ++c)
          {
            lo = glm::min(lo, corners[c]);
            hi = glm::max(hi, corners[c]);
          }
          node.Lo = glm::min(node.Lo, lo);
          node.Hi = glm::max(node.Hi, hi);
          const glm::dvec3 side = hi - lo;
          extent = std::max(extent, std::max(side.x, std::max(side.y, side.z)));
        }
      }
    }
    node.CellExtent[level] = extent;
  }
}

} // namespace

int BoxLodMaxLevel(const LagrangianBoxSet& boxes, const std::array<int, 3>& cells)
{
  const int gridLevel = CoarsestLodLevel(boxes.Grid.Dims.data(), MaxLodLevels);
  int level = 0;
  while (level < gridLevel && cells[0] % (2 << level) == 0 && cells[1] % (2 << level) == 0 &&
    cells[2] % (2 << level) == 0)
  {
    ++level;
  }
  return level;
}

BoxLodTree BuildBoxLodTree(const LagrangianBoxSet& boxes, const ParallelFor& parallelFor)
{
  BoxLodTree tree;
  tree.Tree.MaxLevel = CoarsestLodLevel(boxes.Grid.Dims.data(), MaxLodLevels);
  for (std::size_t b = 0; b < boxes.Boxes.size(); ++b)
  {
    LodNode root;
    for (int a = 0; a < 3; ++a)
    {
      root.Origin[a] = boxes.Boxes[b].CellOrigin[a];
      root.Cells[a] = boxes.Boxes[b].Cells[a];
    }
    root.MaxLevel = BoxLodMaxLevel(boxes, boxes.Boxes[b].Cells);
    tree.Tree.Nodes.push_back(root);
    tree.Box.push_back(b);
  }
  tree.Tree.RootCount = tree.Tree.Nodes.size();
  // Breadth first, as LagrangianLod.h numbers its nodes: children after all earlier nodes.
  for (std::size_t n = 0; n < tree.Tree.Nodes.size(); ++n)
  {
    Split(boxes, tree, n);
  }
  // Every node from its own cells (independent, so in any order), then the leaves' least
  // extent upwards: children come after their parent.
  parallelFor(tree.Tree.Nodes.size(),
    [&](std::size_t begin, std::size_t end)
    {
      for (std::size_t n = begin; n < end; ++n)
      {
        Measure(boxes, tree, n);
      }
    });
  for (std::size_t n = tree.Tree.Nodes.size(); n-- > 0;)
  {
    LodNode& node = tree.Tree.Nodes[n];
    if (node.FirstChild < 0)
    {
      node.LeastLeafExtent = node.MaxLevel >= 1 ? node.CellExtent[1] : 1e300;
      continue;
    }
    node.LeastLeafExtent = 1e300;
    for (int c = node.FirstChild; c < node.FirstChild + node.ChildCount; ++c)
    {
      node.LeastLeafExtent = std::min(node.LeastLeafExtent, tree.Tree.Nodes[c].LeastLeafExtent);
    }
  }
  return tree;
}

void BoxLodCellCorners(const LagrangianBoxSet& boxes, std::size_t box, const int base[3],
  int level, glm::dvec3 corners[8])
{
  const int stride = 1 << level;
  corners[0] = BoxPoint(boxes, box, base[0], base[1], base[2]);
  for (int c = 1; c < 8; ++c)
  {
    const glm::dvec3 x = BoxPoint(boxes, box, base[0] + (c & 1) * stride,
      base[1] + ((c >> 1) & 1) * stride, base[2] + ((c >> 2) & 1) * stride);
    corners[c] = UnwrapLodCorner(
      corners[0], x, c, stride, boxes.Grid.Dims.data(), boxes.BoxSize.data());
  }
}

std::size_t BoxLodTetCount(const BoxLodTree& tree, const LodDrawItem& item)
{
  const LodNode& node = tree.Tree.Nodes[static_cast<std::size_t>(item.Node)];
  const int stride = 1 << item.Level;
  return static_cast<std::size_t>(TetsPerCell) * (node.Cells[0] / stride) *
    (node.Cells[1] / stride) * (node.Cells[2] / stride);
}

} // namespace darksheet
