#include "PhaseSpaceParticlePiece.h"

#include "vtkDataArray.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkPoints.h"
#include "vtkUnstructuredGrid.h"

#include "Core/Common/Error.h"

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

PhaseSpaceParticlePiece ReadParticlePiece(vtkDataObject* input, const std::string& consumer)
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

  const std::size_t expected = darksheet::BlockParticleCount(piece.Grid, piece.Block);
  if (static_cast<std::size_t>(grid->GetNumberOfPoints()) != expected)
  {
    throw darksheet::Error(where + " has " + std::to_string(grid->GetNumberOfPoints()) +
      " points; its LagrangianBlock needs " + std::to_string(expected) +
      " (its planes' particles and the ghost plane)");
  }
  if (expected > 0)
  {
    auto* xyz = vtkFloatArray::SafeDownCast(grid->GetPoints()->GetData());
    if (!xyz || xyz->GetNumberOfComponents() != 3)
    {
      throw darksheet::Error(where + " has points that are not float xyz");
    }
    piece.Positions = xyz->GetPointer(0);
  }
  piece.Kind = PhaseSpaceParticlePiece::Kinds::Particles;
  return piece;
}
