// DarkSheet core: the Lagrangian block a piece of a distributed mesh owns.
//
// With P pieces (MPI ranks) the Lagrangian grid is cut into slabs of its x index i:
// piece r owns the cells with i in [floor(r * nx / P), floor((r + 1) * nx / P)) and every
// j, k. A piece may own no cell (P > nx): it is empty but valid. The cells of a slab's
// last plane need the particles of the next plane (i1 mod nx), the "ghost plane", which
// belongs to the next slab; a block that covers the whole grid has none (its last plane's
// neighbour is its own plane 0, as in the serial mesh).
//
// A block's particles (its "points" before the periodic copies) are its owned planes
// i0 .. i1-1, then the ghost plane, in Lagrangian order within the block:
//   local index = (((i - i0) mod nx) * ny + j) * nz + k.
// For the whole grid (P = 1) this is the Lagrangian index itself, so the serial mesh is
// the one-block case of the block mesh.
#pragma once

#include "Core/Mesh/LagrangianGrid.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace darksheet
{

struct LagrangianBlock
{
  /// The cells owned, half-open per axis: [CellBegin[a], CellEnd[a]).
  std::array<int, 3> CellBegin{ 0, 0, 0 };
  std::array<int, 3> CellEnd{ 0, 0, 0 };
  /// True when the block needs plane CellEnd[0] mod nx of another block.
  bool HasGhostPlane = false;

  int OwnedPlanes() const { return this->CellEnd[0] - this->CellBegin[0]; }
  int ParticlePlanes() const { return this->OwnedPlanes() + (this->HasGhostPlane ? 1 : 0); }
  bool Empty() const { return this->OwnedPlanes() <= 0; }
};

/// The block of the whole grid: every cell, no ghost plane.
LagrangianBlock WholeGridBlock(const LagrangianGrid& grid);

/// True for the whole grid's block, whose local indices are the Lagrangian indices. (A slab
/// can hold as many particles, e.g. one plane and its ghost plane of a 2-plane grid.)
bool IsWholeGrid(const LagrangianGrid& grid, const LagrangianBlock& block);

/// The x slab that piece `piece` of `pieces` owns (see the file comment). The whole grid
/// when pieces == 1. Throws darksheet::Error when piece is not in [0, pieces).
LagrangianBlock SlabOfPiece(const LagrangianGrid& grid, int piece, int pieces);

/// The piece whose slab holds Lagrangian plane `plane` (0 <= plane < nx).
int SlabOwner(int plane, int nx, int pieces);

/// Where the particles of one Lagrangian plane go: to the piece owning it, and, when the
/// plane is the first of its owner's slab, to the piece owning the plane before it
/// (periodically), as that piece's ghost plane. GhostOwner is -1 when there is none,
/// also when it would be the owner itself (one piece holds the whole grid).
struct PlaneDestinations
{
  int Owner = 0;
  int GhostOwner = -1;
};
PlaneDestinations DestinationsOfPlane(int plane, int nx, int pieces);

/// The particles of `all` that piece `piece` of `pieces` needs (its owned planes and its
/// ghost plane), in the order of `all`, with its metadata (box, masses, cosmology...). This
/// is what the routing of a distributed read delivers to the piece, for a piece that has
/// all particles at hand (one process making several pieces). Throws darksheet::Error
/// naming `sourceName` on an ID outside the grid.
ParticleSet ParticlesOfPiece(ParticleSet& all, const LagrangianGrid& grid, int piece, int pieces,
  const std::string& sourceName);

/// A particle set with the metadata of `particles` and no particles.
ParticleSet WithoutParticles(ParticleSet& particles);

/// Number of particles of the block (owned planes and ghost plane), and of cells.
std::size_t BlockParticleCount(const LagrangianGrid& grid, const LagrangianBlock& block);
std::size_t BlockCellCount(const LagrangianGrid& grid, const LagrangianBlock& block);

/// Local index (see the file comment) of the particle with Lagrangian index
/// `lagrangianIndex`, or BlockParticleCount() when the particle is not in the block.
std::size_t BlockLocalIndex(
  const LagrangianGrid& grid, const LagrangianBlock& block, std::uint64_t lagrangianIndex);

/// The Lagrangian index of the block's particle `local` (the inverse of BlockLocalIndex).
std::uint64_t BlockLagrangianIndex(
  const LagrangianGrid& grid, const LagrangianBlock& block, std::size_t local);

} // namespace darksheet
