#include "Core/Mesh/LagrangianBlock.h"

#include "Core/Common/Error.h"

#include <sstream>

namespace darksheet
{

namespace
{

// First plane of slab `piece`: floor(piece * nx / pieces), in 64 bits.
int SlabBegin(int piece, int nx, int pieces)
{
  return static_cast<int>(static_cast<std::int64_t>(piece) * nx / pieces);
}

std::size_t PlaneSize(const LagrangianGrid& grid)
{
  return static_cast<std::size_t>(grid.Dims[1]) * static_cast<std::size_t>(grid.Dims[2]);
}

} // namespace

LagrangianBlock WholeGridBlock(const LagrangianGrid& grid)
{
  LagrangianBlock block;
  block.CellEnd = grid.Dims;
  return block;
}

bool IsWholeGrid(const LagrangianGrid& grid, const LagrangianBlock& block)
{
  return !block.HasGhostPlane && block.CellBegin[0] == 0 && block.CellEnd[0] == grid.Dims[0];
}

LagrangianBlock SlabOfPiece(const LagrangianGrid& grid, int piece, int pieces)
{
  if (pieces < 1 || piece < 0 || piece >= pieces)
  {
    std::ostringstream msg;
    msg << "Lagrangian block: piece " << piece << " of " << pieces << " does not exist";
    throw Error(msg.str());
  }
  const int nx = grid.Dims[0];
  LagrangianBlock block = WholeGridBlock(grid);
  block.CellBegin[0] = SlabBegin(piece, nx, pieces);
  block.CellEnd[0] = SlabBegin(piece + 1, nx, pieces);
  // A slab short of the whole grid closes its last cells with the next slab's first plane.
  block.HasGhostPlane = !block.Empty() && block.OwnedPlanes() < nx;
  return block;
}

int SlabOwner(int plane, int nx, int pieces)
{
  // The largest r with floor(r * nx / P) <= plane, i.e. r * nx < (plane + 1) * P.
  return static_cast<int>((static_cast<std::int64_t>(plane + 1) * pieces - 1) / nx);
}

PlaneDestinations DestinationsOfPlane(int plane, int nx, int pieces)
{
  PlaneDestinations destinations;
  destinations.Owner = SlabOwner(plane, nx, pieces);
  if (SlabBegin(destinations.Owner, nx, pieces) == plane)
  {
    const int previous = SlabOwner((plane + nx - 1) % nx, nx, pieces);
    destinations.GhostOwner = previous == destinations.Owner ? -1 : previous;
  }
  return destinations;
}

ParticleSet WithoutParticles(ParticleSet& particles)
{
  // Moves the per-particle arrays aside for the copy, so that whatever metadata the set
  // carries comes along and no particle is copied.
  std::vector<glm::vec3> positions, velocities;
  std::vector<std::uint64_t> ids;
  std::vector<float> masses;
  positions.swap(particles.Positions);
  velocities.swap(particles.Velocities);
  ids.swap(particles.IDs);
  masses.swap(particles.Masses);
  ParticleSet empty = particles;
  positions.swap(particles.Positions);
  velocities.swap(particles.Velocities);
  ids.swap(particles.IDs);
  masses.swap(particles.Masses);
  return empty;
}

ParticleSet ParticlesOfPiece(ParticleSet& all, const LagrangianGrid& grid, int piece, int pieces,
  const std::string& sourceName)
{
  ParticleSet mine = WithoutParticles(all);
  const std::size_t plane = PlaneSize(grid);
  const bool withVelocities = !all.Velocities.empty(), withMasses = !all.Masses.empty();
  for (std::size_t p = 0; p < all.Size(); ++p)
  {
    const auto i = static_cast<int>(LagrangianIndexOfId(all.IDs[p], grid, sourceName) / plane);
    const PlaneDestinations to = DestinationsOfPlane(i, grid.Dims[0], pieces);
    if (to.Owner == piece || to.GhostOwner == piece)
    {
      mine.Positions.push_back(all.Positions[p]);
      mine.IDs.push_back(all.IDs[p]);
      if (withVelocities)
      {
        mine.Velocities.push_back(all.Velocities[p]);
      }
      if (withMasses)
      {
        mine.Masses.push_back(all.Masses[p]);
      }
    }
  }
  return mine;
}

std::size_t BlockParticleCount(const LagrangianGrid& grid, const LagrangianBlock& block)
{
  return block.Empty() ? 0 : static_cast<std::size_t>(block.ParticlePlanes()) * PlaneSize(grid);
}

std::size_t BlockCellCount(const LagrangianGrid& grid, const LagrangianBlock& block)
{
  return block.Empty() ? 0 : static_cast<std::size_t>(block.OwnedPlanes()) * PlaneSize(grid);
}

std::size_t BlockLocalIndex(
  const LagrangianGrid& grid, const LagrangianBlock& block, std::uint64_t lagrangianIndex)
{
  const std::size_t plane = PlaneSize(grid);
  const auto nx = static_cast<std::uint64_t>(grid.Dims[0]);
  const std::uint64_t i = lagrangianIndex / plane;
  const std::uint64_t local = (i + nx - static_cast<std::uint64_t>(block.CellBegin[0])) % nx;
  if (i >= nx || block.Empty() || local >= static_cast<std::uint64_t>(block.ParticlePlanes()))
  {
    return BlockParticleCount(grid, block);
  }
  return static_cast<std::size_t>(local * plane + lagrangianIndex % plane);
}

std::uint64_t BlockLagrangianIndex(
  const LagrangianGrid& grid, const LagrangianBlock& block, std::size_t local)
{
  const std::size_t plane = PlaneSize(grid);
  const std::uint64_t i = (block.CellBegin[0] + local / plane) % grid.Dims[0];
  return i * plane + local % plane;
}

} // namespace darksheet
