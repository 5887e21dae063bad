// DarkSheet Rendering: see PhaseSpaceLodMesh.h.
#include "PhaseSpaceLodMesh.h"

#include "Core/Mesh/BoxLod.h"
#include "Core/Mesh/LodCell.h"
#include "Core/Mesh/PhaseSpaceMesh.h"

#include <glm/vec3.hpp>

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
    int q[3];
    for (int a = 0; a < 3; ++a)
    {
      q[a] = (ijk[a] + ((c >> a) & 1) * stride) % grid.Dims[a];
    }
    corners[c] =
      UnwrapLodCorner(corners[0], Position(grid, ParticleIndex(grid, q)), c, stride, grid.Dims,
        grid.Box);
  }
}

/// Appends a tet (4 points of its own) unless its density is not positive and finite.
void AppendTet(LodMesh& mesh, const glm::dvec3 corners[4], float rho)
{
  if (!(rho > 0.0f && rho < std::numeric_limits<float>::max()))
  {
    return;
  }
  for (int v = 0; v < 4; ++v)
  {
    mesh.Connectivity.push_back(static_cast<std::uint32_t>(mesh.Points.size() / 3));
    for (int a = 0; a < 3; ++a)
    {
      mesh.Points.push_back(static_cast<float>(corners[v][a]));
    }
  }
  mesh.Density.push_back(rho);
}

} // namespace

TetMeshView LodMesh::View() const
{
  return ViewOfArrays(this->Points, this->Connectivity, this->Density);
}

LodMesh BuildLodMesh(
  const LodGrid& grid, const LodTree& tree, const std::vector<LodDrawItem>& items)
{
  const double minimumVolume = LodMinimumTetVolume(grid.Dims, grid.Box);
  LodMesh mesh;
  for (const LodDrawItem& item : items)
  {
    const LodNode& node = tree.Nodes[static_cast<std::size_t>(item.Node)];
    const int stride = 1 << item.Level;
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
          for (int split = 0; split < TetsPerCell; ++split)
          {
            const glm::dvec3 tet[4] = { corners[TetCorners[split][0]],
              corners[TetCorners[split][1]], corners[TetCorners[split][2]],
              corners[TetCorners[split][3]] };
            AppendTet(mesh, tet,
              LodTetDensity(corners, split, item.Level, grid.TetMass, minimumVolume));
          }
        }
      }
    }
  }
  return mesh;
}

LodMesh BuildBoxLodMesh(
  const LagrangianBoxSet& boxes, const BoxLodTree& tree, const std::vector<LodDrawItem>& items)
{
  LodMesh mesh;
  std::size_t tets = 0;
  for (const LodDrawItem& item : items)
  {
    tets += BoxLodTetCount(tree, item);
  }
  mesh.Points.reserve(12 * tets);
  mesh.Connectivity.reserve(4 * tets);
  mesh.Density.reserve(tets);
  for (const LodDrawItem& item : items)
  {
    ForEachBoxLodTet(boxes, tree, item,
      [&mesh](const glm::dvec3 corners[4], float rho) { AppendTet(mesh, corners, rho); });
  }
  return mesh;
}

} // namespace darksheet
