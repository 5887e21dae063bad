#include "vtkPhaseSpaceVolumeRepresentation.h"

#include "vtkBoundingBox.h"
#include "vtkDataSet.h"
#include "vtkInformation.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"
#include "vtkPVLogger.h"
#include "vtkPVRenderView.h"
#include "vtkPVRenderViewDataDeliveryManager.h"
#include "vtkPVView.h"
#include "vtkPhaseSpaceVolumeMapper.h"

#include <limits>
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
} // namespace

vtkPhaseSpaceVolumeRepresentation::vtkPhaseSpaceVolumeRepresentation()
{
  this->AddVolumeMapper(MapperName, this->Mapper);
  this->SetActiveVolumeMapper(MapperName);
  this->Mapper->UsePresetTransferFunctionOn(); // overridden by the XML default anyway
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
  if (request == vtkPVView::REQUEST_UPDATE())
  {
    // Tets overlap and must stay whole (splitting one changes its density m / |V|), so the
    // view's redistribution for ordered compositing gives a rank every tet that meets its
    // brick, not only those whose centre lies in it; the mapper's brick clip makes the
    // duplicates count once.
    vtkPVRenderView::SetRedistributionModeToDuplicateBoundaryCells(inInfo, this);
  }
  return 1;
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
  this->Mapper->SetBrick(brick);
  auto* input = vtkDataSet::SafeDownCast(this->Mapper->GetInputDataObject(0, 0));
  vtkVLogF(PARAVIEW_LOG_RENDERING_VERBOSITY(),
    "DarkSheet brick [%g, %g] x [%g, %g] x [%g, %g], %lld tets on this rank", brick[0],
    brick[1], brick[2], brick[3], brick[4], brick[5],
    input ? static_cast<long long>(input->GetNumberOfCells()) : 0LL);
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
  this->Mapper->PrintSelf(os, indent.GetNextIndent());
}
