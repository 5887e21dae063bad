// DarkSheet Rendering: see PhaseSpaceLodMesh.h.
#include "PhaseSpaceLodMesh.h"

#include "Core/Mesh/PhaseSpaceMesh.h"

#include <glm/vec3.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace darksheet
{
namespace
{

glm::dvec3 Position(const LodGrid& grid, std::size_t particle)
{
  const float* p = grid.Positions + 3 * particle;
  return glm::dvec3(p[0], p[1], p[2]);
}

std::size_t ParticleIndex(const LodGrid& grid, const int ijk[3])
{
  return (static_cast<std::size_t>(ijk[0]) * grid.Dims[1] + ijk[1]) * grid.Dims[2] + ijk[2];
}

/// The 8 corners of the cell at `ijk` and stride `stride`, unwrapped next to corner 0.
void CellCorners(const LodGrid& grid, const int ijk[3], int stride, glm::dvec3 corners[8])
{
  corners[0] = Position(grid, ParticleIndex(grid, ijk));
  for (int c = 1; c < 8; ++c)
  {
    const int d[3] = { (c & 1) * stride, ((c >> 1) & 1) * stride, ((c >> 2) & 1) * stride };
    int q[3];
    for (int a = 0; a < 3; ++a)
    {
      q[a] = (ijk[a] + d[a]) % grid.Dims[a];
    }
    glm::dvec3 x = Position(grid, ParticleIndex(grid, q));
    for (int a = 0; a < 3; ++a)
    {
      const double expected = corners[0][a] + d[a] * grid.Box[a] / grid.Dims[a];
      const double shift = std::round((expected - x[a]) / grid.Box[a]);
      if (shift != 0.0)
      {
        x[a] = static_cast<double>(static_cast<float>(x[a] + shift * grid.Box[a]));
      }
    }
    corners[c] = x;
  }
}

} // namespace

TetMeshView LodMesh::View() const
{
  return ViewOfArrays(this->Points, this->Connectivity, this->Density);
}

LodMesh BuildLodMesh(
  const LodGrid& grid, const LodTree& tree, const std::vector<LodDrawItem>& items)
{
  const double cells = static_cast<double>(grid.Dims[0]) * grid.Dims[1] * grid.Dims[2];
  const double cellVolume = grid.Box[0] * grid.Box[1] * grid.Box[2] / cells;
  const double minimumVolume = MinimumRelativeTetVolume * cellVolume / TetsPerCell;
  LodMesh mesh;
  for (const LodDrawItem& item : items)
  {
    const LodNode& node = tree.Nodes[static_cast<std::size_t>(item.Node)];
    const int stride = 1 << item.Level;
    const double levelMass = static_cast<double>(stride) * stride * stride;
    int count[3];
    for (int a = 0; a < 3; ++a)
    {
      count[a] = node.Cells[a] / stride;
    }
    for (int i = 0; i < count[0]; ++i)
    {
      for (int j = 0; j < count[1]; ++j)
      {
        for (int k = 0; k < count[2]; ++k)
        {
          const int ijk[3] = { node.Origin[0] + i * stride, node.Origin[1] + j * stride,
            node.Origin[2] + k * stride };
          glm::dvec3 corners[8];
          CellCorners(grid, ijk, stride, corners);
          for (const auto& tet : TetCorners)
          {
            const glm::dvec3 u = corners[tet[1]] - corners[tet[0]];
            const glm::dvec3 w1 = corners[tet[2]] - corners[tet[0]];
            const glm::dvec3 w2 = corners[tet[3]] - corners[tet[0]];
            const double volume =
              (u.x * (w1.y * w2.z - w1.z * w2.y) - u.y * (w1.x * w2.z - w1.z * w2.x) +
                u.z * (w1.x * w2.y - w1.y * w2.x)) /
              6.0;
            const float rho = static_cast<float>(
              grid.TetMass * levelMass / std::max(std::abs(volume), minimumVolume * levelMass));
            if (!(rho > 0.0f && rho < std::numeric_limits<float>::max()))
            {
              continue;
            }
            for (int v = 0; v < 4; ++v)
            {
              mesh.Connectivity.push_back(static_cast<std::uint32_t>(mesh.Points.size() / 3));
              for (int a = 0; a < 3; ++a)
              {
                mesh.Points.push_back(static_cast<float>(corners[tet[v]][a]));
              }
            }
            mesh.Density.push_back(rho);
          }
        }
      }
    }
  }
  return mesh;
}

} // namespace darksheet
