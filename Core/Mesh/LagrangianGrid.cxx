#include "Core/Mesh/LagrangianGrid.h"

#include "Core/Common/Error.h"
#include "Core/Mesh/LagrangianBlock.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace darksheet
{

std::size_t LagrangianGrid::Index(int i, int j, int k) const
{
  auto wrap = [](int v, int n) { return static_cast<std::size_t>(((v % n) + n) % n); };
  return (wrap(i, this->Dims[0]) * this->Dims[1] + wrap(j, this->Dims[1])) * this->Dims[2] +
    wrap(k, this->Dims[2]);
}

namespace
{

// Exact integer cube root, or 0 when `count` is not a perfect cube.
int PerfectCubeRoot(std::size_t count)
{
  auto n = static_cast<long long>(std::llround(std::cbrt(static_cast<double>(count))));
  for (long long c = std::max(1LL, n - 1); c <= n + 1; ++c)
  {
    if (static_cast<std::size_t>(c * c * c) == count)
    {
      return static_cast<int>(c);
    }
  }
  return 0;
}

template <typename T>
void Permute(std::vector<T>& values, const std::vector<std::uint32_t>& order)
{
  if (values.empty())
  {
    return;
  }
  std::vector<T> sorted(values.size());
  for (std::size_t l = 0; l < order.size(); ++l)
  {
    sorted[l] = values[order[l]];
  }
  values.swap(sorted);
}

// "Lagrangian planes 2 .. 3 and ghost plane 0", for messages about one block.
std::string DescribeBlock(const LagrangianBlock& block, int nx)
{
  std::ostringstream text;
  text << "Lagrangian planes " << block.CellBegin[0] << " .. " << block.CellEnd[0] - 1;
  if (block.HasGhostPlane)
  {
    text << " and ghost plane " << block.CellEnd[0] % nx;
  }
  return text.str();
}

} // namespace

LagrangianGrid ChooseLagrangianGrid(const std::vector<std::uint64_t>& ids,
  const std::array<int, 3>& requestedDims, const std::string& sourceName)
{
  const std::uint64_t smallest = ids.empty() ? 0 : *std::min_element(ids.begin(), ids.end());
  return ChooseLagrangianGrid(ids.size(), smallest, requestedDims, sourceName);
}

LagrangianGrid ChooseLagrangianGrid(std::uint64_t count, std::uint64_t smallestId,
  const std::array<int, 3>& requestedDims, const std::string& sourceName)
{
  if (count == 0)
  {
    throw Error(sourceName + ": no particles, so no Lagrangian grid");
  }
  LagrangianGrid grid;
  const bool automatic = requestedDims[0] == 0 && requestedDims[1] == 0 && requestedDims[2] == 0;
  if (automatic)
  {
    const int n = PerfectCubeRoot(count);
    if (n == 0)
    {
      std::ostringstream msg;
      msg << sourceName << ": " << count
          << " particles is not a perfect cube n^3; set the Lagrangian grid dimensions "
             "explicitly";
      throw Error(msg.str());
    }
    grid.Dims = { n, n, n };
  }
  else
  {
    const std::size_t product = static_cast<std::size_t>(std::max(requestedDims[0], 0)) *
      static_cast<std::size_t>(std::max(requestedDims[1], 0)) *
      static_cast<std::size_t>(std::max(requestedDims[2], 0));
    if (product != count)
    {
      std::ostringstream msg;
      msg << sourceName << ": Lagrangian grid " << requestedDims[0] << " x " << requestedDims[1]
          << " x " << requestedDims[2] << " has " << product << " points but the snapshot has "
          << count << " particles";
      throw Error(msg.str());
    }
    grid.Dims = requestedDims;
  }
  if (grid.NumberOfPoints() > 0xFFFFFFFFull)
  {
    throw Error(sourceName + ": more than 2^32 particles are not supported by one mesh");
  }
  grid.IdOffset = smallestId;
  return grid;
}

std::uint64_t LagrangianIndexOfId(
  std::uint64_t id, const LagrangianGrid& grid, const std::string& sourceName)
{
  const std::size_t count = grid.NumberOfPoints();
  const std::uint64_t index = id - grid.IdOffset; // wraps to a huge value below the offset
  if (id < grid.IdOffset || index >= count)
  {
    std::ostringstream msg;
    msg << sourceName << ": particle ID " << id << " lies outside the Lagrangian grid "
        << grid.Dims[0] << "^3 (IDs " << grid.IdOffset << " .. " << grid.IdOffset + count - 1
        << " expected); IDs have gaps or the grid is wrong";
    throw Error(msg.str());
  }
  return index;
}

void CheckFinitePositions(const ParticleSet& particles, const std::string& sourceName)
{
  for (std::size_t p = 0; p < particles.Size(); ++p)
  {
    const glm::vec3& x = particles.Positions[p];
    if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z))
    {
      std::ostringstream msg;
      msg << sourceName << ": particle ID " << particles.IDs[p] << " has a non-finite position";
      throw Error(msg.str());
    }
  }
}

std::vector<std::uint32_t> BlockOrder(const std::vector<std::uint64_t>& ids,
  const LagrangianGrid& grid, const LagrangianBlock& block, const std::string& sourceName)
{
  const std::size_t count = BlockParticleCount(grid, block);
  const bool whole = IsWholeGrid(grid, block);
  constexpr std::uint32_t unset = 0xFFFFFFFFu;
  std::vector<std::uint32_t> order(count, unset);
  for (std::size_t p = 0; p < ids.size(); ++p)
  {
    const std::uint64_t index = LagrangianIndexOfId(ids[p], grid, sourceName);
    // The whole grid's local index is the Lagrangian index: skip the divisions there.
    const std::size_t local = whole ? index : BlockLocalIndex(grid, block, index);
    if (local >= count)
    {
      // Only a routing fault gives a piece a particle of another block.
      std::ostringstream msg;
      msg << sourceName << ": particle ID " << ids[p] << " does not belong to "
          << DescribeBlock(block, grid.Dims[0]);
      throw Error(msg.str());
    }
    if (order[local] != unset)
    {
      std::ostringstream msg;
      msg << sourceName << ": duplicate particle ID " << ids[p];
      throw Error(msg.str());
    }
    order[local] = static_cast<std::uint32_t>(p);
  }
  if (ids.size() != count)
  {
    // No duplicates, all in the block, too few: name the first hole.
    const auto hole = std::find(order.begin(), order.end(), unset) - order.begin();
    std::ostringstream msg;
    msg << sourceName << ": particle count does not match the Lagrangian grid";
    if (!whole)
    {
      msg << " (" << DescribeBlock(block, grid.Dims[0]) << " have " << ids.size() << " of "
          << count << " particles)";
    }
    msg << "; particle ID " << grid.IdOffset + BlockLagrangianIndex(grid, block, hole)
        << " is missing";
    throw Error(msg.str());
  }
  // count IDs, all in the block, no duplicates: by pigeonhole every slot is filled.
  return order;
}

std::vector<std::uint32_t> LagrangianOrder(
  const std::vector<std::uint64_t>& ids, const LagrangianGrid& grid, const std::string& sourceName)
{
  return BlockOrder(ids, grid, WholeGridBlock(grid), sourceName);
}

void SortIntoBlockOrder(ParticleSet& particles, const LagrangianGrid& grid,
  const LagrangianBlock& block, const std::string& sourceName)
{
  const std::size_t n = particles.Size();
  if (particles.IDs.size() != n ||
    (!particles.Velocities.empty() && particles.Velocities.size() != n) ||
    (!particles.Masses.empty() && particles.Masses.size() != n))
  {
    throw Error(sourceName + ": positions, velocities, IDs and masses differ in count");
  }
  const std::vector<std::uint32_t> order = BlockOrder(particles.IDs, grid, block, sourceName);
  Permute(particles.Positions, order);
  Permute(particles.Velocities, order);
  Permute(particles.Masses, order);
  // In block order the IDs are offset + Lagrangian index by construction (that is what
  // `order` means), so they need no gather.
  const bool whole = IsWholeGrid(grid, block);
  for (std::size_t l = 0; l < n; ++l)
  {
    particles.IDs[l] = grid.IdOffset + (whole ? l : BlockLagrangianIndex(grid, block, l));
  }
}

LagrangianGrid SortIntoLagrangianOrder(
  ParticleSet& particles, const std::array<int, 3>& requestedDims, const std::string& sourceName)
{
  const std::size_t n = particles.Size();
  if (particles.IDs.size() != n ||
    (!particles.Velocities.empty() && particles.Velocities.size() != n) ||
    (!particles.Masses.empty() && particles.Masses.size() != n))
  {
    throw Error(sourceName + ": positions, velocities, IDs and masses differ in count");
  }
  CheckFinitePositions(particles, sourceName);
  const LagrangianGrid grid = ChooseLagrangianGrid(particles.IDs, requestedDims, sourceName);
  SortIntoBlockOrder(particles, grid, WholeGridBlock(grid), sourceName);
  return grid;
}

} // namespace darksheet
