/**
 * @class   vtkPhaseSpaceVolumeRepresentation
 * @brief   ParaView's "Phase Space Volume" representation of a phase-space mesh.
 *
 * ParaView's unstructured-grid volume representation with DarkSheet's
 * vtkPhaseSpaceVolumeMapper registered and made active, so that overlapping tetrahedra
 * (the multi-stream dark-matter sheet) are composited with their summed density. All the
 * usual volume properties (colour map, opacity function, ScalarOpacityUnitDistance) apply;
 * K, GridSlices, Mode and ScalarScale are forwarded to the mapper.
 */
#ifndef vtkPhaseSpaceVolumeRepresentation_h
#define vtkPhaseSpaceVolumeRepresentation_h

#include "DarkSheetRepresentationModule.h" // for export macro
#include "vtkNew.h"                        // for vtkNew
#include "vtkUnstructuredGridVolumeRepresentation.h"

class vtkPhaseSpaceVolumeMapper;
class vtkPVRenderView;

class DARKSHEETREPRESENTATION_EXPORT vtkPhaseSpaceVolumeRepresentation
  : public vtkUnstructuredGridVolumeRepresentation
{
public:
  static vtkPhaseSpaceVolumeRepresentation* New();
  vtkTypeMacro(vtkPhaseSpaceVolumeRepresentation, vtkUnstructuredGridVolumeRepresentation);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// The name under which the mapper is registered (the SelectMapper value).
  static constexpr const char* MapperName = "Phase Space";

  /**
   * ParaView's SelectMapper property (inherited from the unstructured-grid volume
   * representation, whose server-side proxy registers the stock mappers) calls this; the
   * phase-space mapper stays active whatever name comes in, since the stock mappers are
   * wrong for overlapping cells.
   */
  void SetActiveVolumeMapper(const char* name);

  ///@{
  /// Forwarded to vtkPhaseSpaceVolumeMapper.
  void SetK(int k);
  void SetGridSlices(int slices);
  void SetInteractiveK(int k);
  void SetInteractiveGridSlices(int slices);
  void SetLodPixelError(double pixels);
  void SetInteractiveLodPixelError(double pixels);
  void SetInteractiveImageReduction(int reduction);
  void SetMaximumInteractiveLodPixelError(double pixels);
  void SetMemoryBudgetMiB(int mib);
  void SetEngine(int engine);
  /// The mapper's GetEngineInUse(): "GPU", "CPU exact", or "" before the first render.
  const char* GetEngineInUse();

  ///@{
  /// On several ranks, whether each rank's mapper clips the rays to its brick of the view's
  /// ordered-compositing cuts (vtkPhaseSpaceVolumeMapper::SetBrick). Default on; off only
  /// to show that the clip matters (every duplicated tet is then drawn more than once).
  vtkSetMacro(ClipToBrick, bool);
  vtkGetMacro(ClipToBrick, bool);
  ///@}
  void SetMode(int mode);
  void SetScalarScale(int scale);
  void SetUsePresetTransferFunction(bool preset);
  ///@}

  vtkPhaseSpaceVolumeMapper* GetPhaseSpaceMapper();

  /// Before each render of its view: a screenshot (vtkPVView::GetInCaptureScreenshot) is
  /// always a full-quality frame, never a progressive one's coarse picture.
  int ProcessViewRequest(
    vtkInformationRequestKey* request, vtkInformation* inInfo, vtkInformation* outInfo) override;

protected:
  vtkPhaseSpaceVolumeRepresentation();
  ~vtkPhaseSpaceVolumeRepresentation() override;

  bool ClipToBrick = true;
  bool WarnedColumnAcrossRanks = false;

  /// This rank's brick of the view's ordered-compositing cuts to the mapper (or none).
  void UpdateBrick(vtkPVRenderView* view);

private:
  vtkPhaseSpaceVolumeRepresentation(const vtkPhaseSpaceVolumeRepresentation&) = delete;
  void operator=(const vtkPhaseSpaceVolumeRepresentation&) = delete;

  vtkNew<vtkPhaseSpaceVolumeMapper> Mapper;
};

#endif
