// DarkSheet GL engine: see TetGeometry.h.
#include "TetGeometry.h"

#include "Core/Common/Error.h"
#include "Core/Mesh/PhaseSpaceMesh.h"
#include "GL/GLDebug.h"
#include "GL/ShaderLibrary.h"

#include <algorithm>
#include <cmath>

namespace darksheet
{
namespace
{

/// exp(mean log rho) over the positive finite densities of at most 65536 tets spread
/// evenly over the mesh (a scale, so a sample does; a log per tet would slow the upload of
/// big meshes); 1 when there are none.
double GeometricMeanDensity(const float* density, std::size_t count)
{
  double sum = 0.0;
  std::size_t used = 0;
  const std::size_t stride = std::max<std::size_t>(count / 65536, 1);
  for (std::size_t i = 0; density && i < count; i += stride)
  {
    if (density[i] > 0.0f && std::isfinite(density[i]))
    {
      sum += std::log(static_cast<double>(density[i]));
      ++used;
    }
  }
  return used ? std::exp(sum / static_cast<double>(used)) : 1.0;
}

const char* const NotInitialized = "PhaseSpaceGLEngine: geometry was set before Initialize()";

} // namespace

TetGeometry::TetGeometry(EngineContext& context)
  : Context(context)
  , Positions(context.Registry)
  , Connectivity(context.Registry)
  , Density(context.Registry)
  , ExtraPositions{ GLBuffer(context.Registry), GLBuffer(context.Registry),
    GLBuffer(context.Registry) }
{
}

std::uint64_t TetGeometry::NumberOfParticles() const
{
  return this->Particles;
}

std::size_t TetGeometry::Bytes() const
{
  std::size_t bytes = this->Positions.Bytes() + this->Connectivity.Bytes() + this->Density.Bytes();
  for (const GLBuffer& part : this->ExtraPositions)
  {
    bytes += part.Bytes();
  }
  return bytes;
}

void TetGeometry::Release()
{
  this->ReleaseExtraPositions();
  this->Positions.Release();
  this->Connectivity.Release();
  this->Density.Release();
  this->Tets = 0;
}

bool TetGeometry::Upload(
  GLBuffer& buffer, const void* data, std::size_t bytes, const char* what, std::string& error)
{
  return buffer.AllocateStorage(bytes, data, this->Context.BlockLimit(), what, error);
}

void TetGeometry::ReleaseExtraPositions()
{
  for (GLBuffer& part : this->ExtraPositions)
  {
    part.Release();
  }
  this->PartParticles = 0;
}

/// Lagrangian positions: one storage buffer, or (over the storage-buffer limit, which is
/// 128 MiB on llvmpipe and a few GiB on GPUs) up to MaxPositionParts buffers of equal
/// particle counts, the last one shorter.
bool TetGeometry::UploadPositions(const float* positions, std::size_t particles, std::string& error)
{
  this->ReleaseExtraPositions();
  const std::size_t bytes = 12 * particles;
  const std::size_t limit = this->Context.BlockLimit();
  if (bytes <= limit)
  {
    return this->Upload(this->Positions, positions, bytes, "particle positions", error);
  }
  const std::size_t perPart = limit / 12;
  const std::size_t parts = perPart > 0 ? (particles + perPart - 1) / perPart : particles;
  const int usable = this->Context.Caps.PositionBuffers;
  if (perPart == 0 || parts > static_cast<std::size_t>(usable))
  {
    error = "PhaseSpaceGLEngine: the particle positions need " + MiB(bytes) + ", more than " +
      std::to_string(usable) + " storage buffer(s) of " + MiB(limit) +
      " (GL_MAX_SHADER_STORAGE_BLOCK_SIZE) can hold";
    return false;
  }
  for (std::size_t part = 0; part < parts; ++part)
  {
    const std::size_t count = std::min(perPart, particles - part * perPart);
    GLBuffer& buffer = part == 0 ? this->Positions : this->ExtraPositions[part - 1];
    if (!this->Upload(
          buffer, positions + 3 * part * perPart, 12 * count, "particle positions", error))
    {
      this->ReleaseExtraPositions();
      return false;
    }
  }
  this->PartParticles = perPart;
  return true;
}

/// The Lagrangian grid's uniforms (both Lagrangian forms): one cell's volume sets the
/// typical density and the volume floor of the tets' densities.
void TetGeometry::SetGridUniformsFrom(const int dims[3], const double boxSize[3], double tetMass)
{
  const std::size_t n = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  this->IsLagrangian = true;
  for (int a = 0; a < 3; ++a)
  {
    this->Dims[a] = dims[a];
    this->Box[a] = boxSize[a];
  }
  this->TetMass = tetMass;
  const double cellVolume = boxSize[0] * boxSize[1] * boxSize[2] / static_cast<double>(n);
  this->Typical = TetsPerCell * tetMass / cellVolume;
  this->MinimumVolume = MinimumRelativeTetVolume * cellVolume / TetsPerCell;
  this->Connectivity.Release();
  this->Density.Release();
}

void TetGeometry::SetLagrangian(
  const float* positions, const int dims[3], const double boxSize[3], double tetMass)
{
  const std::size_t n = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  this->SetGridUniformsFrom(dims, boxSize, tetMass);
  this->IsBoxes = false;
  this->Table = BoxTable();
  const bool valid = dims[0] >= 2 && dims[1] >= 2 && dims[2] >= 2;
  this->Particles = valid ? n : 0;
  this->Tets = valid ? TetsPerCell * n : 0;
  this->UploadError.clear();
  if (!this->Context.Initialized)
  {
    this->UploadError = NotInitialized;
    this->Tets = 0;
    return;
  }
  if (!this->UploadPositions(positions, valid ? n : 0, this->UploadError))
  {
    this->Tets = 0;
  }
  this->Tree = LodTree();
  this->FullItems.clear();
  if (valid && this->UploadError.empty())
  {
    this->Tree = BuildLodTree(positions, this->Dims, this->Box, layout::LodRootCells);
    this->FullItems = darksheet::FullResolutionItems(this->Tree, layout::FullResolutionDrawItems);
    this->MeshLo = glm::dvec3(1e300);
    this->MeshHi = glm::dvec3(-1e300);
    for (std::size_t r = 0; r < this->Tree.RootCount; ++r)
    {
      this->MeshLo = glm::min(this->MeshLo, glm::dvec3(this->Tree.Nodes[r].Lo));
      this->MeshHi = glm::max(this->MeshHi, glm::dvec3(this->Tree.Nodes[r].Hi));
    }
  }
}

/// The boxes' points go to the GPU as the grid's positions do (split across buffers past
/// the storage-buffer limit); the host keeps only the box table. No level of detail.
void TetGeometry::SetLagrangianBoxes(const LagrangianBoxSet& boxes)
{
  const int dims[3] = { boxes.Grid.Dims[0], boxes.Grid.Dims[1], boxes.Grid.Dims[2] };
  this->IsLagrangian = true;
  this->IsBoxes = true;
  this->Tree = LodTree();
  this->FullItems.clear();
  this->Table = BoxTable();
  this->Particles = 0;
  this->Tets = 0;
  this->MeshLo = this->MeshHi = glm::dvec3(0.0);
  this->UploadError.clear();
  try
  {
    this->Table = MakeBoxTable(boxes);
  }
  catch (const darksheet::Error& e) // not the member Error()
  {
    this->UploadError = std::string("PhaseSpaceGLEngine: ") + e.what();
    this->ReleaseExtraPositions();
    this->Positions.Release();
    return;
  }
  this->SetGridUniformsFrom(dims, boxes.BoxSize.data(), boxes.TetMass);
  if (!this->Context.Initialized)
  {
    this->UploadError = NotInitialized;
    return;
  }
  if (!this->UploadPositions(boxes.Points.data(), boxes.NumberOfPoints(), this->UploadError))
  {
    return;
  }
  this->Particles = this->Table.Points;
  this->Tets = this->Table.Tets;
  this->MeshLo = this->Table.Lo;
  this->MeshHi = this->Table.Hi;
}

void TetGeometry::SetTetrahedra(const float* points, std::size_t numberOfPoints,
  const std::uint32_t* connectivity, const float* density, std::size_t numberOfTets)
{
  this->IsLagrangian = false;
  this->IsBoxes = false;
  this->Table = BoxTable();
  this->Particles = numberOfPoints;
  this->Tree = LodTree();
  this->FullItems.clear();
  this->Tets = numberOfTets;
  this->MeshLo = glm::dvec3(1e300);
  this->MeshHi = glm::dvec3(-1e300);
  for (std::size_t p = 0; p < numberOfPoints; ++p)
  {
    const glm::dvec3 x(points[3 * p], points[3 * p + 1], points[3 * p + 2]);
    this->MeshLo = glm::min(this->MeshLo, x);
    this->MeshHi = glm::max(this->MeshHi, x);
  }
  this->Typical = GeometricMeanDensity(density, numberOfTets);
  this->UploadError.clear();
  if (!this->Context.Initialized)
  {
    this->UploadError = NotInitialized;
    this->Tets = 0;
    return;
  }
  this->ReleaseExtraPositions();
  std::string& error = this->UploadError;
  if (!this->Upload(this->Positions, points, 12 * numberOfPoints, "mesh points", error) ||
    !this->Upload(
      this->Connectivity, connectivity, 16 * numberOfTets, "mesh connectivity", error) ||
    !this->Upload(this->Density, density, 4 * numberOfTets, "tet densities", error))
  {
    this->Tets = 0;
  }
}

void TetGeometry::Bind() const
{
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, layout::BindingPositions, this->Positions.Name());
  for (int part = 1; part < this->Context.Caps.PositionBuffers; ++part)
  {
    // Parts the mesh does not have read nothing; part 0 keeps their bindings valid.
    const GLuint extra = this->ExtraPositions[part - 1].Name();
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, layout::BindingPositionParts + part - 1,
      extra ? extra : this->Positions.Name());
  }
  if (!this->IsLagrangian)
  {
    glBindBufferBase(
      GL_SHADER_STORAGE_BUFFER, layout::BindingConnectivity, this->Connectivity.Name());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, layout::BindingDensity, this->Density.Name());
  }
}

void TetGeometry::SetUniforms(const ShaderProgram& program) const
{
  if (!this->IsLagrangian)
  {
    return;
  }
  glUniform3i(program.Uniform("uDims"), this->Dims[0], this->Dims[1], this->Dims[2]);
  glUniform3d(program.Uniform("uBox"), this->Box[0], this->Box[1], this->Box[2]);
  glUniform1d(program.Uniform("uTetMass"), this->TetMass);
  glUniform1d(program.Uniform("uMinimumVolume"), this->MinimumVolume);
  glUniform1i(program.Uniform("uDrawList"), 0);
  glUniform1ui(program.Uniform("uPartParticles"),
    this->PartParticles > 0 ? static_cast<GLuint>(this->PartParticles) : 0xFFFFFFFFu);
}

} // namespace darksheet
