/**
 * @class   vtkPhaseSpaceReferenceRenderer
 * @brief   Exact CPU volume renderer of overlapping tetrahedra: DarkSheet's oracle.
 *
 * Input: a tetrahedral vtkUnstructuredGrid with a constant density per cell (cell array
 * `Density` by default), such as the phase-space mesh of vtkNBodySnapshotReader. Tets
 * may overlap arbitrarily: along each ray every tet contributes an entry event (+rho) and
 * an exit event (-rho); the sorted events give the exact piecewise-constant multi-stream
 * density, and the emission-absorption integral is evaluated exactly per interval (no
 * sampling). The transfer functions apply to the SUMMED density, as physics requires.
 *
 * The input may also be a Lagrangian particle piece (the reader or the Zel'dovich source
 * with BuildMesh off: no cells, see PhaseSpaceParticlePiece.h): its slab's cells are cut
 * into Lagrangian boxes whose implicit tets are the explicit mesh's, bit for bit, and
 * rendered as such (darksheet::ViewOfBoxes), so the image is the tet mesh's.
 *
 * Output: vtkImageData of Width x Height pixels with point data `RGBA` (float[4],
 * premultiplied colour and opacity) and `ColumnDensity` (float, integral of rho along the
 * ray, code mass per code length squared), plus field data `PixelArea` for parallel
 * cameras. In ColumnDensity mode with a parallel camera each pixel holds the exact mass
 * in its column divided by the pixel area, so the image sums to the mass in view.
 *
 * The camera and the vtkVolumeProperty (colour transfer function, scalar opacity and its
 * ScalarOpacityUnitDistance) have VTK's meaning; transfer functions are sampled into
 * 4096-entry tables over their node range, in rho or log10(rho) per ScalarScale.
 *
 * In parallel (the Controller, by default the global controller, has several processes)
 * RequestData is collective: every rank must execute it, empty piece or not, and an error
 * on any rank is reported by every rank, each with an empty output. Nothing is derived
 * from the data (the camera is given), so the ranks need to agree on nothing but errors.
 *  - ColumnDensity: a sum over tets. Every rank renders the tets of its own piece (cells
 *    flagged DUPLICATECELL are another rank's; a particle piece's are its own slab's, so no
 *    box is exchanged) and the double-precision images are summed
 *    onto rank 0 before the one rounding to float, so the image equals the single-rank one
 *    to that rounding. Each tet must be in exactly one rank's piece.
 *  - EmissionAbsorption is not a sum (absorption depends on what lies in front), so it is
 *    rendered only when at most one rank holds tets (that rank's piece is the whole mesh,
 *    e.g. a serial reader's output, or the whole grid's particle piece on one process):
 *    its image is moved to rank 0. A mesh spread over
 *    several ranks is an error; the Phase Space Volume representation composites
 *    emission-absorption across ranks.
 * The image lives on rank 0 only, as Integrate Variables (vtkIntegrateAttributes) leaves
 * its sums: the other ranks output an empty image with the same spacing and field data, so
 * ParaView's data information (which adds up the ranks' points) and render views see the
 * image once, and servermanager.Fetch(filter, 0) returns it as image data.
 */
#ifndef vtkPhaseSpaceReferenceRenderer_h
#define vtkPhaseSpaceReferenceRenderer_h

#include "DarkSheetRenderingModule.h" // for export macro
#include "vtkImageAlgorithm.h"
#include "vtkSmartPointer.h" // for members

#include <string>

class vtkCamera;
class vtkColorTransferFunction;
class vtkMultiProcessController;
class vtkUnstructuredGrid;
namespace darksheet
{
struct ReferenceImage;
namespace ranks
{
struct OwnedTets;
}
}
class vtkPiecewiseFunction;
class vtkVolumeProperty;

class DARKSHEETRENDERING_EXPORT vtkPhaseSpaceReferenceRenderer : public vtkImageAlgorithm
{
public:
  static vtkPhaseSpaceReferenceRenderer* New();
  vtkTypeMacro(vtkPhaseSpaceReferenceRenderer, vtkImageAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum Modes
  {
    EmissionAbsorption = 0,
    ColumnDensity = 1
  };
  enum Scales
  {
    Linear = 0,
    Log10 = 1
  };

  ///@{
  /// The camera. Required.
  void SetCamera(vtkCamera* camera);
  vtkGetObjectMacro(Camera, vtkCamera);
  ///@}

  ///@{
  /// Transfer functions and ScalarOpacityUnitDistance. Required in EmissionAbsorption mode.
  void SetVolumeProperty(vtkVolumeProperty* property);
  vtkGetObjectMacro(VolumeProperty, vtkVolumeProperty);
  ///@}

  ///@{
  /// Convenience for ParaView and scripts: these edit the renderer's own camera (created on
  /// first use when none was set), with vtkCamera's meaning.
  void SetCameraPosition(double x, double y, double z);
  void SetCameraFocalPoint(double x, double y, double z);
  void SetCameraViewUp(double x, double y, double z);
  void SetCameraViewAngle(double degrees);
  void SetCameraParallelProjection(int parallel);
  void SetCameraParallelScale(double scale);
  ///@}

  ///@{
  /// Convenience for ParaView: these edit the renderer's own volume property (created on
  /// first use when none was set).
  void SetColorTransferFunction(vtkColorTransferFunction* color);
  void SetScalarOpacityFunction(vtkPiecewiseFunction* opacity);
  void SetScalarOpacityUnitDistance(double distance);
  ///@}

  ///@{
  /// Image size in pixels. Default 512 x 512.
  vtkSetVector2Macro(ImageSize, int);
  vtkGetVector2Macro(ImageSize, int);
  ///@}

  ///@{
  /// EmissionAbsorption (default) or ColumnDensity.
  vtkSetClampMacro(Mode, int, EmissionAbsorption, ColumnDensity);
  vtkGetMacro(Mode, int);
  ///@}

  ///@{
  /// Whether the transfer functions' x axis is rho (Linear) or log10(rho) (Log10, default).
  vtkSetClampMacro(ScalarScale, int, Linear, Log10);
  vtkGetMacro(ScalarScale, int);
  ///@}

  ///@{
  /// As vtkPhaseSpaceVolumeMapper's: under Log10, off (the default) reads the nodes as
  /// log10(rho) values unless the colour function is in log mode; on (ParaView's filter,
  /// whose colour maps are placed at data values) reads them as densities on a log10 axis.
  vtkSetMacro(TransferFunctionNodesAreDensities, bool);
  vtkGetMacro(TransferFunctionNodesAreDensities, bool);
  vtkBooleanMacro(TransferFunctionNodesAreDensities, bool);
  ///@}

  ///@{
  /// Name of the cell array holding the density. Default "Density".
  vtkSetStdStringFromCharMacro(DensityArrayName);
  vtkGetCharFromStdStringMacro(DensityArrayName);
  ///@}

  ///@{
  /// Worker threads; 0 (default) uses every hardware thread.
  vtkSetClampMacro(NumberOfThreads, int, 0, 1024);
  vtkGetMacro(NumberOfThreads, int);
  ///@}

  /**
   * Writes the last output's RGBA composited over `background` (RGB in [0,1]) as an
   * 8-bit PNG, rows in VTK's bottom-to-top order flipped as image viewers expect.
   * Returns false (with an error) when there is no output or the file cannot be written.
   */
  bool WritePNG(const char* fileName, double r = 0.0, double g = 0.0, double b = 0.0);

  /**
   * Fills `property` with DarkSheet's default look for a phase-space mesh of mean density
   * `meanDensity` (code units) and Lagrangian spacing `spacing`: on log10(rho), from a
   * little below the mean to 10^3.5 times it, a black-purple-orange-white ramp with an
   * opacity ramp that leaves voids clear and shows sheets, filaments and halos. The opacity
   * unit distance is the Lagrangian spacing. Use with ScalarScale = Log10.
   */
  static void SetupDefaultTransferFunctions(
    vtkVolumeProperty* property, double meanDensity, double spacing);

  ///@{
  /// The processes whose pieces are rendered together (default: the global controller).
  /// Null, or a controller with one process, makes the filter local to this process.
  virtual void SetController(vtkMultiProcessController*);
  vtkGetObjectMacro(Controller, vtkMultiProcessController);
  ///@}

  /// Also checks the camera and the volume property.
  vtkMTimeType GetMTime() override;

protected:
  vtkPhaseSpaceReferenceRenderer();
  vtkCamera* OwnCamera();
  vtkVolumeProperty* OwnVolumeProperty();
  ~vtkPhaseSpaceReferenceRenderer() override;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  vtkCamera* Camera = nullptr;
  vtkVolumeProperty* VolumeProperty = nullptr;
  int ImageSize[2] = { 512, 512 };
  int Mode = EmissionAbsorption;
  int ScalarScale = Log10;
  bool TransferFunctionNodesAreDensities = false;
  std::string DensityArrayName = "Density";
  int NumberOfThreads = 0;
  vtkMultiProcessController* Controller = nullptr;

private:
  std::string RenderPiece(
    const darksheet::ranks::OwnedTets& tets, darksheet::ReferenceImage& image, double& pixel);

  vtkPhaseSpaceReferenceRenderer(const vtkPhaseSpaceReferenceRenderer&) = delete;
  void operator=(const vtkPhaseSpaceReferenceRenderer&) = delete;
};

#endif
