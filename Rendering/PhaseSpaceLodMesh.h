// DarkSheet Rendering (VTK-free helper of vtkPhaseSpaceCPUEngine): the level-of-detail mesh
// of a Lagrangian particle grid, or of a Lagrangian box set, for the CPU engine: the tets
// the GPU engine draws for the same selection (Core/Mesh/LagrangianLod.h, BoxLod.h) by the
// coarse cell rule of Core/Mesh/LodCell.h (the CPU twin of Engine/shaders/tetsetup.glsl:
// corner c of a cell at stride s unwrapped next to its base particle with spacing
// s box / dims, rounded to float like the CPU's periodic copies; density 8^l tet mass /
// max(|V|, 8^l minimum volume)), as a self-contained tet mesh (4 points per tet).
#pragma once

#include "Core/Mesh/LagrangianLod.h"
#include "Core/Mesh/TetMeshView.h"

#include <cstdint>
#include <vector>

namespace darksheet
{

struct BoxLodTree;
struct LagrangianBoxSet;

/// The particle grid a LOD mesh is cut from (positions in Lagrangian order).
struct LodGrid
{
  const float* Positions = nullptr;
  int Dims[3] = { 0, 0, 0 };
  double Box[3] = { 0.0, 0.0, 0.0 };
  double TetMass = 0.0;
};

struct LodMesh
{
  std::vector<float> Points;
  std::vector<std::uint32_t> Connectivity;
  std::vector<float> Density;
  TetMeshView View() const;
};

/// The tets of `items` (SelectLod over `tree`), in item order; tets whose density is not
/// positive and finite are left out (the reference renderer ignores them anyway).
LodMesh BuildLodMesh(
  const LodGrid& grid, const LodTree& tree, const std::vector<LodDrawItem>& items);

/// The same for a box set: `items` from SelectLod over tree.Tree (tree: BuildBoxLodTree of
/// `boxes`), their coarse tets (Core/Mesh/BoxLod.h) in item order.
LodMesh BuildBoxLodMesh(
  const LagrangianBoxSet& boxes, const BoxLodTree& tree, const std::vector<LodDrawItem>& items);

} // namespace darksheet
