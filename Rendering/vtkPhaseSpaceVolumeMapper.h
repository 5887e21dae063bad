/**
 * @class   vtkPhaseSpaceVolumeMapper
 * @brief   GPU volume mapper for self-intersecting phase-space tetrahedral meshes.
 *
 * Renders a tetrahedral vtkUnstructuredGrid whose cells carry a constant `Density` and may
 * overlap arbitrarily (the multi-stream dark-matter sheet): the density at a point is the
 * sum over all covering tets, which ordinary unstructured volume mappers get wrong. The
 * work is done by DarkSheet's VTK-free GL engine (Engine/PhaseSpaceGLEngine.h):
 * a single-pass k-buffer keeps the K nearest ray/tet events per pixel exactly, events
 * beyond K go into a mass-conserving frustum-aligned voxel grid of GridSlices slices, and
 * a resolve pass composites front to back with the volume property's transfer functions
 * (on Density or log10 Density, ScalarOpacityUnitDistance honoured), stopping at opaque
 * geometry already drawn. ColumnDensity mode draws the projected density (mass map).
 *
 * Meshes from vtkNBodySnapshotReader or vtkZeldovichSource (field data
 * `LagrangianDimensions` etc.) are rebuilt on the GPU from the particles alone; any other
 * tetrahedral grid renders from its connectivity and cell density.
 *
 * Two engines draw the same picture (Engine): the GPU engine above, which needs OpenGL 4.3
 * core (SSBOs, image load/store, geometry shaders; a missing feature is reported once by
 * name and nothing is drawn), and the exact CPU renderer (Core/Render/ReferenceRenderer.h)
 * on all cores, composited into the same framebuffer (vtkPhaseSpaceCPUEngine). Automatic,
 * the default, takes the CPU engine where OpenGL is a software rasterizer (llvmpipe,
 * softpipe, swrast, OSMesa), on which it is faster than the GPU engine emulated on the
 * CPU, or where the GL lacks what the GPU engine needs, and logs which it chose.
 */
#ifndef vtkPhaseSpaceVolumeMapper_h
#define vtkPhaseSpaceVolumeMapper_h

#include "DarkSheetRenderingModule.h" // for export macro
#include "vtkUnstructuredGridVolumeMapper.h"

#include <memory> // for std::unique_ptr, std::shared_ptr
#include <string> // for std::string

namespace darksheet
{
struct LagrangianBoxSet;
struct RayBrick;
}
class vtkRenderWindow;
class vtkUnstructuredGrid;
class vtkVolumeProperty;

class DARKSHEETRENDERING_EXPORT vtkPhaseSpaceVolumeMapper : public vtkUnstructuredGridVolumeMapper
{
public:
  static vtkPhaseSpaceVolumeMapper* New();
  vtkTypeMacro(vtkPhaseSpaceVolumeMapper, vtkUnstructuredGridVolumeMapper);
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
  enum Engines
  {
    Automatic = 0,
    GPU = 1,
    CPUExact = 2
  };

  ///@{
  /**
   * Which engine renders. Automatic (default): CPUExact when the render window's OpenGL
   * is a software rasterizer (its GL_RENDERER names llvmpipe, softpipe, swrast or OSMesa)
   * or lacks what the GPU engine needs, else GPU; the choice is logged once (vtkLog INFO)
   * and GetEngineInUse() says it. GPU: the k-buffer engine (K, GridSlices and their
   * interactive values apply). CPUExact: the exact CPU renderer on all cores through
   * vtkSMPTools, with the same camera (tiles of magnified screenshots included), transfer
   * function, opaque geometry, ColumnDensity mode, interactive image reduction and level
   * of detail (the GPU engine's blocks and levels); exact whatever the depth complexity
   * (K and GridSlices do not apply).
   */
  vtkSetClampMacro(Engine, int, Automatic, CPUExact);
  vtkGetMacro(Engine, int);
  void SetEngineToAutomatic() { this->SetEngine(Automatic); }
  void SetEngineToGPU() { this->SetEngine(GPU); }
  void SetEngineToCPUExact() { this->SetEngine(CPUExact); }
  ///@}

  ///@{
  /**
   * With the CPU engine, when a GUI turned progressive still frames on for the process
   * (vtkPhaseSpaceStillFrames; off in pvpython and pvbatch), a still render with no
   * finished frame for its view shows a coarse frame at once and computes the full-quality
   * frame in the background; the GUI renders again to show it. Default on; ParaView's
   * representation turns it off while a screenshot is taken, which must be full quality.
   */
  vtkSetMacro(ProgressiveStillFrames, bool);
  vtkGetMacro(ProgressiveStillFrames, bool);
  ///@}

  ///@{
  /**
   * With the GPU engine, a frame of one tile whose ray passes would draw what the last
   * frame's drew (same data, camera, size and quality settings; a colour-map edit) runs the
   * resolve alone on what that frame left, which gives the same image
   * (GPURenderSettings::ReuseRayPasses). Default on; benchmarks turn it off so that every
   * timed frame runs every pass.
   */
  vtkSetMacro(ReuseRayPasses, bool);
  vtkGetMacro(ReuseRayPasses, bool);
  vtkBooleanMacro(ReuseRayPasses, bool);
  ///@}

  /// Whether the last render showed the full-quality frame (false: the coarse picture of
  /// a progressive still frame whose full frame is not done yet).
  bool GetLastFrameFinal() const;

  /// The engine the last render used: GPU or CPUExact (Automatic before any render).
  int GetLastEngine() const { return this->LastEngine; }
  /// Its name: "GPU", "CPU exact", or "" before any render.
  const char* GetEngineInUse() const;
  /// Why Automatic chose the engine it chose (empty before it chose).
  const char* GetEngineChoice() const { return this->EngineChoice.c_str(); }
  /// Wall-clock milliseconds of the CPU engine's last rendered frame (frames that only
  /// composite its cached image again, same view and data, keep it).
  double GetLastCPUMilliSeconds() const;

  ///@{
  /// k-buffer depth in events per pixel (each tet chord is 2 events). Default 16.
  vtkSetClampMacro(K, int, 1, 8192);
  vtkGetMacro(K, int);
  ///@}

  ///@{
  /// Depth slices of the overflow voxel grid (W x H x 24 bytes each). Default 64: about
  /// 45 dB against the exact reference on a 64^3 z = 1 run, 36 dB on 256^3; 192 slices
  /// give 40 dB on 256^3.
  vtkSetClampMacro(GridSlices, int, 1, 1024);
  vtkGetMacro(GridSlices, int);
  ///@}

  ///@{
  /**
   * Used instead of K and GridSlices for interactive renders: those whose render window
   * asks for an update rate of at least 1 frame per second (VTK's interactors and
   * ParaView's interactive renders do; still renders ask for far less). Defaults 4 and 16.
   */
  vtkSetClampMacro(InteractiveK, int, 1, 8192);
  vtkGetMacro(InteractiveK, int);
  vtkSetClampMacro(InteractiveGridSlices, int, 1, 1024);
  vtkGetMacro(InteractiveGridSlices, int);
  ///@}

  ///@{
  /**
   * Level of detail for meshes with Lagrangian field data: per node of an octree of
   * Lagrangian blocks (16^3 cells down to 2^3), the coarsest stride 2^l whose cells
   * project to at most this many (window) pixels.
   * LodPixelError is for still renders (default 0: full resolution), InteractiveLodPixelError
   * for interactive ones (default 8; at image reduction r at least 2 r, since a reduced
   * frame cannot show cells under 2 of its pixels; 0 keeps full resolution).
   */
  vtkSetClampMacro(LodPixelError, double, 0.0, 1e6);
  vtkGetMacro(LodPixelError, double);
  vtkSetClampMacro(InteractiveLodPixelError, double, 0.0, 1e6);
  vtkGetMacro(InteractiveLodPixelError, double);
  ///@}

  ///@{
  /**
   * Interactive renders draw at 1/r of the window's resolution per axis (r x r pixels per
   * rendered pixel, each on its centre's ray) and magnify the result bilinearly, as VTK's
   * own volume mappers do with their image sample distance. r >= 1: that reduction.
   * 0 (default): automatic. A coarsening factor c follows the GPU time (with the CPU
   * engine: the CPU time) of the previous
   * interactive frames so that frames take about 1 / DesiredUpdateRate seconds; r = c up
   * to MaximumInteractiveImageReduction (8 by default), and beyond it the level of detail
   * coarsens instead: the LOD error, max(InteractiveLodPixelError, 2 r), is multiplied by
   * c / r_max, up to MaximumInteractiveLodPixelError (256 by default). Still renders are
   * always full resolution at LodPixelError.
   */
  vtkSetClampMacro(InteractiveImageReduction, int, 0, 64);
  vtkGetMacro(InteractiveImageReduction, int);
  vtkSetClampMacro(MaximumInteractiveImageReduction, int, 1, 64);
  vtkGetMacro(MaximumInteractiveImageReduction, int);
  vtkSetClampMacro(MaximumInteractiveLodPixelError, double, 0.0, 1e6);
  vtkGetMacro(MaximumInteractiveLodPixelError, double);
  ///@}

  /// The reduction and LOD pixel error the last render used (1 and LodPixelError for
  /// still renders).
  int GetLastImageReduction() const;
  double GetLastLodPixelError() const;
  /// The exact CPU engine's last frame with level of detail: how many octree blocks of the
  /// Lagrangian grid (on the box path: of the boxes' octrees) it drew at `level` (0 full
  /// resolution up to 4); 0 for every level when that frame was full resolution, or before
  /// any.
  vtkIdType GetLastLodLevelCount(int level) const;

  ///@{
  /// GPU memory the k-buffer and voxel grid may take; larger images are rendered tile by
  /// tile (identical result). Default 512 MiB.
  vtkSetMacro(MemoryBudgetMiB, int);
  vtkGetMacro(MemoryBudgetMiB, int);
  ///@}

  ///@{
  /// EmissionAbsorption (default) or ColumnDensity (projected density, emission only).
  vtkSetClampMacro(Mode, int, EmissionAbsorption, ColumnDensity);
  vtkGetMacro(Mode, int);
  ///@}

  ///@{
  /// Transfer functions on rho (Linear) or log10(rho) (Log10, default).
  vtkSetClampMacro(ScalarScale, int, Linear, Log10);
  vtkGetMacro(ScalarScale, int);
  ///@}

  ///@{
  /**
   * How the volume property's node positions read under ScalarScale Log10. Off (the
   * default): as log10(rho) values, unless the colour function is in log mode
   * (VTK_CTF_LOG10), whose nodes are densities. On (ParaView's representation: its
   * colour-map editor places nodes at data values): as densities, both functions
   * interpolated on a log10 axis whatever their own log modes.
   */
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
  /**
   * When on, the volume property's transfer functions are ignored and DarkSheet's
   * "cosmic-web" preset is used on log10(Density), placed around the mesh's mean density
   * (field data MeanDensity, else the median cell density) with the Lagrangian spacing
   * as opacity unit distance: a first image that shows sheets, filaments and halos for any
   * snapshot. Default off (the volume property rules); ParaView's representation starts
   * with it on.
   */
  vtkSetMacro(UsePresetTransferFunction, bool);
  vtkGetMacro(UsePresetTransferFunction, bool);
  vtkBooleanMacro(UsePresetTransferFunction, bool);

  /**
   * The vtkLogger verbosity of the per-frame log line (engine, size, tiles, GPU bytes):
   * ParaView's representation sets its rendering verbosity
   * (PARAVIEW_LOG_RENDERING_VERBOSITY), so that distributed runs show each rank's frames.
   * Default: vtkLogger::VERBOSITY_TRACE.
   */
  vtkSetMacro(FrameLogVerbosity, int);
  vtkGetMacro(FrameLogVerbosity, int);
  ///@}

  ///@{
  /**
   * The brick of this rank in a distributed render (ParaView's ordered compositing: one
   * axis-aligned box per rank, the ranks' images composited front to back by IceT). Only
   * the part of each ray inside the brick is integrated, so the ranks' segments are
   * consecutive and their "over" equals the single-process image (Core/Render/RayBrick.h);
   * the rank must hold every tet that meets its brick. Bounds are xmin, xmax, ymin, ymax,
   * zmin, zmax; +-infinity for faces on the outside of all bricks. Emission-absorption
   * only (column-density images are summed by the mass map filters instead). Both engines.
   * Default: none (the whole ray).
   */
  void SetBrick(const double bounds[6]);
  void RemoveBrick();
  bool GetBrick(double bounds[6]) const;
  ///@}

#ifndef __VTK_WRAP__
  ///@{
  /**
   * Lagrangian boxes with implicit tets (Core/Mesh/LagrangianBoxes.h) to render instead of
   * the input: the Phase Space Volume representation's path for particle pieces (the
   * reader or source with BuildMesh off), on several ranks every box meeting the rank's
   * brick. The set is shared, not copied. With LodPixelError (InteractiveLodPixelError) > 0
   * both engines draw the blocks of each box's octree at the coarsest levels whose cells
   * project to at most that many pixels (Core/Mesh/BoxLod.h: the choice depends on the box
   * and the camera only, so all ranks agree), the same tets. The exact CPU engine renders
   * the boxes through TetMeshView's box mode (its LOD frames through an explicit mesh of the
   * chosen tets), the GPU engine from the
   * boxes' points, uploaded once (PhaseSpaceGLEngine::SetLagrangianBoxes). `meanDensity`
   * places the preset transfer function (the pieces' field data MeanDensity; the input has
   * none).
   */
  void SetLagrangianBoxes(
    std::shared_ptr<const darksheet::LagrangianBoxSet> boxes, double meanDensity);
  void RemoveLagrangianBoxes();
  bool HasLagrangianBoxes() const;
  ///@}
#endif

  /// The last error (empty when the last render worked), e.g. a missing GL feature.
  const char* GetLastError() const { return this->LastError.c_str(); }

  /// Which k-buffer synchronisation the GPU uses ("interlock (ARB)", "atomic spin lock").
  const char* GetSynchronisation() const { return this->Synchronisation.c_str(); }

  /// Whether this render window's context has what the mapper needs (renders nothing).
  int IsSupported(vtkRenderWindow* window);

  void Render(vtkRenderer* renderer, vtkVolume* volume) override;
  /// The input's bounds, or with Lagrangian boxes the union of their unwrapped bounds.
  double* GetBounds() override;
  void GetBounds(double bounds[6]) override { this->Superclass::GetBounds(bounds); }
  void ReleaseGraphicsResources(vtkWindow* window) override;

protected:
  vtkPhaseSpaceVolumeMapper();
  ~vtkPhaseSpaceVolumeMapper() override;

  int K = 16;
  int GridSlices = 64;
  int InteractiveK = 4;
  int InteractiveGridSlices = 16;
  double LodPixelError = 0.0;
  double InteractiveLodPixelError = 8.0;
  int InteractiveImageReduction = 0;
  int MaximumInteractiveImageReduction = 8;
  double MaximumInteractiveLodPixelError = 256.0;
  int MemoryBudgetMiB = 512;
  int Mode = EmissionAbsorption;
  int ScalarScale = Log10;
  bool TransferFunctionNodesAreDensities = false;
  std::string DensityArrayName = "Density";
  bool UsePresetTransferFunction = false;
  int FrameLogVerbosity = 9; // vtkLogger::VERBOSITY_TRACE
  int Engine = Automatic;
  bool ProgressiveStillFrames = true;
  bool ReuseRayPasses = true;
  bool HasBrick = false;
  double Brick[6] = { 0, 0, 0, 0, 0, 0 };

private:
  vtkPhaseSpaceVolumeMapper(const vtkPhaseSpaceVolumeMapper&) = delete;
  void operator=(const vtkPhaseSpaceVolumeMapper&) = delete;

  struct vtkInternals;
  int ChooseEngine(vtkRenderWindow* window);
  /// The transfer function's scale code for the engines' change checks (-2: the preset)
  /// and the time it last changed (the input's for the preset, the property's otherwise).
  int TransferFunctionScaleCode() const;
  vtkMTimeType TransferFunctionTime(vtkUnstructuredGrid* input, vtkVolumeProperty* property) const;
  bool UpdateGPUData(vtkUnstructuredGrid* input, vtkVolume* volume);
  /// The brick both engines clip to this frame (disabled without one, or in column mode).
  darksheet::RayBrick FrameBrick() const;
  void RenderCPU(vtkRenderer* renderer, vtkVolume* volume, vtkUnstructuredGrid* input);
  /// The CPU engine's geometry and transfer function for this frame, from the box set or
  /// the input (converted again only when they changed). False with LastError set.
  bool UpdateCPUData(vtkUnstructuredGrid* input, vtkVolume* volume);
  std::unique_ptr<vtkInternals> Internals;
  int LastEngine = Automatic;
  std::string EngineChoice;
  std::string LastError;
  std::string Synchronisation;
};

#endif
