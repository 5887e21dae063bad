// DarkSheet core: from particle IDs to positions on the Lagrangian (initial) grid.
//
// Particles of an N-body run start on a regular grid; the ID encodes the grid position.
// The default rule is N-GenIC's (verified on real GADGET-4 output, see
// Testing/Data/gadget4-n32/README.md):  ID - offset = (i * ny + j) * nz + k,
// i along x, k along z (fastest). The offset (1 for N-GenIC) is detected as the smallest ID.
#pragma once

#include "Core/IO/ParticleSet.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace darksheet
{

struct LagrangianBlock;

struct LagrangianGrid
{
  std::array<int, 3> Dims{ 0, 0, 0 };
  std::uint64_t IdOffset = 0;

  std::size_t NumberOfPoints() const
  {
    return static_cast<std::size_t>(this->Dims[0]) * this->Dims[1] * this->Dims[2];
  }
  /// Lagrangian index of grid point (i, j, k); indices are taken periodically.
  std::size_t Index(int i, int j, int k) const;
};

/// The periodic unwrapping rule of every tessellation (the CPU mesh, the GPU's tets, the
/// level-of-detail bounds): the whole boxes to add to coordinate `x` of a cell's corner to
/// bring it nearest `expected`, where its Lagrangian offset from the cell's base corner
/// puts it: round((expected - x) / box). Comparing with the expected offset rather than
/// with the base alone keeps this right for strongly sheared cells, as long as no edge is
/// stretched by more than half the box. Within 0.49 box the quotient rounds to 0 for
/// certain, so the division is skipped (the same result bit for bit).
inline double PeriodicShift(double expected, double x, double box)
{
  const double difference = expected - x;
  return std::abs(difference) < 0.49 * box ? 0.0 : std::round(difference / box);
}

/// Chooses the grid for a set of IDs: `requestedDims` all zero means "the count must be a
/// perfect cube n^3"; otherwise their product must equal the count. Throws darksheet::Error
/// naming `sourceName` when the count does not fit.
LagrangianGrid ChooseLagrangianGrid(const std::vector<std::uint64_t>& ids,
  const std::array<int, 3>& requestedDims, const std::string& sourceName);

/// The same from the particle count and the smallest ID alone, which is what the pieces of
/// a distributed read agree on (a sum and a minimum over all of them).
LagrangianGrid ChooseLagrangianGrid(std::uint64_t count, std::uint64_t smallestId,
  const std::array<int, 3>& requestedDims, const std::string& sourceName);

/// The Lagrangian index ID - offset of `id`. Throws darksheet::Error naming `sourceName`
/// when it lies outside the grid (IDs with gaps, or the wrong grid).
std::uint64_t LagrangianIndexOfId(
  std::uint64_t id, const LagrangianGrid& grid, const std::string& sourceName);

/// Throws darksheet::Error naming `sourceName` and the particle's ID at the first
/// non-finite position.
void CheckFinitePositions(const ParticleSet& particles, const std::string& sourceName);

/// Returns `order` with order[localIndex] = index of that particle in `ids`, localIndex
/// being the particle's place in `block` (see LagrangianBlock.h). Throws darksheet::Error
/// naming `sourceName` on IDs outside the grid or the block, duplicate IDs and missing
/// IDs, quoting the first offending ID.
std::vector<std::uint32_t> BlockOrder(const std::vector<std::uint64_t>& ids,
  const LagrangianGrid& grid, const LagrangianBlock& block, const std::string& sourceName);

/// BlockOrder of the whole grid: order[lagrangianIndex] = index of that particle in `ids`.
std::vector<std::uint32_t> LagrangianOrder(
  const std::vector<std::uint64_t>& ids, const LagrangianGrid& grid, const std::string& sourceName);

/// Puts the particles of one block into block order in place (positions, velocities, IDs
/// and masses permuted together); they must be exactly the block's particles.
void SortIntoBlockOrder(ParticleSet& particles, const LagrangianGrid& grid,
  const LagrangianBlock& block, const std::string& sourceName);

/// Puts a particle set into Lagrangian order in place (positions, velocities, IDs and
/// masses permuted together) and returns the grid. Also rejects non-finite positions.
/// This is the one-block case: CheckFinitePositions, ChooseLagrangianGrid and
/// SortIntoBlockOrder of the whole grid.
LagrangianGrid SortIntoLagrangianOrder(
  ParticleSet& particles, const std::array<int, 3>& requestedDims, const std::string& sourceName);

} // namespace darksheet
