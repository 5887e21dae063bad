// DarkSheet core: level of detail of a Lagrangian box set (LagrangianBoxes.h), the box
// path's counterpart of the grid's octree (LagrangianLod.h).
//
// Why: a distributed render holds each rank's boxes, not the whole grid, so the grid's
// octree cannot be built per rank; but a box is a block of the grid like an octree root. So
// BuildBoxLodTree makes a LodTree whose roots are the boxes, each split as LagrangianLod.h
// splits a root (an axis halved while it has >= 4 cells and an even count, down to leaves
// of 2^3 cells), measured from the box's own points, and SelectLod picks the nodes and
// levels (the coarsest level whose largest coarse cell projects to at most the pixel error
// at the node's nearest depth; a node reaching the eye plane is drawn at full resolution).
// Why not the boxes alone as childless roots: one stretched cell keeps a whole box at full
// resolution, and at the box edges a rank holds (8^3 and up) almost no box coarsens (the
// real z = 3 snapshot at 8 px: none of 64, where the octree draws half its blocks at level
// 1). A node's level depends on its box and the camera only, so every rank holding a box
// draws it alike and the composited image is the one-rank image.
//
// A node at level l (stride s = 2^l) is its coarse cells of stride s: allowed when s
// divides each of its cell counts and the whole grid's dims allow level l (CoarsestLodLevel,
// so that the coarse spacing s box / n is the grid LOD's). A coarse cell's corners are the
// box's points at offsets s (dx, dy, dz) from its base point, unwrapped and weighted by the
// rule of LodCell.h: the very tets the grid's LOD makes for the same coarse cell, bit for
// bit, and a coarse cell carries exactly the mass of the s^3 fine cells it replaces. A box
// set of the whole grid cut at edge e and the grid's tree with roots of e cells are the same
// tree, so they select the same nodes and draw the same tets.
#pragma once

#include "Core/Common/Parallel.h"
#include "Core/Mesh/LagrangianBoxes.h"
#include "Core/Mesh/LagrangianLod.h"
#include "Core/Mesh/LodCell.h"
#include "Core/Mesh/PhaseSpaceMesh.h"

#include <glm/vec3.hpp>

#include <cstddef>
#include <memory>
#include <vector>

namespace darksheet
{

/// The octree of a box set: Tree's roots are the boxes in set order (root b is box b), each
/// root's subtree after the roots as LodTree stores them; a node's Origin is its first cell
/// in grid indices (its box's CellOrigin plus its offset in the box, not taken modulo the
/// grid: a box may wrap), Cells its cells. A node's box is its root (BoxOf), not stored.
struct BoxLodTree
{
  LodTree Tree;

  std::size_t BoxOf(std::size_t node) const { return this->Tree.RootOf(node); }
};

/// The coarsest level a block of `cells` cells of the set's grid can be drawn at: the
/// largest l <= CoarsestLodLevel(grid dims, MaxLodLevels) with 2^l dividing every count.
int BoxLodMaxLevel(const LagrangianBoxSet& boxes, const std::array<int, 3>& cells);

/// The tree (see the file comment), per node MaxLevel, Lo/Hi (the AABB of its coarse cells'
/// unwrapped corners at every level it allows), CellExtent(l) (the largest AABB side of one
/// of its cells at level l) and LeastLeafExtent as LagrangianLod.h defines and rounds them.
/// Tree MaxLevel is CoarsestLodLevel of the grid. Nodes are measured concurrently. Throws
/// darksheet::Error where a box passes the tree's 16-bit cell coordinates.
BoxLodTree BuildBoxLodTree(
  const LagrangianBoxSet& boxes, const ParallelFor& parallelFor = StdThreadParallelFor);

/// The 8 unwrapped corners (by dx + 2 dy + 4 dz) of the cell of stride 2^level whose base
/// is point `base` (box-local point indices, each < Cells) of box `box`. Not checked: the
/// cell must lie in the box.
void BoxLodCellCorners(const LagrangianBoxSet& boxes, std::size_t box, const int base[3],
  int level, glm::dvec3 corners[8]);

/// Tets of a draw item (SelectLod over the tree's Tree): 6 per coarse cell of its node.
std::size_t BoxLodTetCount(const BoxLodTree& tree, const LodDrawItem& item);

/// A selection of a box set's octree with its tets left implicit, as the exact renderer
/// draws it (TetMeshView::BoxLod): tet t is tet t - FirstTet[k] of item k, in
/// ForEachBoxLodTet's order, so the tets are those an explicit LOD mesh of the same items
/// holds (Rendering/PhaseSpaceLodMesh.h: 68 B per tet), here for 16 B per item. It owns
/// the box set and the tree it refers to (shared), so that a frame computed on another
/// thread keeps them while the pipeline replaces them.
struct BoxLodSelection
{
  std::shared_ptr<const LagrangianBoxSet> Boxes;
  std::shared_ptr<const BoxLodTree> Tree;
  std::vector<LodDrawItem> Items;
  std::vector<std::size_t> FirstTet; ///< per item, then the total
  double MinimumVolume = 0.0;        ///< LodMinimumTetVolume of the set's grid

  std::size_t NumberOfTets() const { return this->FirstTet.empty() ? 0 : this->FirstTet.back(); }
  /// The item of tet `tet` (< NumberOfTets, not checked); item `hint` and the one after it
  /// are tried before a search.
  std::size_t ItemOfTet(std::size_t tet, std::size_t hint) const;
  /// Tet `itemTet` of item `item`: its corners rounded to float as the explicit LOD mesh
  /// stores them, and its density, 0 where that mesh leaves the tet out (not positive and
  /// finite as a float).
  float Tet(std::size_t item, std::size_t itemTet, float corners[4][3]) const;
};

/// The selection of `items` (SelectLod over tree->Tree) of `boxes` (tree: its BuildBoxLodTree).
BoxLodSelection SelectBoxLodTets(std::shared_ptr<const LagrangianBoxSet> boxes,
  std::shared_ptr<const BoxLodTree> tree, std::vector<LodDrawItem> items);

/// Calls visit(corners, density) for every tet of draw item `item`: its node's coarse cells
/// at its level in the node's order (x outermost), 6 per cell in TetCorners order: the 4
/// unwrapped corners and the density (LodTetDensity with the set's TetMass), whatever the
/// density (callers decide what to do with a degenerate one).
template <typename Visit>
void ForEachBoxLodTet(
  const LagrangianBoxSet& boxes, const BoxLodTree& tree, const LodDrawItem& item, Visit&& visit)
{
  const LodNode& node = tree.Tree.Nodes[static_cast<std::size_t>(item.Node)];
  const std::size_t box = tree.BoxOf(static_cast<std::size_t>(item.Node));
  const std::array<int, 3>& boxOrigin = boxes.Boxes[box].CellOrigin;
  const int stride = 1 << item.Level;
  const double minimumVolume = LodMinimumTetVolume(boxes.Grid.Dims.data(), boxes.BoxSize.data());
  for (int i = 0; i < node.Cells[0]; i += stride)
  {
    for (int j = 0; j < node.Cells[1]; j += stride)
    {
      for (int k = 0; k < node.Cells[2]; k += stride)
      {
        const int base[3] = { node.Origin[0] - boxOrigin[0] + i,
          node.Origin[1] - boxOrigin[1] + j, node.Origin[2] - boxOrigin[2] + k };
        glm::dvec3 cellCorners[8];
        BoxLodCellCorners(boxes, box, base, item.Level, cellCorners);
        for (int split = 0; split < TetsPerCell; ++split)
        {
          const glm::dvec3 tet[4] = { cellCorners[TetCorners[split][0]],
            cellCorners[TetCorners[split][1]], cellCorners[TetCorners[split][2]],
            cellCorners[TetCorners[split][3]] };
          visit(tet, LodTetDensity(cellCorners, split, item.Level, boxes.TetMass, minimumVolume));
        }
      }
    }
  }
}

} // namespace darksheet
