// DarkSheet core: the phase-space mesh as Lagrangian boxes, with implicit tets.
//
// Why: the explicit tet mesh costs about 190 bytes per particle (4 indices and a density
// per tet, 6 tets per particle). A box of the Lagrangian grid needs only its particles'
// positions: its tets follow from the grid (TetCorners of PhaseSpaceMesh.h) and their
// densities from the tet mass and the corners. Boxes are also the unit that moves between
// ranks of a distributed render: every rank receives the boxes that meet its brick.
//
// A box is the cells [CellOrigin, CellOrigin + Cells) of the Lagrangian grid (origin in
// [0, n) per axis; cells taken periodically, so a box may wrap), holding its
// (a+1)(b+1)(c+1) corner particles, the grid points CellOrigin + (i, j, k) mod n, with the
// positions as read (in [0, box)), local point index (i * (b+1) + j) * (c+1) + k. Its
// cell (i, j, k) is local cell (i * b + j) * c + k, and its tet 6 * cell + s is split s
// of that cell (TetCorners). Corners are unwrapped with the serial mesh's rule
// (PeriodicShift relative to the cell's base corner plus its Lagrangian offset, the shift
// added in double, rounded to float), so each tet is the serial mesh's tet of that cell,
// bit for bit, and its density is m_tet / max(|V|, MinimumRelativeTetVolume * cell / 6)
// in the same arithmetic as PhaseSpaceTessellation::FillCells.
//
// Constant particle mass only (the reader's and the source's case); per-particle masses
// keep the explicit mesh.
#pragma once

#include "Core/Common/Parallel.h"
#include "Core/Mesh/LagrangianBlock.h"
#include "Core/Mesh/LagrangianGrid.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace darksheet
{

struct LagrangianBox
{
  std::array<int, 3> CellOrigin{ 0, 0, 0 };
  std::array<int, 3> Cells{ 0, 0, 0 };

  std::size_t CellCount() const
  {
    return static_cast<std::size_t>(this->Cells[0]) * this->Cells[1] * this->Cells[2];
  }
  std::size_t PointCount() const
  {
    return static_cast<std::size_t>(this->Cells[0] + 1) * (this->Cells[1] + 1) *
      (this->Cells[2] + 1);
  }
};

/// A set of boxes of one Lagrangian grid and their points, box after box.
struct LagrangianBoxSet
{
  LagrangianGrid Grid;
  std::array<double, 3> BoxSize{ 0.0, 0.0, 0.0 }; ///< the periodic box, code length units
  /// Particle mass / 6, as FillCells computes it (its 4 vertex masses summed in double,
  /// divided by 24), so that TetDensity is the serial Density bit for bit.
  double TetMass = 0.0;
  std::vector<LagrangianBox> Boxes;
  std::vector<std::size_t> FirstPoint; ///< per box, into Points / 3; one more at the end
  std::vector<std::size_t> FirstTet;   ///< per box; one more at the end (the tet count)
  std::vector<float> Points;           ///< xyz per point, raw positions (see the file comment)

  std::size_t NumberOfTets() const { return this->FirstTet.empty() ? 0 : this->FirstTet.back(); }
  std::size_t NumberOfPoints() const { return this->Points.size() / 3; }

  /// Appends a box and its PointCount() xyz triples.
  void Append(const LagrangianBox& box, const float* xyz);
};

/// Cuts the cells of `block` into boxes of at most `edgeCells` cells per axis (the last
/// box per axis takes the remainder), in block order (x outermost). Throws
/// darksheet::Error when edgeCells < 1.
std::vector<LagrangianBox> CutIntoBoxes(
  const LagrangianGrid& grid, const LagrangianBlock& block, int edgeCells);

/// The boxes of `block` (CutIntoBoxes) with their points, from the block's particles in
/// block order (owned planes, then the ghost plane; see LagrangianBlock.h): xyz per
/// particle, BlockParticleCount(grid, block) of them. Throws darksheet::Error as the
/// serial mesh does (block not an x slab, box size not positive, a grid axis under 2
/// points, Lagrangian neighbours more than a box apart or not finite) and when
/// edgeCells < 1.
LagrangianBoxSet BoxesOfBlock(const float* blockPositions, const LagrangianGrid& grid,
  const LagrangianBlock& block, const double boxSize[3], double particleMass, int edgeCells);

/// The box of tet `tet` of the set (by FirstTet), and the tet's 4 corners, unwrapped
/// (xyz, the serial mesh's float coordinates), in TetCorners order.
std::size_t BoxOfTet(const LagrangianBoxSet& boxes, std::size_t tet);
void TetCornerPositions(const LagrangianBoxSet& boxes, std::size_t tet, float corners[4][3]);

/// m_tet / |V| of the tet, as the serial mesh's Density array has it.
float TetDensity(const LagrangianBoxSet& boxes, std::size_t tet);

/// TetCornerPositions and TetDensity at once, of tet `boxTet` (6 * local cell + split) of
/// box `box`, without the search for the box. The indices are not checked.
float BoxTetCornersAndDensity(
  const LagrangianBoxSet& boxes, std::size_t box, std::size_t boxTet, float corners[4][3]);

/// The least and greatest TetDensity of the set's tets ({+inf, -inf} for a set without
/// tets): the range of the Density array the explicit mesh of the same boxes would have,
/// which ParaView's colour map starts from when the boxes are drawn (the representation
/// has no tets to show it otherwise).
std::array<float, 2> TetDensityRange(
  const LagrangianBoxSet& boxes, const ParallelFor& parallelFor = StdThreadParallelFor);
/// The tets of a set for callers that query many (renderers): the constants of the rule
/// (Lagrangian spacing, density floor) computed once, and the box search skipped for tets
/// walked in order. The same corners and densities as the functions above, bit for bit.
/// Views the set, which must outlive it and not change.
class BoxTetGeometry
{
public:
  explicit BoxTetGeometry(const LagrangianBoxSet& boxes);

  /// The box of tet `tet` (< NumberOfTets, not checked); box `hint` and the one after it
  /// are tried before a search.
  std::size_t BoxOfTet(std::size_t tet, std::size_t hint) const;

  /// The corners of tet `boxTet` of box `box` (indices not checked); returns its density.
  float Tet(std::size_t box, std::size_t boxTet, float corners[4][3]) const;

private:
  const LagrangianBoxSet* Boxes;
  double Spacing[3];
  double Box[3];
  double MinimumVolume;
};

/// Bounds (x0, x1, y0, y1, z0, z1) of every unwrapped corner of box `box`'s cells.
std::array<double, 6> UnwrappedBounds(const LagrangianBoxSet& boxes, std::size_t box);

/// The same corners in up to 8 tighter bounds, for deciding which bricks a box meets. Why:
/// each cell is unwrapped from its own base corner, so a box whose particles straddle the
/// periodic boundary has cells near 0 and cells near the box edge (and past it), and its
/// UnwrappedBounds span the whole box on that axis (about half the boxes of a Zel'dovich
/// 64^3 set cut at edge 8 do). Here, on every axis where UnwrappedBounds spans more than
/// half the box, the cells are parted by whether their base corner lies below or above the
/// box's middle, and each part gets the bounds of its cells' corners. Every corner of every
/// cell lies in the bounds of its part; empty parts are left out. `cellCounts`, when given,
/// receives each part's number of cells (6 tets each: weights for KdBricks, at the part's
/// centre, which for a straddling box the centre of its UnwrappedBounds is not).
std::vector<std::array<double, 6>> UnwrappedPartBounds(const LagrangianBoxSet& boxes,
  std::size_t box, std::vector<std::size_t>* cellCounts = nullptr);

/// A box as bytes (its origin, cells and points) for sending to another rank, and back:
/// AppendSerializedBox adds one box's bytes to `out`; AppendDeserializedBoxes appends every
/// box in `bytes` to `boxes` (whose Grid, BoxSize and TetMass the sender shares). Throws
/// darksheet::Error on bytes that do not parse.
void AppendSerializedBox(const LagrangianBoxSet& boxes, std::size_t box, std::vector<char>& out);
void AppendDeserializedBoxes(const std::vector<char>& bytes, LagrangianBoxSet& boxes);

} // namespace darksheet
