// DarkSheet core: a read-only view of a tetrahedral mesh with constant density per tet.
//
// This is what the exact reference renderer consumes. It views memory owned elsewhere
// (a vtkUnstructuredGrid's arrays, or a core PhaseSpaceMesh), so no copy is made.
// Tets may overlap arbitrarily (multi-stream regions of the phase-space sheet).
//
// Box mode: a view of a LagrangianBoxSet (LagrangianBoxes.h), whose tets are implicit:
// Boxes is set, NumberOfTets is the set's, and Points, connectivity and Density are null
// (the renderer derives each tet's corners and density from the boxes, as the serial
// explicit mesh has them). Box LOD mode: box mode whose tets are a level-of-detail
// selection's (BoxLod set, BoxLod.h: the coarse tets of chosen octree nodes, made on the
// fly as an explicit LOD mesh of them would hold them).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace darksheet
{

struct BoxLodSelection;
struct LagrangianBoxSet;

struct TetMeshView
{
  const float* Points = nullptr; ///< xyz per point
  std::size_t NumberOfPoints = 0;
  /// 4 point indices per tet; exactly one of the two pointers is set.
  const std::uint32_t* Connectivity32 = nullptr;
  const std::int64_t* Connectivity64 = nullptr;
  const float* Density = nullptr; ///< one value per tet (mass / |volume|), >= 0
  std::size_t NumberOfTets = 0;
  /// Box mode (see the file comment): the boxes whose implicit tets these are, or null.
  const LagrangianBoxSet* Boxes = nullptr;
  /// Box LOD mode (see the file comment): the selection whose tets these are, or null;
  /// Boxes is then its box set and NumberOfTets its tet count.
  const BoxLodSelection* BoxLod = nullptr;

  std::int64_t Vertex(std::size_t tet, int corner) const
  {
    return this->Connectivity32 ? static_cast<std::int64_t>(this->Connectivity32[4 * tet + corner])
                                : this->Connectivity64[4 * tet + corner];
  }
};

/// A view of a mesh held in arrays of its own: xyz per point, 4 indices and one density per
/// tet (the mesh builders' layout).
inline TetMeshView ViewOfArrays(const std::vector<float>& points,
  const std::vector<std::uint32_t>& connectivity, const std::vector<float>& density)
{
  TetMeshView view;
  view.Points = points.data();
  view.NumberOfPoints = points.size() / 3;
  view.Connectivity32 = connectivity.data();
  view.Density = density.data();
  view.NumberOfTets = density.size();
  return view;
}

/// A box-mode view of `boxes` (defined in LagrangianBoxes.cxx, with the set's tet count).
TetMeshView ViewOfBoxes(const LagrangianBoxSet& boxes);

/// A box-LOD-mode view of `selection` (defined in BoxLod.cxx).
TetMeshView ViewOfBoxLod(const BoxLodSelection& selection);

} // namespace darksheet
