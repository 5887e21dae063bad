#include "Core/Mesh/BoxLod.h"

#include "Core/Mesh/TetMeshView.h"

#include <algorithm>
#include <limits>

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

/// Measures node `index`, a block of box `box`, from the box's points: per level its coarse
/// cells' largest AABB side, and the AABB of every level's corners (LeastLeafExtent: later,
/// from the leaves).
void Measure(const LagrangianBoxSet& boxes, std::size_t box, LodTree& tree, std::size_t index)
{
  const LodNode& node = tree.Nodes[index];
  const std::array<int, 3>& boxOrigin = boxes.Boxes[box].CellOrigin;
  const double infinity = std::numeric_limits<double>::infinity();
  glm::dvec3 nodeLo(infinity), nodeHi(-infinity);
  std::array<double, MaxLodLevels + 1> extent{};
  for (int level = 0; level <= node.MaxLevel; ++level)
  {
    const int stride = 1 << level;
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
          nodeLo = glm::min(nodeLo, lo);
          nodeHi = glm::max(nodeHi, hi);
          const glm::dvec3 side = hi - lo;
          extent[level] = std::max(extent[level], std::max(side.x, std::max(side.y, side.z)));
        }
      }
    }
  }
  SetLodNodeMeasures(tree, index, nodeLo, nodeHi, extent);
}

} // namespace

int BoxLodMaxLevel(const LagrangianBoxSet& boxes, const std::array<int, 3>& cells)
{
  return LodNodeMaxLevel(cells.data(), CoarsestLodLevel(boxes.Grid.Dims.data(), MaxLodLevels));
}

BoxLodTree BuildBoxLodTree(const LagrangianBoxSet& boxes, const ParallelFor& parallelFor)
{
  // Split as LagrangianLod.h splits its roots, so that a whole-grid box set's tree is the
  // grid's tree node for node.
  std::vector<LodBlock> roots(boxes.Boxes.size());
  for (std::size_t b = 0; b < boxes.Boxes.size(); ++b)
  {
    roots[b].Origin = boxes.Boxes[b].CellOrigin;
    roots[b].Cells = boxes.Boxes[b].Cells;
  }
  BoxLodTree tree;
  tree.Tree = LodTreeOfBlocks(
    roots, CoarsestLodLevel(boxes.Grid.Dims.data(), MaxLodLevels), "the Lagrangian boxes");
  // Every node from its own cells (independent, so in any order), then the leaves' least
  // extent upwards.
  parallelFor(tree.Tree.Nodes.size(),
    [&](std::size_t begin, std::size_t end)
    {
      for (std::size_t n = begin; n < end; ++n)
      {
        Measure(boxes, tree.BoxOf(n), tree.Tree, n);
      }
    });
  SetLodLeastLeafExtents(tree.Tree);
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

TetMeshView ViewOfBoxLod(const BoxLodSelection& selection)
{
  TetMeshView view;
  view.Boxes = selection.Boxes.get();
  view.BoxLod = &selection;
  view.NumberOfTets = selection.NumberOfTets();
  return view;
}

BoxLodSelection SelectBoxLodTets(std::shared_ptr<const LagrangianBoxSet> boxes,
  std::shared_ptr<const BoxLodTree> tree, std::vector<LodDrawItem> items)
{
  BoxLodSelection selection;
  selection.FirstTet.reserve(items.size() + 1);
  std::size_t tets = 0;
  for (const LodDrawItem& item : items)
  {
    selection.FirstTet.push_back(tets);
    tets += BoxLodTetCount(*tree, item);
  }
  selection.FirstTet.push_back(tets);
  selection.MinimumVolume = LodMinimumTetVolume(boxes->Grid.Dims.data(), boxes->BoxSize.data());
  selection.Boxes = std::move(boxes);
  selection.Tree = std::move(tree);
  selection.Items = std::move(items);
  return selection;
}

std::size_t BoxLodSelection::ItemOfTet(std::size_t tet, std::size_t hint) const
{
  for (std::size_t k = hint; k < std::min(hint + 2, this->Items.size()); ++k)
  {
    if (this->FirstTet[k] <= tet && tet < this->FirstTet[k + 1])
    {
      return k;
    }
  }
  return static_cast<std::size_t>(
    std::upper_bound(this->FirstTet.begin(), this->FirstTet.end(), tet) - this->FirstTet.begin() -
    1);
}

float BoxLodSelection::Tet(std::size_t item, std::size_t itemTet, float corners[4][3]) const
{
  const LodDrawItem& draw = this->Items[item];
  const LodNode& node = this->Tree->Tree.Nodes[static_cast<std::size_t>(draw.Node)];
  const std::size_t box = this->Tree->BoxOf(static_cast<std::size_t>(draw.Node));
  const std::array<int, 3>& boxOrigin = this->Boxes->Boxes[box].CellOrigin;
  const int stride = 1 << draw.Level;
  // ForEachBoxLodTet's order: coarse cells x outermost, 6 tets each.
  const std::size_t cell = itemTet / TetsPerCell;
  const int split = static_cast<int>(itemTet % TetsPerCell);
  const std::size_t ny = static_cast<std::size_t>(node.Cells[1] / stride);
  const std::size_t nz = static_cast<std::size_t>(node.Cells[2] / stride);
  const int ijk[3] = { static_cast<int>(cell / (ny * nz)), static_cast<int>((cell / nz) % ny),
    static_cast<int>(cell % nz) };
  int base[3];
  for (int a = 0; a < 3; ++a)
  {
    base[a] = node.Origin[a] - boxOrigin[a] + ijk[a] * stride;
  }
  glm::dvec3 cellCorners[8];
  BoxLodCellCorners(*this->Boxes, box, base, draw.Level, cellCorners);
  for (int v = 0; v < 4; ++v)
  {
    for (int a = 0; a < 3; ++a)
    {
      corners[v][a] = static_cast<float>(cellCorners[TetCorners[split][v]][a]);
    }
  }
  const float density =
    LodTetDensity(cellCorners, split, draw.Level, this->Boxes->TetMass, this->MinimumVolume);
  return density > 0.0f && density < std::numeric_limits<float>::max() ? density : 0.0f;
}

} // namespace darksheet
