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

/// Measures box `box` into its node: per level, the largest AABB side of a coarse cell,
/// and the AABB of every level's corners.
void MeasureBox(const LagrangianBoxSet& boxes, std::size_t box, LodNode& node)
{
  node.Lo = glm::dvec3(1e300);
  node.Hi = glm::dvec3(-1e300);
  for (int level = 0; level <= node.MaxLevel; ++level)
  {
    const int stride = 1 << level;
    double extent = 0.0;
    for (int i = 0; i < node.Cells[0] / stride; ++i)
    {
      for (int j = 0; j < node.Cells[1] / stride; ++j)
      {
        for (int k = 0; k < node.Cells[2] / stride; ++k)
        {
          const int cell[3] = { i, j, k };
          glm::dvec3 corners[8];
          BoxLodCellCorners(boxes, box, level, cell, corners);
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
  // A leaf's bound for SelectLod (unused there: leaves are never descended into).
  node.LeastLeafExtent = node.MaxLevel >= 1 ? node.CellExtent[1] : 1e300;
}

} // namespace

int BoxLodMaxLevel(const LagrangianBoxSet& boxes, const LagrangianBox& box)
{
  const int gridLevel = CoarsestLodLevel(boxes.Grid.Dims.data(), MaxLodLevels);
  int level = 0;
  while (level < gridLevel && box.Cells[0] % (2 << level) == 0 &&
    box.Cells[1] % (2 << level) == 0 && box.Cells[2] % (2 << level) == 0)
  {
    ++level;
  }
  return level;
}

LodTree BuildBoxLodTree(const LagrangianBoxSet& boxes, const ParallelFor& parallelFor)
{
  LodTree tree;
  tree.MaxLevel = CoarsestLodLevel(boxes.Grid.Dims.data(), MaxLodLevels);
  tree.Nodes.resize(boxes.Boxes.size());
  tree.RootCount = tree.Nodes.size();
  for (std::size_t b = 0; b < boxes.Boxes.size(); ++b)
  {
    LodNode& node = tree.Nodes[b];
    for (int a = 0; a < 3; ++a)
    {
      node.Origin[a] = boxes.Boxes[b].CellOrigin[a];
      node.Cells[a] = boxes.Boxes[b].Cells[a];
    }
    node.MaxLevel = BoxLodMaxLevel(boxes, boxes.Boxes[b]);
  }
  parallelFor(tree.RootCount,
    [&](std::size_t begin, std::size_t end)
    {
      for (std::size_t b = begin; b < end; ++b)
      {
        MeasureBox(boxes, b, tree.Nodes[b]);
      }
    });
  return tree;
}

void BoxLodCellCorners(const LagrangianBoxSet& boxes, std::size_t box, int level,
  const int coarseCell[3], glm::dvec3 corners[8])
{
  const int stride = 1 << level;
  const int i = coarseCell[0] * stride, j = coarseCell[1] * stride, k = coarseCell[2] * stride;
  corners[0] = BoxPoint(boxes, box, i, j, k);
  for (int c = 1; c < 8; ++c)
  {
    const glm::dvec3 x = BoxPoint(boxes, box, i + (c & 1) * stride,
      j + ((c >> 1) & 1) * stride, k + ((c >> 2) & 1) * stride);
    corners[c] = UnwrapLodCorner(
      corners[0], x, c, stride, boxes.Grid.Dims.data(), boxes.BoxSize.data());
  }
}

std::size_t BoxLodTetCount(const LagrangianBoxSet& boxes, std::size_t box, int level)
{
  const LagrangianBox& b = boxes.Boxes[box];
  const int stride = 1 << level;
  return static_cast<std::size_t>(TetsPerCell) * (b.Cells[0] / stride) * (b.Cells[1] / stride) *
    (b.Cells[2] / stride);
}

} // namespace darksheet
