#include "vtkPhaseSpaceVolumeRepresentation.h"

#include "vtkObjectFactory.h"
#include "vtkPVView.h"
#include "vtkPhaseSpaceVolumeMapper.h"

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
  return this->Superclass::ProcessViewRequest(request, inInfo, outInfo);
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
