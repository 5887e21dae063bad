/**
 * @class   vtkPhaseSpaceCoreBridge
 * @brief   Converts VTK objects into DarkSheet's VTK-free core and engine types.
 *
 * One place for the conversions that the reference renderer and the GPU mapper share, so
 * that both see exactly the same camera, transfer-function tables and mesh: vtkCamera ->
 * darksheet::Camera, vtkVolumeProperty -> darksheet::TransferFunction (4096-entry tables
 * over the union of the colour and opacity node ranges), and a tetrahedral
 * vtkUnstructuredGrid -> darksheet::TetMeshView (zero-copy for float points), plus the
 * Lagrangian field data that lets a GPU rebuild the mesh from the particles alone.
 */
#ifndef vtkPhaseSpaceCoreBridge_h
#define vtkPhaseSpaceCoreBridge_h

#include "DarkSheetRenderingModule.h" // for export macro
#include "vtkObject.h"

#include "Core/Mesh/TetMeshView.h"   // for darksheet::TetMeshView
#include "Core/Render/RenderTypes.h" // for darksheet::Camera, TransferFunction

#include <array>
#include <string>
#include <vector>

namespace darksheet
{
class PhaseSpaceGLEngine;
}
class vtkCamera;
class vtkUnstructuredGrid;
class vtkVolumeProperty;

class DARKSHEETRENDERING_EXPORT vtkPhaseSpaceCoreBridge : public vtkObject
{
public:
  static vtkPhaseSpaceCoreBridge* New();
  vtkTypeMacro(vtkPhaseSpaceCoreBridge, vtkObject);

  static constexpr int TransferFunctionTableSize = 4096;

  /// vtkCamera semantics, with the view angle made vertical if the camera uses a
  /// horizontal one (`aspect` = width / height of the image).
  static darksheet::Camera ConvertCamera(vtkCamera* camera, double aspect);

  /// Tables of the property's component-0 colour and scalar-opacity functions. Under Log10
  /// their nodes are log10(rho) values unless the colour function is in log mode; with
  /// `nodesAreDensities` (ParaView's colour maps, placed at data values) they are densities
  /// and both functions are interpolated on a log10 axis, whatever their own log modes.
  static darksheet::TransferFunction ConvertTransferFunction(
    vtkVolumeProperty* property, darksheet::ScalarScale scale, bool nodesAreDensities = false);

  /// A view of the input as the core's tet mesh. Throws darksheet::Error unless every
  /// cell is a tetrahedron and `densityName` is a float cell array. Double points are
  /// copied into `pointCopy`.
  static darksheet::TetMeshView ViewTetMesh(
    vtkUnstructuredGrid* input, const std::string& densityName, std::vector<float>& pointCopy);

  /// The Lagrangian description a reader or the Zel'dovich source put in the field data.
  struct LagrangianInfo
  {
    bool Valid = false;
    std::array<int, 3> Dims{ 0, 0, 0 };
    double BoxSize[3] = { 0, 0, 0 };
    double TetrahedronMass = 0.0;
  };
  static LagrangianInfo GetLagrangianInfo(vtkUnstructuredGrid* input);

  /// DarkSheet's "cosmic-web" preset for this mesh: placed at its field data MeanDensity
  /// (else the median of `densityName`), opacity unit distance the Lagrangian spacing
  /// (else the cube root of the mean cell volume, from the bounds and the cell count).
  static darksheet::TransferFunction PresetTransferFunction(
    vtkUnstructuredGrid* input, const std::string& densityName);
  /// The same preset from the mean density and the Lagrangian spacing themselves (what a
  /// Lagrangian box set has instead of an input mesh).
  static darksheet::TransferFunction PresetTransferFunction(double meanDensity, double spacing);

  /// Hands the mesh to the GPU engine: the Lagrangian particles alone when the field data
  /// allows it (tets rebuilt on the GPU), else points, connectivity and `densityName`.
  /// Throws darksheet::Error like ViewTetMesh. `pointCopy` must outlive the call only.
  static void UploadGeometry(darksheet::PhaseSpaceGLEngine& engine, vtkUnstructuredGrid* input,
    const std::string& densityName, std::vector<float>& pointCopy);

protected:
  vtkPhaseSpaceCoreBridge() = default;
  ~vtkPhaseSpaceCoreBridge() override = default;

private:
  vtkPhaseSpaceCoreBridge(const vtkPhaseSpaceCoreBridge&) = delete;
  void operator=(const vtkPhaseSpaceCoreBridge&) = delete;
};

#endif
