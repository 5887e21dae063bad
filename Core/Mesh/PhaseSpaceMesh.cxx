#include "Core/Mesh/PhaseSpaceMesh.h"

#include "Core/Common/Error.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <sstream>

namespace darksheet
{

namespace
{

// Shifts in {-1, 0, 1}^3 are encoded as one base-3 digit triple.
int ShiftCode(const glm::i8vec3& s)
{
  return (s.x + 1) * 9 + (s.y + 1) * 3 + (s.z + 1);
}

std::uint64_t CopyKey(std::uint32_t particle, const glm::i8vec3& shift)
{
  return static_cast<std::uint64_t>(particle) * 27 + ShiftCode(shift);
}

bool IsZero(const glm::i8vec3& s)
{
  return s.x == 0 && s.y == 0 && s.z == 0;
}

/// The particles at the 8 corners (c = dx + 2 dy + 4 dz) of cube `cell` of a block whose
/// particles fill `planes` x planes: for the whole grid the same indices as
/// grid.Index(i + dx, j + dy, k + dz), without its per-axis modulo divisions (the +1
/// neighbour wraps to 0 at the last plane). A slab's cells never reach its last particle
/// plane, the ghost plane, so in x they never wrap.
std::array<std::size_t, 8> CornerParticles(
  const LagrangianGrid& grid, std::size_t planes, std::size_t cell)
{
  const std::size_t nx = planes, ny = grid.Dims[1], nz = grid.Dims[2];
  const std::size_t i = cell / (ny * nz), j = (cell / nz) % ny, k = cell % nz;
  const std::size_t x[2] = { i, i + 1 < nx ? i + 1 : 0 };
  const std::size_t y[2] = { j, j + 1 < ny ? j + 1 : 0 };
  const std::size_t z[2] = { k, k + 1 < nz ? k + 1 : 0 };
  std::array<std::size_t, 8> particles;
  for (int corner = 0; corner < 8; ++corner)
  {
    particles[corner] = (x[corner & 1] * ny + y[(corner >> 1) & 1]) * nz + z[(corner >> 2) & 1];
  }
  return particles;
}

} // namespace

double SignedTetVolume(const float* a, const float* b, const float* c, const float* d)
{
  double u[3], v[3], w[3];
  for (int i = 0; i < 3; ++i)
  {
    u[i] = static_cast<double>(b[i]) - a[i];
    v[i] = static_cast<double>(c[i]) - a[i];
    w[i] = static_cast<double>(d[i]) - a[i];
  }
  return (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
           u[2] * (v[0] * w[1] - v[1] * w[0])) /
    6.0;
}

PhaseSpaceTessellation::PhaseSpaceTessellation(const glm::vec3* positions,
  const LagrangianGrid& grid, const double boxSize[3], const ParallelFor& parallelFor)
  : PhaseSpaceTessellation(positions, grid, WholeGridBlock(grid), boxSize, parallelFor)
{
}

PhaseSpaceTessellation::PhaseSpaceTessellation(const glm::vec3* positions,
  const LagrangianGrid& grid, const LagrangianBlock& block, const double boxSize[3],
  const ParallelFor& parallelFor)
  : Positions(positions)
  , Grid(grid)
  , Block(block)
  , Particles(BlockParticleCount(grid, block))
  , Cells(BlockCellCount(grid, block))
  , Box{ boxSize[0], boxSize[1], boxSize[2] }
  , Executor(parallelFor)
{
  for (int a = 0; a < 3; ++a)
  {
    if (!(this->Box[a] > 0.0) || grid.Dims[a] < 2)
    {
      throw Error("phase-space mesh: needs a positive box size and at least 2 grid points per "
                  "axis");
    }
  }
  const bool slab = block.CellBegin[1] == 0 && block.CellBegin[2] == 0 &&
    block.CellEnd[1] == grid.Dims[1] && block.CellEnd[2] == grid.Dims[2] &&
    block.CellBegin[0] >= 0 && block.CellEnd[0] <= grid.Dims[0] &&
    block.HasGhostPlane == (!block.Empty() && block.OwnedPlanes() < grid.Dims[0]);
  if (!slab)
  {
    throw Error("phase-space mesh: a block must be an x slab of the Lagrangian grid, with a "
                "ghost plane unless it is the whole grid");
  }
  // Pass 1: which corners of which cubes need a periodic copy. Cubes are independent, so
  // each chunk collects its keys privately and the lists are merged once.
  std::mutex merge;
  const std::size_t cells = this->NumberOfCells();
  const std::size_t planes = this->Block.ParticlePlanes();
  this->Executor(cells,
    [&](std::size_t begin, std::size_t end)
    {
      std::vector<std::uint64_t> keys;
      for (std::size_t cell = begin; cell < end; ++cell)
      {
        const std::array<std::size_t, 8> particles = CornerParticles(this->Grid, planes, cell);
        for (int corner = 1; corner < 8; ++corner)
        {
          const int dx = corner & 1, dy = (corner >> 1) & 1, dz = (corner >> 2) & 1;
          const std::size_t p = particles[corner];
          const glm::i8vec3 shift = this->CornerShift(cell, p, dx, dy, dz);
          if (!IsZero(shift))
          {
            keys.push_back(CopyKey(static_cast<std::uint32_t>(p), shift));
          }
        }
      }
      std::lock_guard<std::mutex> lock(merge);
      this->CopyKeys.insert(this->CopyKeys.end(), keys.begin(), keys.end());
    });
  std::sort(this->CopyKeys.begin(), this->CopyKeys.end());
  this->CopyKeys.erase(
    std::unique(this->CopyKeys.begin(), this->CopyKeys.end()), this->CopyKeys.end());
  if (this->NumberOfParticles() + this->CopyKeys.size() > 0xFFFFFFFFull)
  {
    throw Error("phase-space mesh: more than 2^32 points");
  }
  this->CopySource.reserve(this->CopyKeys.size());
  this->CopyShift.reserve(this->CopyKeys.size());
  for (std::uint64_t key : this->CopyKeys)
  {
    const int code = static_cast<int>(key % 27);
    this->CopySource.push_back(static_cast<std::uint32_t>(key / 27));
    this->CopyShift.emplace_back(code / 9 - 1, (code / 3) % 3 - 1, code % 3 - 1);
  }
}

// The multiple of the box that moves particle `corner` closest to where its Lagrangian
// offset (dx, dy, dz) from the cube's base particle says it should be (PeriodicShift).
glm::i8vec3 PhaseSpaceTessellation::CornerShift(
  std::size_t base, std::size_t corner, int dx, int dy, int dz) const
{
  const int offset[3] = { dx, dy, dz };
  glm::i8vec3 shift(0);
  for (int a = 0; a < 3; ++a)
  {
    const double spacing = offset[a] ? this->Box[a] / this->Grid.Dims[a] : 0.0;
    const double s =
      PeriodicShift(this->Positions[base][a] + spacing, this->Positions[corner][a], this->Box[a]);
    if (s < -1.0 || s > 1.0)
    {
      std::ostringstream msg;
      msg << "phase-space mesh: Lagrangian neighbours " << base << " and " << corner
          << " are more than a box apart; positions are not wrapped into the box";
      throw Error(msg.str());
    }
    shift[a] = static_cast<std::int8_t>(s);
  }
  return shift;
}

std::uint32_t PhaseSpaceTessellation::CopyIndex(
  std::uint32_t particle, const glm::i8vec3& shift) const
{
  const std::uint64_t key = CopyKey(particle, shift);
  const auto it = std::lower_bound(this->CopyKeys.begin(), this->CopyKeys.end(), key);
  return static_cast<std::uint32_t>(this->NumberOfParticles() + (it - this->CopyKeys.begin()));
}

PhaseSpaceTessellation::CellCorners PhaseSpaceTessellation::Corners(std::size_t cell) const
{
  const std::array<std::size_t, 8> particles =
    CornerParticles(this->Grid, this->Block.ParticlePlanes(), cell);
  CellCorners corners;
  corners.Point[0] = static_cast<std::uint32_t>(cell);
  for (int corner = 1; corner < 8; ++corner)
  {
    const int dx = corner & 1, dy = (corner >> 1) & 1, dz = (corner >> 2) & 1;
    const auto p = static_cast<std::uint32_t>(particles[corner]);
    const glm::i8vec3 shift = this->CornerShift(cell, p, dx, dy, dz);
    corners.Point[corner] = IsZero(shift) ? p : this->CopyIndex(p, shift);
  }
  return corners;
}

void PhaseSpaceTessellation::FillPoints(float* xyz) const
{
  const std::size_t n = this->NumberOfParticles();
  this->Executor(n,
    [&](std::size_t begin, std::size_t end)
    {
      for (std::size_t p = begin; p < end; ++p)
      {
        for (int a = 0; a < 3; ++a)
        {
          xyz[3 * p + a] = this->Positions[p][a];
        }
      }
    });
  for (std::size_t c = 0; c < this->CopySource.size(); ++c)
  {
    for (int a = 0; a < 3; ++a)
    {
      xyz[3 * (n + c) + a] = static_cast<float>(
        this->Positions[this->CopySource[c]][a] + this->CopyShift[c][a] * this->Box[a]);
    }
  }
}

void PhaseSpaceTessellation::FillCells(std::uint32_t* connectivity, float* density,
  std::int8_t* parity, double particleMass, const float* masses) const
{
  const std::size_t n = this->NumberOfParticles();
  // The Lagrangian cell of the whole grid, whatever part of it this block is.
  const double cellVolume =
    this->Box[0] * this->Box[1] * this->Box[2] / static_cast<double>(this->Grid.NumberOfPoints());
  const double minimumVolume = MinimumRelativeTetVolume * cellVolume / TetsPerCell;
  auto pointXYZ = [&](std::uint32_t point, float* out)
  {
    const std::uint32_t source = point < n ? point : this->CopySource[point - n];
    for (int a = 0; a < 3; ++a)
    {
      out[a] = point < n ? this->Positions[point][a]
                         : static_cast<float>(this->Positions[source][a] +
                             this->CopyShift[point - n][a] * this->Box[a]);
    }
    return source;
  };
  this->Executor(this->NumberOfCells(),
    [&](std::size_t begin, std::size_t end)
    {
      for (std::size_t cell = begin; cell < end; ++cell)
      {
        // The 8 corners' coordinates and particles once per cube, shared by its 6 tets.
        const CellCorners corners = this->Corners(cell);
        float x[8][3];
        std::uint32_t source[8];
        for (int corner = 0; corner < 8; ++corner)
        {
          source[corner] = pointXYZ(corners.Point[corner], x[corner]);
        }
        for (int s = 0; s < TetsPerCell; ++s)
        {
          const std::size_t tet = TetsPerCell * cell + s;
          const std::array<int, 4>& c = TetCorners[s];
          double mass = 0.0;
          for (int v = 0; v < 4; ++v)
          {
            connectivity[4 * tet + v] = corners.Point[c[v]];
            mass += masses ? masses[source[c[v]]] : particleMass;
          }
          const double volume = SignedTetVolume(x[c[0]], x[c[1]], x[c[2]], x[c[3]]);
          density[tet] = static_cast<float>(
            mass / (4.0 * TetsPerCell) / std::max(std::abs(volume), minimumVolume));
          parity[tet] = volume < 0.0 ? -1 : 1;
        }
      }
    });
}

TetMeshView PhaseSpaceMesh::View() const
{
  return ViewOfArrays(this->Points, this->Connectivity, this->Density);
}

PhaseSpaceMesh BuildPhaseSpaceMesh(
  const ParticleSet& particles, const LagrangianGrid& grid, const ParallelFor& parallelFor)
{
  return BuildPhaseSpaceMesh(particles, grid, WholeGridBlock(grid), parallelFor);
}

PhaseSpaceMesh BuildPhaseSpaceMesh(const ParticleSet& particles, const LagrangianGrid& grid,
  const LagrangianBlock& block, const ParallelFor& parallelFor)
{
  if (particles.Size() != BlockParticleCount(grid, block))
  {
    throw Error("phase-space mesh: particle count does not match the Lagrangian grid");
  }
  const PhaseSpaceTessellation tessellation(
    particles.Positions.data(), grid, block, particles.BoxSize, parallelFor);
  PhaseSpaceMesh mesh;
  mesh.Points.resize(3 * tessellation.NumberOfPoints());
  mesh.Connectivity.resize(4 * tessellation.NumberOfTets());
  mesh.Density.resize(tessellation.NumberOfTets());
  mesh.Parity.resize(tessellation.NumberOfTets());
  tessellation.FillPoints(mesh.Points.data());
  tessellation.FillCells(mesh.Connectivity.data(), mesh.Density.data(), mesh.Parity.data(),
    particles.ParticleMass, particles.Masses.empty() ? nullptr : particles.Masses.data());
  mesh.CopySource = tessellation.GetCopySource();
  return mesh;
}

} // namespace darksheet
