/**
 * @class   vtkPhaseSpaceColumnDensity
 * @brief   GPU mass map: the column density of a phase-space mesh as float image data.
 *
 * Projects a tetrahedral mesh with a cell density (tets may overlap: multi-stream regions
 * add up) along ViewDirection with a parallel camera fitted to the mesh's bounds, at
 * Resolution pixels, and outputs vtkImageData with point data `ColumnDensity` (float,
 * code mass per code length squared). Every pixel holds the exact mass of the tets inside
 * its square column divided by the pixel area (field data `PixelArea`), so the image sums
 * to the mass in view (field data `MassInView`). The image's origin and spacing place it
 * in the plane through the mesh centre spanned by `ImageRight` and `ImageUp` (field data).
 *
 * Computed by DarkSheet's GPU engine offscreen, in a private OpenGL 4.3 context of its own
 * (so it works from pvpython and pvbatch as well as in the GUI); a missing GL feature is an
 * error naming it, with an empty output.
 */
#ifndef vtkPhaseSpaceColumnDensity_h
#define vtkPhaseSpaceColumnDensity_h

#include "DarkSheetRenderingModule.h" // for export macro
#include "vtkImageAlgorithm.h"

#include <memory> // for std::unique_ptr
#include <string> // for std::string

class DARKSHEETRENDERING_EXPORT vtkPhaseSpaceColumnDensity : public vtkImageAlgorithm
{
public:
  static vtkPhaseSpaceColumnDensity* New();
  vtkTypeMacro(vtkPhaseSpaceColumnDensity, vtkImageAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /// Direction the rays travel (the line of sight). Default 0 0 -1 (looking down z).
  vtkSetVector3Macro(ViewDirection, double);
  vtkGetVector3Macro(ViewDirection, double);
  ///@}

  ///@{
  /// Up direction of the image (made orthogonal to ViewDirection). Default 0 1 0.
  vtkSetVector3Macro(ViewUp, double);
  vtkGetVector3Macro(ViewUp, double);
  ///@}

  ///@{
  /// Image size in pixels. Default 512 512. Pixels are square; the mesh's projected
  /// bounds are fitted inside.
  vtkSetVector2Macro(Resolution, int);
  vtkGetVector2Macro(Resolution, int);
  ///@}

  ///@{
  /// Name of the cell array holding the density. Default "Density".
  vtkSetStdStringFromCharMacro(DensityArrayName);
  vtkGetCharFromStdStringMacro(DensityArrayName);
  ///@}

protected:
  vtkPhaseSpaceColumnDensity();
  ~vtkPhaseSpaceColumnDensity() override;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  double ViewDirection[3] = { 0.0, 0.0, -1.0 };
  double ViewUp[3] = { 0.0, 1.0, 0.0 };
  int Resolution[2] = { 512, 512 };
  std::string DensityArrayName = "Density";

private:
  vtkPhaseSpaceColumnDensity(const vtkPhaseSpaceColumnDensity&) = delete;
  void operator=(const vtkPhaseSpaceColumnDensity&) = delete;

  struct vtkInternals;
  std::unique_ptr<vtkInternals> Internals;
};

#endif
