/**
 * @class   vtkPhaseSpaceVolumeRepresentation
 * @brief   ParaView's "Phase Space Volume" representation of a phase-space mesh.
 *
 * ParaView's unstructured-grid volume representation with DarkSheet's
 * vtkPhaseSpaceVolumeMapper registered and made active, so that overlapping tetrahedra
 * (the multi-stream dark-matter sheet) are composited with their summed density. All the
 * usual volume properties (colour map, opacity function, ScalarOpacityUnitDistance) apply;
 * K, GridSlices, Mode and ScalarScale are forwarded to the mapper.
 *
 * Two paths, chosen by the input and agreed by every rank:
 *  - a mesh with cells: ParaView redistributes the tets for ordered compositing, every
 *    rank getting every tet that meets its brick of the view's kd cuts (the superclass's
 *    path);
 *  - a Lagrangian particle piece (reader or source with BuildMesh off: no cells, the
 *    slab's particles and ghost plane; PhaseSpaceParticlePiece.h): the representation cuts
 *    its slab into Lagrangian boxes with implicit tets, computes its own kd bricks and
 *    moves the boxes to the ranks whose bricks they meet (PhaseSpaceBoxDistribution.h),
 *    then reports its brick as its geometry bounds so that the view orders the ranks by
 *    these bricks and moves nothing. The mapper renders the box set.
 * On several ranks the reader's or the source's own tet pieces (BuildMesh on, shown
 * directly) take the box path too, from the particle piece their points start with
 * (TetPiecesAsBoxes): the same tets, without ParaView's redistributed copy of them (about
 * 190 bytes per particle per rank) and with the box path's level of detail. Other meshes,
 * and tets coloured by another array than their Density, take ParaView's path.
 * On several ranks each mapper clips its rays to the rank's brick (ClipToBrick).
 */
#ifndef vtkPhaseSpaceVolumeRepresentation_h
#define vtkPhaseSpaceVolumeRepresentation_h

#include "DarkSheetRepresentationModule.h" // for export macro
#include "vtkNew.h"                        // for vtkNew
#include "vtkUnstructuredGridVolumeRepresentation.h"

#include <memory> // for std::unique_ptr

class vtkMultiProcessController;
class vtkPhaseSpaceVolumeMapper;
class vtkPVRenderView;
class vtkUnstructuredGrid;
struct PhaseSpaceBoxDistribution;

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
  ///@{
  /// The Lagrangian boxes' edge in cells on the box path (0, the default: automatic,
  /// ChooseBoxEdge). A debugging and benchmarking knob: it trades the boxes' shared
  /// corner layer against their duplication across bricks.
  void SetLagrangianBoxEdge(int cells);
  vtkGetMacro(LagrangianBoxEdge, int);
  ///@}
  ///@{
  /// On several ranks, whether a tet piece that comes straight from DarkSheet's reader or
  /// Zel'dovich source (BuildMesh on) and is coloured by its Density (or by nothing) is
  /// drawn through the box path from its leading particles (default on), or its tets are
  /// redistributed by ParaView (off: the general path, which holds a second copy of the
  /// tets and draws them without level of detail).
  void SetTetPiecesAsBoxes(bool asBoxes);
  vtkGetMacro(TetPiecesAsBoxes, bool);
  ///@}

  /// The superclass's (ParaView's ColorArrayName), and a re-execution at the next update
  /// when the new colour array changes whether a tet piece is drawn as boxes.
  using Superclass::SetInputArrayToProcess;
  void SetInputArrayToProcess(
    int idx, int port, int connection, int fieldAssociation, const char* name) override;
  void SetMode(int mode);
  void SetScalarScale(int scale);
  void SetUsePresetTransferFunction(bool preset);
  ///@}

  vtkPhaseSpaceVolumeMapper* GetPhaseSpaceMapper();

  /// Whether the last update took the Lagrangian box path (every rank's input a particle
  /// piece), and this rank's boxes, tets and the bytes of their points (0 otherwise).
  bool GetBoxMode() const;
  vtkIdType GetNumberOfBoxes() const;
  vtkIdType GetNumberOfBoxTets() const;
  vtkIdType GetBoxPointBytes() const;

  /// In the box path: a stand-in for the tets, two vertices at the corners of the data
  /// bounds with a cell Density holding the least and greatest density of this rank's
  /// tets. ParaView gathers this as the represented data information: its colour-array
  /// list then offers Density, and its colour map rescales to the tets' range (the input,
  /// a particle piece, has neither cells nor a Density). Otherwise the superclass's.
  vtkDataObject* GetRenderedDataObject(int port) override;

  /// Before each render of its view: a screenshot (vtkPVView::GetInCaptureScreenshot) is
  /// always a full-quality frame, never a progressive one's coarse picture.
  int ProcessViewRequest(
    vtkInformationRequestKey* request, vtkInformation* inInfo, vtkInformation* outInfo) override;

protected:
  vtkPhaseSpaceVolumeRepresentation();
  ~vtkPhaseSpaceVolumeRepresentation() override;

  bool ClipToBrick = true;
  int LagrangianBoxEdge = 0;
  bool TetPiecesAsBoxes = true;
  bool WarnedColumnAcrossRanks = false;
  bool WarnedFXAAAcrossRanks = false;
  bool WarnedCutsDiffer = false;

  /// The superclass's, then the box path's collective step (every rank, every update).
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  /// Recognises a particle piece on every rank and distributes its boxes (again only when
  /// some rank's input changed), or clears them.
  void UpdateBoxes(vtkDataObject* input);
  void DistributeBoxesOf(
    vtkMultiProcessController* controller, vtkDataObject* input, bool tetPiecesAsBoxes);
  /// Whether this rank may read its input's tet piece as a particle piece (see
  /// TetPiecesAsBoxes): on, several ranks, the input straight from a DarkSheet source and
  /// the density drawn being the tets' own Density.
  bool MayDrawTetPieceAsBoxes(vtkMultiProcessController* controller);
  /// The array ParaView colours by (ColorArrayName), or null when nothing is coloured.
  const char* ColourArrayName();
  /// In the box path: this rank's brick as its ordered-compositing bounds.
  void ReportBrick(vtkInformation* inInfo);

  /// This rank's brick of the view's ordered-compositing cuts to the mapper (or none).
  void UpdateBrick(vtkPVRenderView* view);
  /// Once, on rank 0, when the view that renders on several ranks has FXAA on.
  void WarnAboutFXAA(vtkPVRenderView* view);

  /// The superclass's, then, when nothing is coloured and the preset transfer function is
  /// on, the mapper's density array as the scalars ParaView's volume prop checks before it
  /// draws (vtkPVLODVolume::CanRender). The mapper draws the density in any case; a
  /// particle piece (no cells) offers ParaView no cell array to colour by, so without this
  /// its volume would never be drawn from the GUI.
  void UpdateMapperParameters() override;

private:
  vtkPhaseSpaceVolumeRepresentation(const vtkPhaseSpaceVolumeRepresentation&) = delete;
  void operator=(const vtkPhaseSpaceVolumeRepresentation&) = delete;

  vtkNew<vtkPhaseSpaceVolumeMapper> Mapper;
  /// The box path's boxes and bricks (empty outside it).
  std::unique_ptr<PhaseSpaceBoxDistribution> Distribution;
  /// What the view delivers in the box path instead of the particles: nothing (the box
  /// set is the representation's only copy of the positions besides its input).
  vtkNew<vtkUnstructuredGrid> NoGeometry;
  /// What GetRenderedDataObject gives in the box path.
  vtkNew<vtkUnstructuredGrid> DensityStandIn;
  /// The input the boxes were cut from, and its MTime then.
  vtkDataObject* DistributedInput = nullptr;
  vtkMTimeType DistributedInputTime = 0;
  int DistributedBoxEdge = 0;
  bool DistributedTetPiecesAsBoxes = false;
};

#endif
