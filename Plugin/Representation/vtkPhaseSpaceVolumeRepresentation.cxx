#include "vtkPhaseSpaceVolumeRepresentation.h"

#include "vtkBoundingBox.h"
#include "vtkCellData.h"
#include "vtkCellType.h"
#include "vtkCommunicator.h"
#include "vtkDarkSheetSMP.h"
#include "vtkDataSet.h"
#include "vtkDummyController.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkLagrangianBlockExchange.h"
#include "vtkMatrix4x4.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"
#include "vtkPVLODVolume.h"
#include "vtkPVLogger.h"
#include "vtkPVRenderView.h"
#include "vtkPVRenderViewDataDeliveryManager.h"
#include "vtkPVView.h"
#include "vtkParticlePieceRequestKey.h"
#include "vtkPhaseSpaceMeshBuilder.h"
#include "vtkPhaseSpaceVolumeMapper.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkProcessModule.h"
#include "vtkSmartPointer.h"
#include "vtkUnstructuredGrid.h"
#include "vtkVolumeRepresentationPreprocessor.h"

#include "Core/Common/Error.h"
#include "Core/Mesh/LagrangianBoxes.h"
#include "PhaseSpaceBoxDistribution.h"

#include <algorithm>
#include <array>
#include <limits>
#include <string>
#include <vector>

vtkStandardNewMacro(vtkPhaseSpaceVolumeRepresentation);

namespace
{
/// vtkPVView::GetInCaptureScreenshot() is protected in ParaView 5.11 and nothing public
/// says a screenshot is being taken; a member pointer named through a subclass reads it.
struct ScreenshotFlag : vtkPVView
{
  static bool Of(vtkPVView* view)
  {
    return view && (view->*(&ScreenshotFlag::GetInCaptureScreenshot))();
  }
};

/// This rank's brick of the view's ordered-compositing cuts (one box per rank, a kd-tree's
/// leaves), with the faces on the outside of all cuts made unbounded: the cuts span the
/// data's bounds, and a tet corner on them must not fall outside by rounding. False when
/// the view does not composite in order (one rank, or the client).
bool RankBrick(vtkPVRenderView* view, double brick[6])
{
  auto* delivery =
    view ? vtkPVRenderViewDataDeliveryManager::SafeDownCast(view->GetDeliveryManager()) : nullptr;
  auto* controller = vtkMultiProcessController::GetGlobalController();
  if (!delivery || !controller || !view->GetUseOrderedCompositing())
  {
    return false;
  }
  const std::vector<vtkBoundingBox>& cuts = delivery->GetCuts();
  const int rank = controller->GetLocalProcessId();
  if (rank < 0 || static_cast<std::size_t>(rank) >= cuts.size() || !cuts[rank].IsValid())
  {
    return false;
  }
  vtkBoundingBox all;
  for (const vtkBoundingBox& cut : cuts)
  {
    all.AddBox(cut);
  }
  const double infinity = std::numeric_limits<double>::infinity();
  double own[6], outer[6];
  cuts[rank].GetBounds(own);
  all.GetBounds(outer);
  for (int face = 0; face < 6; ++face)
  {
    const bool low = face % 2 == 0;
    brick[face] = own[face] == outer[face] ? (low ? -infinity : infinity) : own[face];
  }
  return true;
}

/// Whether ParaView renders `view` on the client, away from this server's ranks: it found
/// no usable OpenGL on some server rank (its capability check; vtkSMRenderViewProxy then
/// turns RemoteRenderingAvailable off on every process), so the client draws what the view
/// delivers to it, gathered from every rank. The box path delivers nothing there (its
/// boxes stay on the server ranks). The same answer on every server rank.
bool RendersOnTheClient(vtkView* view)
{
  auto* renderView = vtkPVRenderView::SafeDownCast(view);
  const int type = vtkProcessModule::GetProcessType();
  return renderView && !renderView->GetRemoteRenderingAvailable() &&
    (type == vtkProcessModule::PROCESS_SERVER || type == vtkProcessModule::PROCESS_DATA_SERVER ||
      type == vtkProcessModule::PROCESS_RENDER_SERVER);
}

/// The view's cut of this rank, as the delivery manager all-gathered it (false without).
bool RankCut(vtkPVRenderView* view, double cut[6])
{
  auto* delivery =
    view ? vtkPVRenderViewDataDeliveryManager::SafeDownCast(view->GetDeliveryManager()) : nullptr;
  auto* controller = vtkMultiProcessController::GetGlobalController();
  if (!delivery || !controller)
  {
    return false;
  }
  const std::vector<vtkBoundingBox>& cuts = delivery->GetCuts();
  const int rank = controller->GetLocalProcessId();
  if (rank < 0 || static_cast<std::size_t>(rank) >= cuts.size() || !cuts[rank].IsValid())
  {
    return false;
  }
  cuts[rank].GetBounds(cut);
  return true;
}
} // namespace

vtkPhaseSpaceVolumeRepresentation::vtkPhaseSpaceVolumeRepresentation()
  : Distribution(new PhaseSpaceBoxDistribution)
{
  this->AddVolumeMapper(MapperName, this->Mapper);
  this->SetActiveVolumeMapper(MapperName);
  this->Mapper->UsePresetTransferFunctionOn(); // overridden by the XML default anyway
  // ParaView's colour maps place their nodes at data values: densities, also under Log10.
  this->Mapper->TransferFunctionNodesAreDensitiesOn();
  this->Mapper->SetFrameLogVerbosity(PARAVIEW_LOG_RENDERING_VERBOSITY());
}

vtkPhaseSpaceVolumeRepresentation::~vtkPhaseSpaceVolumeRepresentation() = default;

void vtkPhaseSpaceVolumeRepresentation::SetActiveVolumeMapper(const char*)
{
  this->Superclass::SetActiveVolumeMapper(MapperName);
}

int vtkPhaseSpaceVolumeRepresentation::ProcessViewRequest(
  vtkInformationRequestKey* request, vtkInformation* inInfo, vtkInformation* outInfo)
{
  if (request == vtkPVView::REQUEST_RENDER())
  {
    auto* view = vtkPVView::SafeDownCast(this->GetView());
    this->Mapper->SetProgressiveStillFrames(!ScreenshotFlag::Of(view));
  }
  if (!this->Superclass::ProcessViewRequest(request, inInfo, outInfo))
  {
    return 0;
  }
  if (request == vtkPVView::REQUEST_RENDER())
  {
    this->UpdateBrick(vtkPVRenderView::SafeDownCast(this->GetView()));
  }
  if (request == vtkPVView::REQUEST_UPDATE() &&
    (this->Distribution->BoxMode || this->Distribution->Failed))
  {
    this->ReportBrick(inInfo);
  }
  else if (request == vtkPVView::REQUEST_UPDATE())
  {
    // Tets overlap and must stay whole (splitting one changes its density m / |V|), so the
    // view's redistribution for ordered compositing gives a rank every tet that meets its
    // brick, not only those whose centre lies in it; the mapper's brick clip makes the
    // duplicates count once.
    vtkPVRenderView::SetRedistributionModeToDuplicateBoundaryCells(inInfo, this);
  }
  return 1;
}

int vtkPhaseSpaceVolumeRepresentation::RequestData(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  const int ok = this->Superclass::RequestData(request, inputVector, outputVector);
  // Collective: every rank gets here for every update, whatever the superclass said.
  vtkDataObject* input = inputVector[0]->GetNumberOfInformationObjects() == 1
    ? vtkDataObject::GetData(inputVector[0], 0)
    : nullptr;
  this->UpdateBoxes(input);
  return ok;
}

namespace
{
/// Every point and cell array of `input` (and a cell Density) with no tuples, on a grid with
/// neither points nor cells: ParaView's volume prop draws only when its mapper's input has
/// the array the representation colours by (vtkPVLODVolume::CanRender), whichever it is.
void MakeEmptyWithArraysOf(vtkDataObject* input, vtkUnstructuredGrid* empty)
{
  empty->Initialize();
  auto emptyCopies = [](vtkDataSetAttributes* from, vtkDataSetAttributes* to)
  {
    for (int a = 0; from && a < from->GetNumberOfArrays(); ++a)
    {
      vtkAbstractArray* array = from->GetAbstractArray(a);
      vtkSmartPointer<vtkAbstractArray> copy;
      copy.TakeReference(array->NewInstance());
      copy->SetName(array->GetName());
      copy->SetNumberOfComponents(array->GetNumberOfComponents());
      to->AddArray(copy);
    }
  };
  if (auto* data = vtkDataSet::SafeDownCast(input))
  {
    emptyCopies(data->GetPointData(), empty->GetPointData());
    emptyCopies(data->GetCellData(), empty->GetCellData());
    empty->GetFieldData()->ShallowCopy(data->GetFieldData());
  }
  if (!empty->GetCellData()->GetAbstractArray("Density"))
  {
    vtkNew<vtkFloatArray> density;
    density->SetName("Density");
    empty->GetCellData()->AddArray(density);
  }
}
/// The box path's stand-in for its tets (see GetRenderedDataObject): without boxes on this
/// rank, no points and an empty Density, which adds nothing to the gathered range.
void MakeDensityStandIn(const PhaseSpaceBoxDistribution& d, vtkUnstructuredGrid* standIn)
{
  standIn->Initialize();
  vtkNew<vtkFloatArray> density;
  density->SetName(vtkPhaseSpaceMeshBuilder::DensityArray);
  const std::array<float, 2> range = d.Boxes
    ? darksheet::TetDensityRange(*d.Boxes, vtkDarkSheetSMP::For)
    : std::array<float, 2>{ 1.0f, 0.0f };
  if (range[0] <= range[1])
  {
    vtkNew<vtkPoints> corners;
    corners->InsertNextPoint(d.Domain[0], d.Domain[2], d.Domain[4]);
    corners->InsertNextPoint(d.Domain[1], d.Domain[3], d.Domain[5]);
    standIn->SetPoints(corners);
    standIn->AllocateExact(2, 2);
    for (vtkIdType corner = 0; corner < 2; ++corner)
    {
      standIn->InsertNextCell(VTK_VERTEX, 1, &corner);
      density->InsertNextValue(range[corner]);
    }
  }
  standIn->GetCellData()->AddArray(density);
}
} // namespace

void vtkPhaseSpaceVolumeRepresentation::UpdateBoxes(vtkDataObject* input)
{
  vtkMultiProcessController* controller = vtkMultiProcessController::GetGlobalController();
  vtkNew<vtkDummyController> alone; // plain VTK use, without ParaView's controller
  if (!controller)
  {
    controller = alone;
  }
  // A change of the representation that re-executes it with the same input (ClipToBrick,
  // a colour array that changes the path: SetInputArrayToProcess): the boxes stay as they
  // are if no rank's input or path changed.
  const bool tetPiecesAsBoxes = this->MayDrawTetPieceAsBoxes(controller);
  const int unchanged = input && input == this->DistributedInput &&
      input->GetMTime() == this->DistributedInputTime &&
      this->LagrangianBoxEdge == this->DistributedBoxEdge &&
      tetPiecesAsBoxes == this->DistributedTetPiecesAsBoxes
    ? 1
    : 0;
  int allUnchanged = 0;
  controller->AllReduce(&unchanged, &allUnchanged, 1, vtkCommunicator::MIN_OP);
  if (!allUnchanged)
  {
    this->DistributedInput = input;
    this->DistributedInputTime = input ? input->GetMTime() : 0;
    this->DistributedBoxEdge = this->LagrangianBoxEdge;
    this->DistributedTetPiecesAsBoxes = tetPiecesAsBoxes;
    this->DistributeBoxesOf(controller, input, tetPiecesAsBoxes);
  }
  const PhaseSpaceBoxDistribution& d = *this->Distribution;
  if (!d.BoxMode)
  {
    this->Mapper->RemoveLagrangianBoxes();
    if (d.Failed)
    {
      // A bad particle piece is not handed to the view either (its kd tree for ordered
      // compositing would be built from points that nothing draws).
      MakeEmptyWithArraysOf(input, this->NoGeometry);
      this->Preprocessor->SetInputData(this->NoGeometry);
      this->Preprocessor->Update();
    }
    return;
  }
  if (!allUnchanged)
  {
    MakeDensityStandIn(d, this->DensityStandIn);
  }
  this->Mapper->SetLagrangianBoxes(d.Boxes, d.MeanDensity);
  // The view delivers none of the particles: the mapper draws the box set.
  MakeEmptyWithArraysOf(input, this->NoGeometry);
  this->Preprocessor->SetInputData(this->NoGeometry);
  this->Preprocessor->Update();
}

namespace
{
/// Whether `consumer`'s input comes from DarkSheet's reader or Zel'dovich source, past
/// ParaView's pass-through vtkPVPostFilter: only then are a tet piece's points and cells
/// the builder's, unchanged (a Transform or Warp keeps the counts but moves the points,
/// and the box path would unwrap them with the original box size).
bool InputComesFromMeshSource(vtkAlgorithm* consumer)
{
  vtkAlgorithm* producer =
    consumer->GetNumberOfInputConnections(0) > 0 ? consumer->GetInputAlgorithm(0, 0) : nullptr;
  for (int depth = 0; producer && vtkParticlePieceRequestKey::PassesThrough(producer) && depth < 16;
       ++depth)
  {
    producer =
      producer->GetNumberOfInputConnections(0) > 0 ? producer->GetInputAlgorithm(0, 0) : nullptr;
  }
  return producer && (producer->IsA("vtkNBodySnapshotReader") || producer->IsA("vtkZeldovichSource"));
}
} // namespace

const char* vtkPhaseSpaceVolumeRepresentation::ColourArrayName()
{
  vtkInformation* info = this->GetInputArrayInformation(0);
  const char* name =
    info && info->Has(vtkDataObject::FIELD_NAME()) ? info->Get(vtkDataObject::FIELD_NAME()) : nullptr;
  return name && name[0] ? name : nullptr;
}

bool vtkPhaseSpaceVolumeRepresentation::MayDrawTetPieceAsBoxes(vtkMultiProcessController* controller)
{
  // Drawn on the client, tets must reach it: the view delivers them, but not boxes.
  if (!this->TetPiecesAsBoxes || controller->GetNumberOfProcesses() < 2 ||
    !InputComesFromMeshSource(this) || RendersOnTheClient(this->GetView()))
  {
    return false;
  }
  // The box path draws m / |V| of its tets: the builder's Density, nothing else.
  const char* densityName = this->Mapper->GetDensityArrayName();
  if (!densityName || std::string(densityName) != vtkPhaseSpaceMeshBuilder::DensityArray)
  {
    return false;
  }
  const char* colourArray = this->ColourArrayName();
  if (!colourArray)
  {
    return true;
  }
  vtkInformation* info = this->GetInputArrayInformation(0);
  const bool cells = info->Has(vtkDataObject::FIELD_ASSOCIATION()) &&
    info->Get(vtkDataObject::FIELD_ASSOCIATION()) == vtkDataObject::FIELD_ASSOCIATION_CELLS;
  return cells && std::string(colourArray) == vtkPhaseSpaceMeshBuilder::DensityArray;
}

void vtkPhaseSpaceVolumeRepresentation::SetInputArrayToProcess(
  int idx, int port, int connection, int fieldAssociation, const char* name)
{
  // ParaView colours without executing the representation again; when the colour array
  // decides the path (MayDrawTetPieceAsBoxes), the input is read again at the next update.
  vtkMultiProcessController* controller = vtkMultiProcessController::GetGlobalController();
  const bool before = controller && this->MayDrawTetPieceAsBoxes(controller);
  this->Superclass::SetInputArrayToProcess(idx, port, connection, fieldAssociation, name);
  if (controller && this->MayDrawTetPieceAsBoxes(controller) != before)
  {
    this->MarkModified();
  }
}

void vtkPhaseSpaceVolumeRepresentation::SetTetPiecesAsBoxes(bool asBoxes)
{
  if (asBoxes != this->TetPiecesAsBoxes)
  {
    this->TetPiecesAsBoxes = asBoxes;
    this->MarkModified(); // the input is read again at the next update
  }
}

void vtkPhaseSpaceVolumeRepresentation::DistributeBoxesOf(
  vtkMultiProcessController* controller, vtkDataObject* input, bool tetPiecesAsBoxes)
{
  vtkVLogScopeF(PARAVIEW_LOG_DATA_MOVEMENT_VERBOSITY(), "DarkSheet box distribution");
  *this->Distribution = PhaseSpaceBoxDistribution();
  try
  {
    PhaseSpaceParticlePiece piece;
    vtkLagrangianBlockExchange::RunAgreed(
      controller, "Phase Space Volume", [&] {
        piece = ReadParticlePiece(input, "Phase Space Volume",
          tetPiecesAsBoxes ? TetPieces::AsParticles : TetPieces::AreCells);
      });
    *this->Distribution = DistributeBoxes(controller, piece, this->LagrangianBoxEdge);
    if (this->Distribution->BoxMode && RendersOnTheClient(this->GetView()))
    {
      throw darksheet::Error("Phase Space Volume: ParaView renders this view on the client "
                             "(the server found no usable OpenGL on some rank: remote "
                             "rendering is not available), and a Lagrangian particle piece "
                             "(BuildMesh Off or Automatic) is drawn as boxes on the server "
                             "ranks only: nothing is drawn. Set the reader's or source's "
                             "BuildMesh to On: the view then delivers its tets to the client.");
    }
  }
  catch (const darksheet::Error& e)
  {
    // Every rank has the same message (RunAgreed): the same error everywhere, nothing drawn.
    *this->Distribution = PhaseSpaceBoxDistribution();
    this->Distribution->Failed = true;
    vtkErrorMacro(<< e.what());
    return;
  }
  const PhaseSpaceBoxDistribution& d = *this->Distribution;
  if (!d.BoxMode)
  {
    return;
  }
  vtkVLogF(PARAVIEW_LOG_DATA_MOVEMENT_VERBOSITY(),
    "DarkSheet Lagrangian boxes: edge %d cells, %zu cut here, %llu bytes sent (%llu to other "
    "ranks), %llu received; holding %zu boxes, %zu tets, %zu points (%zu bytes)",
    d.EdgeCells, d.BoxesCut, static_cast<unsigned long long>(d.BytesSent),
    static_cast<unsigned long long>(d.BytesToOthers),
    static_cast<unsigned long long>(d.BytesReceived), d.Boxes->Boxes.size(),
    d.Boxes->NumberOfTets(), d.Boxes->NumberOfPoints(), d.Boxes->Points.size() * sizeof(float));
}

void vtkPhaseSpaceVolumeRepresentation::ReportBrick(vtkInformation* inInfo)
{
  const PhaseSpaceBoxDistribution& d = *this->Distribution;
  auto* controller = vtkMultiProcessController::GetGlobalController();
  const int rank = controller ? controller->GetLocalProcessId() : 0;
  // The view's cuts become every rank's GeometryBounds, all-gathered
  // (vtkPVRenderViewDataDeliveryManager::RedistributeDataForOrderedCompositing): these
  // bricks. Without DATA_IS_REDISTRIBUTABLE it moves none of this representation's data.
  darksheet::Bounds6 brick;
  if (!d.Failed && static_cast<std::size_t>(rank) < d.Bricks.size() &&
    d.Domain[0] <= d.Domain[1])
  {
    brick = d.Bricks[rank];
  }
  else
  {
    // Nothing to draw anywhere (an agreed error, or no box on any rank): disjoint unit
    // bricks, so that the view neither builds a kd tree of nothing (DIY's asserts on it in
    // ParaView 5.11) nor orders anything that matters.
    brick = { static_cast<double>(rank), rank + 1.0, 0.0, 1.0, 0.0, 1.0 };
  }
  vtkPVRenderView::SetOrderedCompositingConfiguration(
    inInfo, this, vtkPVRenderView::USE_BOUNDS_FOR_REDISTRIBUTION, brick.data());
  vtkNew<vtkMatrix4x4> matrix;
  this->Actor->GetMatrix(matrix);
  vtkPVRenderView::SetGeometryBounds(inInfo, this, brick.data(), matrix);
}

void vtkPhaseSpaceVolumeRepresentation::WarnAboutFXAA(vtkPVRenderView* view)
{
  // Why: on one process ParaView leaves volumes out of FXAA, but a distributed view
  // applies it to IceT's composited image, volume included, so the same scene on P ranks
  // is not the one-process picture (snapshot_003, 320 x 240, 3 ranks against 1: 47.5 dB
  // and 50/255 on the caustics with FXAA, 59 dB and 3/255 without; README, "Several ranks").
  auto* controller = vtkMultiProcessController::GetGlobalController();
  const bool root = !controller || controller->GetLocalProcessId() == 0;
  if (view && view->GetUseFXAA() && root && !this->WarnedFXAAAcrossRanks)
  {
    vtkWarningMacro("FXAA is on in a view rendered on several ranks: ParaView applies it to "
                    "the composited image, which blurs the volume's caustics and sheets. Set "
                    "the view's UseFXAA to 0 (Render View > Advanced > FXAA) for the exact image.");
    this->WarnedFXAAAcrossRanks = true;
  }
}

// Ranks of a distributed view each integrate their brick's part of the rays (IceT
// composites the bricks' images front to back). Called after the superclass gave the
// mapper this render's data, before the render.
void vtkPhaseSpaceVolumeRepresentation::UpdateBrick(vtkPVRenderView* view)
{
  double brick[6];
  if (!this->ClipToBrick || !RankBrick(view, brick))
  {
    this->Mapper->RemoveBrick();
    return;
  }
  if (this->Mapper->GetMode() == vtkPhaseSpaceVolumeMapper::ColumnDensity &&
    !this->WarnedColumnAcrossRanks)
  {
    vtkWarningMacro("Column Density mode on several ranks is composited, not summed: "
                    "use the Phase Space Column Density filter for an exact mass map.");
    this->WarnedColumnAcrossRanks = true;
  }
  this->WarnAboutFXAA(view);
  this->Mapper->SetBrick(brick);
  const PhaseSpaceBoxDistribution& d = *this->Distribution;
  if (d.BoxMode)
  {
    // IceT orders the ranks by the view's cuts; the boxes were sent by these bricks. They
    // are the same unless another representation of the view reports bounds too.
    double cut[6];
    auto* controller = vtkMultiProcessController::GetGlobalController();
    const int rank = controller ? controller->GetLocalProcessId() : 0;
    const bool same = RankCut(view, cut) && static_cast<std::size_t>(rank) < d.Bricks.size() &&
      std::equal(cut, cut + 6, d.Bricks[rank].begin());
    if (!same && !this->WarnedCutsDiffer)
    {
      vtkWarningMacro("The view's ordered-compositing cuts are not this representation's "
                      "bricks (another representation reports bounds?): the image may be wrong.");
      this->WarnedCutsDiffer = true;
    }
    vtkVLogF(PARAVIEW_LOG_RENDERING_VERBOSITY(),
      "DarkSheet brick [%g, %g] x [%g, %g] x [%g, %g], %lld tets on this rank "
      "(%zu Lagrangian boxes, %zu bytes of points; the view's cut %s)",
      brick[0], brick[1], brick[2], brick[3], brick[4], brick[5],
      static_cast<long long>(d.Boxes->NumberOfTets()), d.Boxes->Boxes.size(),
      d.Boxes->Points.size() * sizeof(float), same ? "is this brick" : "differs");
    return;
  }
  auto* input = vtkDataSet::SafeDownCast(this->Mapper->GetInputDataObject(0, 0));
  vtkVLogF(PARAVIEW_LOG_RENDERING_VERBOSITY(),
    "DarkSheet brick [%g, %g] x [%g, %g] x [%g, %g], %lld tets on this rank", brick[0],
    brick[1], brick[2], brick[3], brick[4], brick[5],
    input ? static_cast<long long>(input->GetNumberOfCells()) : 0LL);
}

void vtkPhaseSpaceVolumeRepresentation::UpdateMapperParameters()
{
  this->Superclass::UpdateMapperParameters();
  if (!this->ColourArrayName() && this->Mapper->GetUsePresetTransferFunction())
  {
    this->Mapper->SelectScalarArray(this->Mapper->GetDensityArrayName());
    this->Mapper->SetScalarMode(VTK_SCALAR_MODE_USE_CELL_FIELD_DATA);
  }
}

vtkDataObject* vtkPhaseSpaceVolumeRepresentation::GetRenderedDataObject(int port)
{
  return this->Distribution->BoxMode ? this->DensityStandIn.Get()
                                     : this->Superclass::GetRenderedDataObject(port);
}

bool vtkPhaseSpaceVolumeRepresentation::GetBoxMode() const
{
  return this->Distribution->BoxMode;
}

vtkIdType vtkPhaseSpaceVolumeRepresentation::GetNumberOfBoxes() const
{
  const PhaseSpaceBoxDistribution& d = *this->Distribution;
  return d.Boxes ? static_cast<vtkIdType>(d.Boxes->Boxes.size()) : 0;
}

vtkIdType vtkPhaseSpaceVolumeRepresentation::GetNumberOfBoxTets() const
{
  const PhaseSpaceBoxDistribution& d = *this->Distribution;
  return d.Boxes ? static_cast<vtkIdType>(d.Boxes->NumberOfTets()) : 0;
}

vtkIdType vtkPhaseSpaceVolumeRepresentation::GetBoxPointBytes() const
{
  const PhaseSpaceBoxDistribution& d = *this->Distribution;
  return d.Boxes ? static_cast<vtkIdType>(d.Boxes->Points.size() * sizeof(float)) : 0;
}

vtkPhaseSpaceVolumeMapper* vtkPhaseSpaceVolumeRepresentation::GetPhaseSpaceMapper()
{
  return this->Mapper;
}

void vtkPhaseSpaceVolumeRepresentation::SetK(int k)
{
  this->Mapper->SetK(k);
}

void vtkPhaseSpaceVolumeRepresentation::SetGridSlices(int slices)
{
  this->Mapper->SetGridSlices(slices);
}

void vtkPhaseSpaceVolumeRepresentation::SetInteractiveK(int k)
{
  this->Mapper->SetInteractiveK(k);
}

void vtkPhaseSpaceVolumeRepresentation::SetInteractiveGridSlices(int slices)
{
  this->Mapper->SetInteractiveGridSlices(slices);
}

void vtkPhaseSpaceVolumeRepresentation::SetLodPixelError(double pixels)
{
  this->Mapper->SetLodPixelError(pixels);
}

void vtkPhaseSpaceVolumeRepresentation::SetInteractiveLodPixelError(double pixels)
{
  this->Mapper->SetInteractiveLodPixelError(pixels);
}

void vtkPhaseSpaceVolumeRepresentation::SetInteractiveImageReduction(int reduction)
{
  this->Mapper->SetInteractiveImageReduction(reduction);
}

void vtkPhaseSpaceVolumeRepresentation::SetMaximumInteractiveLodPixelError(double pixels)
{
  this->Mapper->SetMaximumInteractiveLodPixelError(pixels);
}

void vtkPhaseSpaceVolumeRepresentation::SetMemoryBudgetMiB(int mib)
{
  this->Mapper->SetMemoryBudgetMiB(mib);
}

void vtkPhaseSpaceVolumeRepresentation::SetEngine(int engine)
{
  this->Mapper->SetEngine(engine);
}

const char* vtkPhaseSpaceVolumeRepresentation::GetEngineInUse()
{
  return this->Mapper->GetEngineInUse();
}

void vtkPhaseSpaceVolumeRepresentation::SetLagrangianBoxEdge(int cells)
{
  cells = std::clamp(cells, 0, 1024);
  if (cells != this->LagrangianBoxEdge)
  {
    this->LagrangianBoxEdge = cells;
    this->MarkModified(); // the boxes are cut again at the next update
  }
}

void vtkPhaseSpaceVolumeRepresentation::SetMode(int mode)
{
  this->Mapper->SetMode(mode);
}

void vtkPhaseSpaceVolumeRepresentation::SetScalarScale(int scale)
{
  this->Mapper->SetScalarScale(scale);
}

void vtkPhaseSpaceVolumeRepresentation::SetUsePresetTransferFunction(bool preset)
{
  this->Mapper->SetUsePresetTransferFunction(preset);
}

void vtkPhaseSpaceVolumeRepresentation::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  // Tests read these lines (Python sees this class as its VTK base only).
  os << indent << "ClipToBrick: " << this->ClipToBrick << "\n";
  os << indent << "LagrangianBoxEdge: " << this->LagrangianBoxEdge << "\n";
  os << indent << "TetPiecesAsBoxes: " << this->TetPiecesAsBoxes << "\n";
  os << indent << "BoxMode: " << this->GetBoxMode() << "\n";
  os << indent << "NumberOfBoxes: " << this->GetNumberOfBoxes() << "\n";
  this->Mapper->PrintSelf(os, indent.GetNextIndent());
}
