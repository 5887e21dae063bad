#include "Core/Mesh/LodCell.h"

#include "Core/Mesh/PhaseSpaceMesh.h"

#include <algorithm>
#include <cmath>

namespace darksheet
{

glm::dvec3 UnwrapLodCorner(const glm::dvec3& base, glm::dvec3 x, int corner, int stride,
  const int dims[3], const double box[3])
{
  for (int a = 0; a < 3; ++a)
  {
    const int d = ((corner >> a) & 1) * stride;
    // The expected coordinate in the shader's arithmetic: d * box / dims, not d * spacing.
    const double expected = base[a] + d * box[a] / dims[a];
    const double shift = std::round((expected - x[a]) / box[a]);
    if (shift != 0.0)
    {
      x[a] = static_cast<double>(static_cast<float>(x[a] + shift * box[a]));
    }
  }
  return x;
}

double LodMinimumTetVolume(const int dims[3], const double box[3])
{
  const double cells = static_cast<double>(dims[0]) * dims[1] * dims[2];
  const double cellVolume = box[0] * box[1] * box[2] / cells;
  return MinimumRelativeTetVolume * cellVolume / TetsPerCell;
}

float LodTetDensity(const glm::dvec3 corners[8], int split, int level, double tetMass,
  double minimumTetVolume)
{
  const auto& tet = TetCorners[split];
  const glm::dvec3 u = corners[tet[1]] - corners[tet[0]];
  const glm::dvec3 w1 = corners[tet[2]] - corners[tet[0]];
  const glm::dvec3 w2 = corners[tet[3]] - corners[tet[0]];
  const double volume = (u.x * (w1.y * w2.z - w1.z * w2.y) - u.y * (w1.x * w2.z - w1.z * w2.x) +
                          u.z * (w1.x * w2.y - w1.y * w2.x)) /
    6.0;
  const int stride = 1 << level;
  const double levelMass = static_cast<double>(stride) * stride * stride;
  return static_cast<float>(
    tetMass * levelMass / std::max(std::abs(volume), minimumTetVolume * levelMass));
}

} // namespace darksheet
