#include "PhaseSpaceParticlePiece.h"

#include "vtkDataArray.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkPoints.h"
#include "vtkUnstructuredGrid.h"

#include "Core/Common/Error.h"
#include "Core/Mesh/PhaseSpaceMesh.h"

#include <cmath>
#include <string>

namespace
{

// Every message names the consumer and the input: "<consumer>: the particle piece ...".
std::string PieceOf(const std::string& consumer)
{
  return consumer + ": the particle piece (BuildMesh off)";
}

vtkDataArray* FieldArray(
  vtkFieldData* fd, const char* name, vtkIdType values, const std::string& where)
{
  auto* a = vtkDataArray::SafeDownCast(fd->GetAbstractArray(name));
  if (!a || a->GetNumberOfValues() != values)
  {
    throw darksheet::Error(
      where + " lacks field data " + name + " (" + std::to_string(values) + " values)");
  }
  return a;
}

double PositiveScalar(vtkFieldData* fd, const char* name, const std::string& where)
{
  const double value = FieldArray(fd, name, 1, where)->GetComponent(0, 0);
  if (!(value > 0.0) || !std::isfinite(value))
  {
    throw darksheet::Error(
      where + " has " + name + " " + std::to_string(value) + ", not a positive number");
  }
  return value;
}

// The block's cells from LagrangianBlock (i0 i1 j0 j1 k0 k1): an x slab of whole planes.
darksheet::LagrangianBlock ReadBlock(
  vtkFieldData* fd, const darksheet::LagrangianGrid& grid, const std::string& where)
{
  vtkDataArray* cells = FieldArray(fd, "LagrangianBlock", 6, where);
  darksheet::LagrangianBlock block;
  for (int a = 0; a < 3; ++a)
  {
    block.CellBegin[a] = static_cast<int>(cells->GetComponent(2 * a, 0));
    block.CellEnd[a] = static_cast<int>(cells->GetComponent(2 * a + 1, 0));
  }
  const bool slab = 0 <= block.CellBegin[0] && block.CellBegin[0] <= block.CellEnd[0] &&
    block.CellEnd[0] <= grid.Dims[0] && block.CellBegin[1] == 0 &&
    block.CellEnd[1] == grid.Dims[1] && block.CellBegin[2] == 0 && block.CellEnd[2] == grid.Dims[2];
  if (!slab)
  {
    throw darksheet::Error(where + ": LagrangianBlock is not an x slab of the " +
      std::to_string(grid.Dims[0]) + " x " + std::to_string(grid.Dims[1]) + " x " +
      std::to_string(grid.Dims[2]) + " grid");
  }
  // A slab short of the whole grid needs the next slab's first plane (LagrangianBlock.h).
  block.HasGhostPlane = !block.Empty() && block.OwnedPlanes() < grid.Dims[0];
  return block;
}

} // namespace

namespace
{

/// The grid, box, block and masses of a piece's Lagrangian field data (throws naming `where`).
void ReadLagrangianFields(vtkFieldData* fd, const std::string& where, PhaseSpaceParticlePiece& piece)
{
  vtkDataArray* dims = FieldArray(fd, "LagrangianDimensions", 3, where);
  vtkDataArray* box = FieldArray(fd, "BoxSize", 3, where);
  for (int a = 0; a < 3; ++a)
  {
    piece.Grid.Dims[a] = static_cast<int>(dims->GetComponent(a, 0));
    piece.BoxSize[a] = box->GetComponent(a, 0);
    if (piece.Grid.Dims[a] < 1 || !(piece.BoxSize[a] > 0.0) || !std::isfinite(piece.BoxSize[a]))
    {
      throw darksheet::Error(where +
        " has LagrangianDimensions or BoxSize that "
        "are not positive");
    }
  }
  piece.Block = ReadBlock(fd, piece.Grid, where);
  piece.ParticleMass = PositiveScalar(fd, "ParticleMass", where);
  const double volume = piece.BoxSize[0] * piece.BoxSize[1] * piece.BoxSize[2];
  piece.MeanDensity = fd->GetAbstractArray("MeanDensity")
    ? PositiveScalar(fd, "MeanDensity", where)
    : piece.ParticleMass * static_cast<double>(piece.Grid.NumberOfPoints()) / volume;
}

/// The float xyz of `grid`'s points, or null when they are of another type.
const float* FloatPositions(vtkUnstructuredGrid* grid)
{
  auto* xyz = vtkFloatArray::SafeDownCast(grid->GetPoints() ? grid->GetPoints()->GetData() : nullptr);
  return xyz && xyz->GetNumberOfComponents() == 3 ? xyz->GetPointer(0) : nullptr;
}

/// A tet piece of vtkPhaseSpaceMeshBuilder seen as the particle piece it starts with (see
/// TetPieces), or Cells when its counts do not fit its field data: a filter changed it.
PhaseSpaceParticlePiece LeadingParticlesOf(vtkUnstructuredGrid* grid, const std::string& consumer)
{
  PhaseSpaceParticlePiece piece;
  piece.Kind = PhaseSpaceParticlePiece::Kinds::Cells;
  vtkFieldData* fd = grid->GetFieldData();
  PhaseSpaceParticlePiece leading;
  try
  {
    ReadLagrangianFields(fd, consumer + ": the tet piece", leading);
  }
  catch (const darksheet::Error&)
  {
    return piece; // not the builder's field data after all: the explicit path draws it
  }
  auto* copies = fd->GetAbstractArray("PeriodicCopySource");
  const std::size_t particles = darksheet::BlockParticleCount(leading.Grid, leading.Block);
  const std::size_t cells =
    static_cast<std::size_t>(darksheet::TetsPerCell) * darksheet::BlockCellCount(leading.Grid, leading.Block);
  const bool fits = static_cast<std::size_t>(grid->GetNumberOfPoints()) ==
      particles + static_cast<std::size_t>(copies->GetNumberOfTuples()) &&
    static_cast<std::size_t>(grid->GetNumberOfCells()) == cells;
  leading.Positions = FloatPositions(grid);
  if (!fits || particles == 0 || !leading.Positions)
  {
    return piece;
  }
  leading.Kind = PhaseSpaceParticlePiece::Kinds::Particles;
  return leading;
}

} // namespace

PhaseSpaceParticlePiece ReadParticlePiece(
  vtkDataObject* input, const std::string& consumer, TetPieces tetPieces)
{
  PhaseSpaceParticlePiece piece;
  auto* grid = vtkUnstructuredGrid::SafeDownCast(input);
  // Nothing, unless a particle piece's field data say that this is one (of an empty block,
  // or short of its points): LagrangianBlock without PeriodicCopySource, which only a tet
  // piece has (vtkPhaseSpaceMeshBuilder.h). A tet piece that a filter emptied keeps the
  // whole field data (RedistributeDataSet onto fewer partitions than ranks does that).
  vtkFieldData* fields = grid ? grid->GetFieldData() : nullptr;
  const bool particleFields = fields && fields->GetAbstractArray("LagrangianBlock") &&
    !fields->GetAbstractArray("PeriodicCopySource");
  if (!grid || (grid->GetNumberOfPoints() == 0 && grid->GetNumberOfCells() == 0 && !particleFields))
  {
    return piece; // Empty
  }
  if (grid->GetNumberOfCells() > 0)
  {
    const bool tetPiece = fields && fields->GetAbstractArray("LagrangianBlock") &&
      fields->GetAbstractArray("LagrangianDimensions") &&
      fields->GetAbstractArray("PeriodicCopySource");
    if (tetPieces == TetPieces::AsParticles && tetPiece)
    {
      return LeadingParticlesOf(grid, consumer);
    }
    piece.Kind = PhaseSpaceParticlePiece::Kinds::Cells;
    return piece;
  }
  vtkFieldData* fd = grid->GetFieldData();
  if (!fd->GetAbstractArray("LagrangianBlock") || !fd->GetAbstractArray("LagrangianDimensions"))
  {
    piece.Kind = PhaseSpaceParticlePiece::Kinds::Other;
    return piece;
  }
  const std::string where = PieceOf(consumer);
  ReadLagrangianFields(fd, where, piece);

  const std::size_t expected = darksheet::BlockParticleCount(piece.Grid, piece.Block);
  if (static_cast<std::size_t>(grid->GetNumberOfPoints()) != expected)
  {
    throw darksheet::Error(where + " has " + std::to_string(grid->GetNumberOfPoints()) +
      " points; its LagrangianBlock needs " + std::to_string(expected) +
      " (its planes' particles and the ghost plane)");
  }
  if (expected > 0)
  {
    piece.Positions = FloatPositions(grid);
    if (!piece.Positions)
    {
      throw darksheet::Error(where + " has points that are not float xyz");
    }
  }
  piece.Kind = PhaseSpaceParticlePiece::Kinds::Particles;
  return piece;
}
