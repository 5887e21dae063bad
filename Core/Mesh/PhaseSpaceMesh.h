// DarkSheet core: the Lagrangian tessellation of the dark-matter sheet.
//
// Every Lagrangian grid cube (i, j, k) -> (i+1, j+1, k+1) is split into 6 tetrahedra
// around its main diagonal (the Freudenthal / Kuhn split): one tet per ordering of the
// three axes, vertices corner 0, 0 + e_a, 0 + e_a + e_b, corner 7. The split is the same
// in every cube, so neighbouring cubes share faces and the unperturbed grid is tiled
// exactly once. Vertex order is chosen so that every tet of the unperturbed grid has
// positive signed volume (VTK's convention: the normal of face 0-1-2 by the right-hand
// rule points to vertex 3). After shell crossing the signed volume of a tet flips sign:
// that sign is the stream parity.
//
// Periodic boundaries: a cube's corners are unwrapped relative to its base corner 0
// (each corner is moved by a multiple of the box to lie closest to where the Lagrangian
// offset says it should be), so every tet is geometrically whole. A corner moved that way
// becomes a "periodic copy": an extra point after the n^3 particle points.
//
// Point order (what a GPU needs to rebuild the mesh from the points alone): points
// 0 .. n^3-1 are the particles in Lagrangian order, index = (i * ny + j) * nz + k; then
// the periodic copies, copy c being particle CopySource[c] shifted by CopyShift[c] * box.
// Tet t = 6 * cellIndex + s, with cellIndex the Lagrangian index of its base corner and s
// the split number in TetCorners.
//
// A block of the grid (LagrangianBlock.h: an x slab and its ghost plane, for one piece of
// a distributed mesh) is tessellated the same way: its particles in block order, then the
// periodic copies; only the cells of its owned planes, with the cell and tet numbering of
// the block's local indices. The ghost plane takes the place of the neighbouring plane, so
// every corner is unwrapped by the same rule, with the same float coordinates, as in the
// mesh of the whole grid (the last slab's ghost plane is plane 0, which the rule moves by
// one box in x). The whole grid is the block without a ghost plane: the serial mesh.
#pragma once

#include "Core/Common/Parallel.h"
#include "Core/Mesh/LagrangianBlock.h"
#include "Core/Mesh/LagrangianGrid.h"
#include "Core/Mesh/TetMeshView.h"

#include <glm/gtc/type_precision.hpp>
#include <glm/vec3.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace darksheet
{

constexpr int TetsPerCell = 6;

/// Corner numbers (dx + 2 dy + 4 dz) of the 6 tets of a cube, positively oriented.
constexpr std::array<std::array<int, 4>, TetsPerCell> TetCorners{ {
  { 0, 1, 3, 7 }, // axes x, y, z
  { 0, 5, 1, 7 }, // x, z, y (odd permutation: middle vertices swapped)
  { 0, 3, 2, 7 }, // y, x, z (odd)
  { 0, 2, 6, 7 }, // y, z, x
  { 0, 4, 5, 7 }, // z, x, y
  { 0, 6, 4, 7 }, // z, y, x (odd)
} };

/// A tet's volume below this fraction of the Lagrangian cell volume / 6 is floored there,
/// so degenerate (exactly flat) tets get a large but finite density.
constexpr double MinimumRelativeTetVolume = 1e-12;

class PhaseSpaceTessellation
{
public:
  /// Plans the mesh: finds the periodic copies. `positions` are in Lagrangian order, in
  /// [0, box). Throws darksheet::Error when a cube spans more than half the box.
  PhaseSpaceTessellation(const glm::vec3* positions, const LagrangianGrid& grid,
    const double boxSize[3], const ParallelFor& parallelFor = StdThreadParallelFor);

  /// Plans the mesh of one block: `positions` are the block's particles in block order
  /// (BlockParticleCount of them). Only x slabs (all j, k) are supported; anything else
  /// throws darksheet::Error.
  PhaseSpaceTessellation(const glm::vec3* positions, const LagrangianGrid& grid,
    const LagrangianBlock& block, const double boxSize[3],
    const ParallelFor& parallelFor = StdThreadParallelFor);

  /// The block's particles (owned planes and ghost plane): the first points.
  std::size_t NumberOfParticles() const { return this->Particles; }
  std::size_t NumberOfPoints() const { return this->NumberOfParticles() + this->CopySource.size(); }
  std::size_t NumberOfCells() const { return this->Cells; }
  std::size_t NumberOfTets() const { return TetsPerCell * this->NumberOfCells(); }
  const LagrangianBlock& GetBlock() const { return this->Block; }
  const std::vector<std::uint32_t>& GetCopySource() const { return this->CopySource; }
  const std::vector<glm::i8vec3>& GetCopyShift() const { return this->CopyShift; }

  /// Writes NumberOfPoints() xyz triples: the particles, then the periodic copies.
  void FillPoints(float* xyz) const;

  /// Writes 4 point indices, the density m_tet / |V| and the parity sign(V) per tet.
  /// The tet mass is particleMass / 6, or, with per-particle `masses` (may be null), the
  /// mean of its 4 vertex masses / 6: each particle is a vertex of exactly 24 tets, so the
  /// mesh carries the particles' total mass either way.
  void FillCells(std::uint32_t* connectivity, float* density, std::int8_t* parity,
    double particleMass, const float* masses) const;

private:
  struct CellCorners
  {
    std::array<std::uint32_t, 8> Point; // point index of each corner (particle or copy)
  };
  CellCorners Corners(std::size_t cell) const;
  glm::i8vec3 CornerShift(std::size_t base, std::size_t corner, int dx, int dy, int dz) const;
  std::uint32_t CopyIndex(std::uint32_t particle, const glm::i8vec3& shift) const;

  const glm::vec3* Positions;
  LagrangianGrid Grid;
  LagrangianBlock Block;
  std::size_t Particles = 0;
  std::size_t Cells = 0;
  double Box[3];
  ParallelFor Executor;
  std::vector<std::uint64_t> CopyKeys; // sorted: particle * 27 + shift code
  std::vector<std::uint32_t> CopySource;
  std::vector<glm::i8vec3> CopyShift;
};

/// A self-contained mesh (core tests, the headless renderer): points, 4 indices per tet,
/// density and parity per tet.
struct PhaseSpaceMesh
{
  std::vector<float> Points;
  std::vector<std::uint32_t> Connectivity;
  std::vector<float> Density;
  std::vector<std::int8_t> Parity;
  std::vector<std::uint32_t> CopySource;

  TetMeshView View() const;
};

/// Tessellates particles already in Lagrangian order (see SortIntoLagrangianOrder).
PhaseSpaceMesh BuildPhaseSpaceMesh(const ParticleSet& particles, const LagrangianGrid& grid,
  const ParallelFor& parallelFor = StdThreadParallelFor);

/// Tessellates one block's particles, already in block order (see SortIntoBlockOrder).
PhaseSpaceMesh BuildPhaseSpaceMesh(const ParticleSet& particles, const LagrangianGrid& grid,
  const LagrangianBlock& block, const ParallelFor& parallelFor = StdThreadParallelFor);

/// Signed volume of the tet (a, b, c, d): det[b - a, c - a, d - a] / 6, in double.
double SignedTetVolume(const float* a, const float* b, const float* c, const float* d);

} // namespace darksheet
