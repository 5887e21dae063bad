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
 * The input may also be a Lagrangian particle piece (the reader or the Zel'dovich source
 * with BuildMesh off: no cells, the particles of a slab of the Lagrangian grid and its ghost
 * plane, see PhaseSpaceParticlePiece.h): its slab's cells are cut into Lagrangian boxes
 * whose tets (implicit, built on the GPU from the particles) are the explicit mesh's, so
 * the map is the tet mesh's map, at about a sixth of the memory per particle.
 *
 * Computed by DarkSheet's GPU engine offscreen, in a private OpenGL 4.3 context of its own
 * (so it works from pvpython and pvbatch as well as in the GUI): an offscreen VTK window,
 * or a headless EGL context in a process where no X display answers (a pvserver or pvbatch
 * rank on a compute node; PhaseSpaceFilterContext.h). A missing GL feature is an error
 * naming it, with an empty output.
 *
 * In parallel (pvbatch, pvserver: the Controller, by default the global controller, has
 * several processes) every rank deposits the tets of its own piece (cells flagged
 * DUPLICATECELL are another rank's and skipped; a particle piece's tets are those of its
 * own slab, so no box is exchanged) into an image of the view fitted to the
 * bounds of the union of all pieces, and the images are summed onto rank 0 (a mass map is
 * a sum over tets, so no tet moves). RequestData is then collective: every rank must
 * execute it, empty piece or not; an error on any rank is reported by every rank, each with
 * an empty output. Each tet must be in exactly one rank's piece (as the snapshot reader's
 * pieces and RedistributeDataSet with unique boundary-cell assignment give).
 *
 * Where the image lives: on rank 0 only, as Integrate Variables (vtkIntegrateAttributes)
 * leaves its sums. The other ranks output an empty image with the same whole extent,
 * spacing and origin and the same field data (MassInView of the whole image). ParaView's
 * data information adds up the ranks' points and a render view draws every rank's piece,
 * so an image on every rank would be counted and drawn once per rank; one on rank 0 is
 * counted and drawn once, and servermanager.Fetch(filter, 0), the documented way to fetch
 * a result brought to the root node, returns it as image data.
 */
#ifndef vtkPhaseSpaceColumnDensity_h
#define vtkPhaseSpaceColumnDensity_h

#include "DarkSheetRenderingModule.h" // for export macro
#include "vtkImageAlgorithm.h"

#include <memory> // for std::unique_ptr
#include <string> // for std::string
#include <vector> // for std::vector

class vtkMultiProcessController;
namespace darksheet
{
namespace ranks
{
struct OwnedTets;
}
}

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

  ///@{
  /// The processes whose pieces are summed (default: the global controller). Null, or a
  /// controller with one process, makes the filter local to this process.
  virtual void SetController(vtkMultiProcessController*);
  vtkGetObjectMacro(Controller, vtkMultiProcessController);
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
  vtkMultiProcessController* Controller = nullptr;

private:
  vtkPhaseSpaceColumnDensity(const vtkPhaseSpaceColumnDensity&) = delete;
  void operator=(const vtkPhaseSpaceColumnDensity&) = delete;

  struct vtkInternals;
  std::unique_ptr<vtkInternals> Internals;

  struct ViewFrame;
  std::string MakeFrame(const double bounds[6], ViewFrame& frame) const;
  std::string DepositPiece(
    const darksheet::ranks::OwnedTets& tets, const ViewFrame& frame, std::vector<double>& column);
};

#endif
