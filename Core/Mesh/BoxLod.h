// DarkSheet core: level of detail of a Lagrangian box set (LagrangianBoxes.h), the box
// path's counterpart of the grid's octree (LagrangianLod.h).
//
// Why: a distributed render holds each rank's boxes, not the whole grid, so the grid's
// octree cannot be built per rank; but a box is a block of the grid like an octree node,
// and the rule of a node that has no children works for it unchanged. BuildBoxLodTree makes
// a LodTree whose roots are the boxes (node b is box b, childless), and SelectLod (a leaf's
// rule) picks per box the coarsest level whose largest coarse cell projects to at most the
// pixel error at the box's nearest depth; a box reaching the eye plane stays at full
// resolution. The choice depends on the box and the camera only, so every rank holding a
// box draws it at the same level and the composited image is the one-rank image.
//
// Box b at level l (stride s = 2^l) is its coarse cells of stride s: allowed when s divides
// each of its cell counts and the whole grid's dims allow level l (CoarsestLodLevel, so that
// the coarse spacing s box / n is the grid LOD's). A coarse cell's corners are the box's
// points at offsets s (dx, dy, dz) from its base point, unwrapped and weighted by the rule
// of LodCell.h: the very tets the grid's LOD makes for the same coarse cell, bit for bit,
// and a coarse cell carries exactly the mass of the s^3 fine cells it replaces.
#pragma once

#include "Core/Common/Parallel.h"
#include "Core/Mesh/LagrangianBoxes.h"
#include "Core/Mesh/LagrangianLod.h"
#include "Core/Mesh/LodCell.h"
#include "Core/Mesh/PhaseSpaceMesh.h"

#include <glm/vec3.hpp>

#include <cstddef>
#include <vector>

namespace darksheet
{

/// The coarsest level box `box` of the set can be drawn at (see the file comment).
int BoxLodMaxLevel(const LagrangianBoxSet& boxes, const LagrangianBox& box);

/// The tree of childless roots, node b for box b: Origin its CellOrigin, Cells its cells,
/// MaxLevel BoxLodMaxLevel, Lo/Hi the AABB of its coarse cells' unwrapped corners at every
/// level it allows, CellExtent[l] the largest AABB side of one of its cells at level l.
/// Tree MaxLevel is CoarsestLodLevel of the grid.
LodTree BuildBoxLodTree(
  const LagrangianBoxSet& boxes, const ParallelFor& parallelFor = StdThreadParallelFor);

/// The 8 unwrapped corners (by dx + 2 dy + 4 dz) of coarse cell `coarseCell` (in coarse
/// cells per axis, < Cells / 2^level) of box `box` at `level` (<= BoxLodMaxLevel: not
/// checked).
void BoxLodCellCorners(const LagrangianBoxSet& boxes, std::size_t box, int level,
  const int coarseCell[3], glm::dvec3 corners[8]);

/// Tets of box `box` drawn at `level`: 6 per coarse cell.
std::size_t BoxLodTetCount(const LagrangianBoxSet& boxes, std::size_t box, int level);

/// Calls visit(corners, density) for every tet of box `box` at `level`, coarse cell by
/// coarse cell in the box's order (x outermost), 6 per cell in TetCorners order: its 4
/// unwrapped corners and its density (LodTetDensity with the set's TetMass), whatever the
/// density (callers decide what to do with a degenerate one).
template <typename Visit>
void ForEachBoxLodTet(const LagrangianBoxSet& boxes, std::size_t box, int level, Visit&& visit)
{
  const LagrangianBox& b = boxes.Boxes[box];
  const int stride = 1 << level;
  const double minimumVolume = LodMinimumTetVolume(boxes.Grid.Dims.data(), boxes.BoxSize.data());
  for (int i = 0; i < b.Cells[0] / stride; ++i)
  {
    for (int j = 0; j < b.Cells[1] / stride; ++j)
    {
      for (int k = 0; k < b.Cells[2] / stride; ++k)
      {
        const int cell[3] = { i, j, k };
        glm::dvec3 cellCorners[8];
        BoxLodCellCorners(boxes, box, level, cell, cellCorners);
        for (int split = 0; split < TetsPerCell; ++split)
        {
          const glm::dvec3 tet[4] = { cellCorners[TetCorners[split][0]],
            cellCorners[TetCorners[split][1]], cellCorners[TetCorners[split][2]],
            cellCorners[TetCorners[split][3]] };
          visit(tet, LodTetDensity(cellCorners, split, level, boxes.TetMass, minimumVolume));
        }
      }
    }
  }
}

} // namespace darksheet
