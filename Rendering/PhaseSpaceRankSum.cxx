// DarkSheet Rendering: see PhaseSpaceRankSum.h.
#include "PhaseSpaceRankSum.h"

#include "vtkCellArray.h"
#include "vtkCellData.h"
#include "vtkCommunicator.h"
#include "vtkDataArray.h"
#include "vtkDataSetAttributes.h"
#include "vtkFieldData.h"
#include "vtkIdList.h"
#include "vtkMultiProcessController.h"
#include "vtkMultiProcessStream.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkUnsignedCharArray.h"
#include "vtkUnstructuredGrid.h"

#include "Core/Common/Error.h"
#include "Core/Mesh/LagrangianBoxes.h"
#include "PhaseSpaceParticlePiece.h"

#include <algorithm>
#include <limits>
#include <new>

namespace darksheet
{
namespace ranks
{

namespace
{

bool Parallel(vtkMultiProcessController* controller)
{
  return controller && controller->GetNumberOfProcesses() > 1;
}

} // namespace

int Count(vtkMultiProcessController* controller)
{
  return controller ? std::max(1, controller->GetNumberOfProcesses()) : 1;
}

int Index(vtkMultiProcessController* controller)
{
  return controller ? controller->GetLocalProcessId() : 0;
}

vtkSmartPointer<vtkUnstructuredGrid> OwnedCells(vtkUnstructuredGrid* input)
{
  vtkUnsignedCharArray* ghosts = input ? input->GetCellGhostArray() : nullptr;
  const vtkIdType cells = input ? input->GetNumberOfCells() : 0;
  vtkIdType ghostCells = 0;
  for (vtkIdType c = 0; ghosts && c < cells; ++c)
  {
    ghostCells += (ghosts->GetValue(c) & vtkDataSetAttributes::DUPLICATECELL) ? 1 : 0;
  }
  if (ghostCells == 0)
  {
    return input;
  }
  // The points are shared; unused ones are harmless (CellBounds ignores them). The field
  // data (a Lagrangian description of the whole mesh) is left behind on purpose: it would
  // let the GPU rebuild tets that are not this rank's.
  auto owned = vtkSmartPointer<vtkUnstructuredGrid>::New();
  owned->SetPoints(input->GetPoints());
  owned->GetPointData()->ShallowCopy(input->GetPointData());
  vtkCellData* inCells = input->GetCellData();
  vtkCellData* outCells = owned->GetCellData();
  outCells->CopyAllocate(inCells, cells - ghostCells);
  outCells->CopyFieldOff(vtkDataSetAttributes::GhostArrayName());
  owned->Allocate(cells - ghostCells);
  vtkNew<vtkIdList> ids;
  for (vtkIdType c = 0; c < cells; ++c)
  {
    if (!(ghosts->GetValue(c) & vtkDataSetAttributes::DUPLICATECELL))
    {
      input->GetCellPoints(c, ids);
      const vtkIdType kept = owned->InsertNextCell(input->GetCellType(c), ids);
      outCells->CopyData(inCells, c, kept);
    }
  }
  return owned;
}

namespace
{

// The boxes' edge in Lagrangian cells. A mass map moves no box and culls little (its view
// is usually the whole mesh), so the edge only sets the copy's overhead: a box holds its
// (e+1)^3 corner particles for e^3 cells, 1.2 times the slab's positions at 16.
constexpr int MassMapBoxEdge = 16;

} // namespace

OwnedTets OwnTets(vtkUnstructuredGrid* input, const std::string& consumer)
{
  OwnedTets owned;
  try
  {
    const PhaseSpaceParticlePiece piece = ReadParticlePiece(input, consumer);
    if (piece.Kind != PhaseSpaceParticlePiece::Kinds::Particles)
    {
      owned.Cells = OwnedCells(input);
      owned.Count = owned.Cells ? owned.Cells->GetNumberOfCells() : 0;
      return owned;
    }
    if (piece.Block.Empty())
    {
      return owned; // a slab without cells: this rank holds none of the mass
    }
    auto boxes =
      std::make_shared<darksheet::LagrangianBoxSet>(darksheet::BoxesOfBlock(piece.Positions,
        piece.Grid, piece.Block, piece.BoxSize.data(), piece.ParticleMass, MassMapBoxEdge));
    owned.Count = static_cast<long long>(boxes->NumberOfTets());
    owned.Boxes = std::move(boxes);
  }
  catch (const darksheet::Error& e)
  {
    owned = OwnedTets();
    owned.Error = e.what();
  }
  catch (const std::bad_alloc&)
  {
    // Left uncaught it would end this rank while the others wait in the next collective.
    owned = OwnedTets();
    owned.Error = consumer + ": not enough memory for the Lagrangian boxes of this rank's slab";
  }
  return owned;
}

void TetBounds(const OwnedTets& tets, double bounds[6])
{
  CellBounds(tets.Cells, bounds);
  if (!tets.Boxes)
  {
    return;
  }
  for (std::size_t b = 0; b < tets.Boxes->Boxes.size(); ++b)
  {
    const std::array<double, 6> box = darksheet::UnwrappedBounds(*tets.Boxes, b);
    for (int a = 0; a < 3; ++a)
    {
      bounds[2 * a] = std::min(bounds[2 * a], box[2 * a]);
      bounds[2 * a + 1] = std::max(bounds[2 * a + 1], box[2 * a + 1]);
    }
  }
}

void CellBounds(vtkUnstructuredGrid* mesh, double bounds[6])
{
  for (int a = 0; a < 3; ++a)
  {
    bounds[2 * a] = std::numeric_limits<double>::infinity();
    bounds[2 * a + 1] = -std::numeric_limits<double>::infinity();
  }
  vtkCellArray* cells = mesh ? mesh->GetCells() : nullptr;
  vtkPoints* points = mesh ? mesh->GetPoints() : nullptr;
  if (!cells || !points || mesh->GetNumberOfCells() == 0)
  {
    return;
  }
  // Each point once: a piece's points are mostly its cells' points, so this is about one
  // pass over the points plus one over the connectivity.
  std::vector<bool> seen(static_cast<std::size_t>(points->GetNumberOfPoints()), false);
  const vtkIdType ends = cells->GetNumberOfConnectivityIds();
  for (vtkIdType i = 0; i < ends; ++i)
  {
    const vtkIdType p = cells->IsStorage64Bit()
      ? static_cast<vtkIdType>(cells->GetConnectivityArray64()->GetValue(i))
      : static_cast<vtkIdType>(cells->GetConnectivityArray32()->GetValue(i));
    if (p < 0 || p >= points->GetNumberOfPoints() || seen[p])
    {
      continue;
    }
    seen[p] = true;
    double x[3];
    points->GetPoint(p, x);
    for (int a = 0; a < 3; ++a)
    {
      bounds[2 * a] = std::min(bounds[2 * a], x[a]);
      bounds[2 * a + 1] = std::max(bounds[2 * a + 1], x[a]);
    }
  }
}

namespace
{

/// 6 tets per Lagrangian cube, from the field data the reader (and the Zel'dovich source)
/// write; 0 when the piece carries none (an empty piece, a mesh from elsewhere).
long long MeshTetsOf(vtkUnstructuredGrid* piece)
{
  vtkFieldData* fd = piece ? piece->GetFieldData() : nullptr;
  auto* count =
    fd ? vtkDataArray::SafeDownCast(fd->GetAbstractArray("NumberOfLagrangianPoints")) : nullptr;
  return count && count->GetNumberOfValues() == 1
    ? 6 * static_cast<long long>(count->GetComponent(0, 0))
    : 0;
}

} // namespace

Agreement Agree(vtkMultiProcessController* controller, const std::string& localError,
  long long localTets, vtkUnstructuredGrid* piece)
{
  const int count = Count(controller);
  constexpr int fields = 3;
  const long long mine[fields] = { localError.empty() ? 0 : 1, localTets, MeshTetsOf(piece) };
  std::vector<long long> all(fields * static_cast<std::size_t>(count));
  if (Parallel(controller))
  {
    controller->AllGather(mine, all.data(), fields);
  }
  else
  {
    std::copy(mine, mine + fields, all.begin());
  }
  Agreement agreed;
  int firstFailed = -1, failed = 0;
  for (int r = 0; r < count; ++r)
  {
    const long long* theirs = all.data() + fields * r;
    if (theirs[0] != 0)
    {
      failed += 1;
      firstFailed = firstFailed < 0 ? r : firstFailed;
    }
    agreed.Tets += theirs[1];
    agreed.RanksWithTets += theirs[1] > 0 ? 1 : 0;
    agreed.MeshTets = std::max(agreed.MeshTets, theirs[2]);
  }
  if (firstFailed < 0)
  {
    return agreed;
  }
  if (!Parallel(controller))
  {
    agreed.Error = localError;
    return agreed;
  }
  // Every rank knows who failed first, so all of them take part in its broadcast.
  vtkMultiProcessStream message;
  if (Index(controller) == firstFailed)
  {
    message << localError;
  }
  controller->Broadcast(message, firstFailed);
  std::string error;
  message >> error;
  agreed.Error = "on rank " + std::to_string(firstFailed) +
    (failed > 1 ? " (and " + std::to_string(failed - 1) + " more)" : std::string()) + " of " +
    std::to_string(count) + ": " + error;
  return agreed;
}

std::string DuplicationWarning(const Agreement& agreed)
{
  if (agreed.MeshTets <= 0 || agreed.Tets <= agreed.MeshTets)
  {
    return "";
  }
  return "the ranks' pieces hold " + std::to_string(agreed.Tets) + " tets but the mesh has " +
    std::to_string(agreed.MeshTets) +
    " (6 per Lagrangian cube): a tet on several ranks is counted once per rank, so the mass "
    "is overcounted. ParaView 5.11's Redistribute DataSet with 'Assign to all regions' "
    "duplicates boundary cells without marking them as ghosts: use 'Assign to one region'.";
}

void UniteBounds(vtkMultiProcessController* controller, double bounds[6])
{
  if (!Parallel(controller))
  {
    return;
  }
  // One MAX reduction: minima enter negated.
  double mine[6], all[6];
  for (int a = 0; a < 3; ++a)
  {
    mine[2 * a] = -bounds[2 * a];
    mine[2 * a + 1] = bounds[2 * a + 1];
  }
  controller->AllReduce(mine, all, 6, vtkCommunicator::MAX_OP);
  for (int a = 0; a < 3; ++a)
  {
    bounds[2 * a] = -all[2 * a];
    bounds[2 * a + 1] = all[2 * a + 1];
  }
}

void SumOntoRoot(vtkMultiProcessController* controller, std::vector<double>& values)
{
  if (!Parallel(controller))
  {
    return;
  }
  // A receive buffer on every rank: MPI ignores it off the root, but it must be valid.
  std::vector<double> sum(values.size());
  controller->Reduce(
    values.data(), sum.data(), static_cast<vtkIdType>(values.size()), vtkCommunicator::SUM_OP, 0);
  if (Index(controller) == 0)
  {
    values.swap(sum);
  }
}

double FromRoot(vtkMultiProcessController* controller, double value)
{
  if (Parallel(controller))
  {
    controller->Broadcast(&value, 1, 0);
  }
  return value;
}

} // namespace ranks
} // namespace darksheet
