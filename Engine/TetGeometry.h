// DarkSheet GL engine: the mesh on the GPU. Lagrangian form: the particle positions (split
// across up to layout::MaxPositionParts storage buffers past the GL's limit), from which the
// shaders rebuild the tets (tetsetup.glsl), and the level-of-detail tree; Lagrangian boxes:
// the boxes' points (split the same way) and the host's table of the boxes
// (LagrangianBoxTable.h), the tets rebuilt box by box; generic form: points, connectivity
// and one density per tet.
#pragma once

#include "Core/Mesh/LagrangianLod.h"
#include "LagrangianBoxTable.h"
#include "EngineContext.h"

#include <glm/vec3.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

namespace darksheet
{

class ShaderProgram;

class TetGeometry
{
public:
  explicit TetGeometry(EngineContext& context);

  /// Uploads the mesh (PhaseSpaceGLEngine::SetLagrangianParticles / SetTetrahedra); a
  /// failure is kept in Error() for the next frame to report.
  void SetLagrangian(
    const float* positions, const int dims[3], const double boxSize[3], double tetMass);
  void SetLagrangianBoxes(const LagrangianBoxSet& boxes);
  void SetTetrahedra(const float* points, std::size_t numberOfPoints,
    const std::uint32_t* connectivity, const float* density, std::size_t numberOfTets);
  /// Why the last upload failed (geometry set before Initialize, over a buffer limit, out
  /// of memory); empty when fine.
  const std::string& Error() const { return this->UploadError; }
  void Release();

  bool Lagrangian() const { return this->IsLagrangian; }
  std::size_t NumberOfTets() const { return this->Tets; }
  std::uint64_t NumberOfParticles() const;
  /// Bytes held whatever the image (positions, connectivity, densities).
  std::size_t Bytes() const;
  /// The mesh's typical density, the scale of the slice placement's fixed-point masses
  /// (uMassUnit): Lagrangian, the mean (mass / box volume); tets, the geometric mean of
  /// their densities (no volumes needed, and a few caustic tets cannot dominate it).
  double TypicalDensity() const { return this->Typical; }
  /// Bounds of every tet corner (Lagrangian: the unwrapped cells of all levels), for the
  /// scene's depth range (the slice placement's bins).
  const glm::dvec3& Lo() const { return this->MeshLo; }
  const glm::dvec3& Hi() const { return this->MeshHi; }
  const LodTree& Lod() const { return this->Tree; }
  /// The Lagrangian grid's full-resolution draw items (FullResolutionItems of Lod(), for
  /// layout::FullResolutionDrawItems), culled per tile by TetRasterizer::Plan.
  const std::vector<LodDrawItem>& FullResolutionItems() const { return this->FullItems; }
  bool HasLod() const { return this->IsLagrangian && !this->Tree.Nodes.empty(); }
  /// Lagrangian boxes (SetLagrangianBoxes): the tets are those of Boxes(), in box order.
  bool HasBoxes() const { return this->IsBoxes; }
  const std::vector<BoxTableEntry>& Boxes() const { return this->Table.Boxes; }

  /// Binds the mesh's buffers to their DS_BINDING_* points.
  void Bind() const;
  /// The Lagrangian grid's uniforms (uDims, uBox, uTetMass, ...).
  void SetUniforms(const ShaderProgram& program) const;

private:
  bool Upload(
    GLBuffer& buffer, const void* data, std::size_t bytes, const char* what, std::string& error);
  bool UploadPositions(const float* positions, std::size_t particles, std::string& error);
  void ReleaseExtraPositions();
  void SetGridUniformsFrom(const int dims[3], const double boxSize[3], double tetMass);

  EngineContext& Context;
  bool IsLagrangian = false;
  bool IsBoxes = false;
  std::uint64_t Particles = 0; ///< positions held (grid points, or the boxes' points)
  BoxTable Table;
  std::string UploadError;
  GLBuffer Positions, Connectivity, Density;
  /// Lagrangian positions over one storage buffer: parts 1..3 of PartParticles particles
  /// each (Positions is part 0; PartParticles 0: one buffer holds them all).
  GLBuffer ExtraPositions[layout::MaxPositionParts - 1];
  std::size_t PartParticles = 0;
  std::size_t Tets = 0;
  int Dims[3] = { 0, 0, 0 };
  double Box[3] = { 0, 0, 0 };
  double TetMass = 0.0;
  double MinimumVolume = 0.0;
  double Typical = 1.0;
  glm::dvec3 MeshLo{ 0.0 }, MeshHi{ 0.0 };
  LodTree Tree;
  std::vector<LodDrawItem> FullItems;
};

} // namespace darksheet
