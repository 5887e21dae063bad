// DarkSheet core: the coarse cell of the level of detail (LagrangianLod.h), as one rule for
// every caller: the grid's LOD mesh (Rendering/PhaseSpaceLodMesh.h), the box set's
// (BoxLod.h), and the CPU twin of Engine/shaders/tetsetup.glsl (CellCorner, the tet
// density).
//
// A coarse cell of stride s = 2^l has the grid points base + s (dx, dy, dz) as corners.
// Corner c is unwrapped next to the base particle: each axis moved by whole boxes to lie
// nearest base + s d box / dims (round half away from zero, as the shader's RoundHalfAway),
// a moved coordinate rounded to float as the CPU mesh's periodic copies are. Its 6 tets are
// TetCorners of those corners; each carries 8^l times the tet mass, its density
// 8^l m_tet / max(|V|, 8^l minimum volume) so that a coarse cell holds exactly the mass of
// the 8^l fine cells it replaces.
#pragma once

#include <glm/vec3.hpp>

namespace darksheet
{

/// Particle `x` (as read) as corner `corner` (dx + 2 dy + 4 dz) of a coarse cell of
/// stride `stride` whose base particle is `base`.
glm::dvec3 UnwrapLodCorner(const glm::dvec3& base, glm::dvec3 x, int corner, int stride,
  const int dims[3], const double box[3]);

/// The density floor of a full-resolution tet of the grid: MinimumRelativeTetVolume of a
/// Lagrangian cell (box volume / particles) over 6.
double LodMinimumTetVolume(const int dims[3], const double box[3]);

/// Density of tet `split` (TetCorners) of a coarse cell of level `level` with unwrapped
/// corners `corners` (by dx + 2 dy + 4 dz), from the full-resolution tet mass and floor.
float LodTetDensity(const glm::dvec3 corners[8], int split, int level, double tetMass,
  double minimumTetVolume);

} // namespace darksheet
