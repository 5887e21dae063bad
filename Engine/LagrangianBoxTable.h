// DarkSheet GL engine: what the engine keeps on the host of a set of Lagrangian boxes
// (PhaseSpaceGLEngine::SetLagrangianBoxes, Core/Mesh/LagrangianBoxes.h). Per box: its cells,
// its first point and first tet, and the bounds of its cells' unwrapped corners, so that
// each tile's draw list holds only the boxes that may touch it and the scene's depth range
// is known. The points themselves live only in the GPU's position buffers. No GL.
#pragma once

#include "Core/Mesh/LagrangianBoxes.h"

#include <glm/vec3.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace darksheet
{

struct BoxTableEntry
{
  std::array<int, 3> CellOrigin{ 0, 0, 0 };
  std::array<int, 3> Cells{ 0, 0, 0 };
  std::uint64_t FirstPoint = 0;
  std::uint64_t FirstTet = 0;
  glm::dvec3 Lo{ 0.0 }, Hi{ 0.0 }; ///< AABB of the unwrapped corners of the box's cells
};

struct BoxTable
{
  std::vector<BoxTableEntry> Boxes;
  glm::dvec3 Lo{ 0.0 }, Hi{ 0.0 }; ///< of every box (0 when there is none)
  std::uint64_t Points = 0;
  std::uint64_t Tets = 0;
};

/// Checks the set's layout (each box's cells inside the grid, origins in [0, n), FirstPoint
/// and FirstTet the running sums of the boxes' point and tet counts, Points of that many
/// xyz triples, a positive box size and tet mass) and builds its table. Throws
/// darksheet::Error naming the first fault (and the box).
BoxTable MakeBoxTable(const LagrangianBoxSet& boxes);

} // namespace darksheet
