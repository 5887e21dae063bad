/**
 * @class   vtkPhaseSpaceCPUEngine
 * @brief   The exact CPU engine behind vtkPhaseSpaceVolumeMapper (Engine = CPUExact).
 *
 * Renders the mapper's frame with DarkSheet's exact CPU reference renderer
 * (Core/Render/ReferenceRenderer.h) on all cores (vtkSMPTools, or the renderer's own
 * threads where vtkSMPTools' backend is Sequential) and composites the result
 * into VTK's framebuffer like the GPU engine: premultiplied RGBA blended (ONE,
 * ONE_MINUS_SRC_ALPHA) over the renderer's (tiled) viewport, through a float texture and a
 * full-screen quad. What it honours, as the GPU engine does:
 *  - VTK's camera as it stands, WindowCenter included (tiles of a magnified screenshot are
 *    rendered as their region of the on-axis image, UnfoldWindowCenter);
 *  - opaque geometry: VTK's depth buffer is read back and each pixel's window depth is
 *    turned into the ray parameter where its ray stops (RayEnd), through the inverse of
 *    the camera's composite projection;
 *  - interactive image reduction: a frame of ceil(W / r) x ceil(H / r) pixels on the rays
 *    through their centres, magnified bilinearly (the GPU engine's RenderReduced);
 *  - level of detail for Lagrangian meshes: the blocks and levels the GPU engine selects
 *    (Core/Mesh/LagrangianLod.h), their tets built as the GPU builds them
 *    (PhaseSpaceLodMesh.h) and rendered exactly; for Lagrangian boxes the same with each box
 *    the root of its own octree (Core/Mesh/BoxLod.h);
 *  - ColumnDensity mode: the column through the transfer function, as the GPU engine
 *    shows it on screen (opaque geometry does not cut columns in either engine).
 * The image is cached: a frame whose camera, viewport, mesh, transfer function, mode,
 * reduction and opaque depth are those of the last one is composited again without
 * rendering.
 *
 * Not wrapped: a helper of the mapper, speaking the core's types.
 */
#ifndef vtkPhaseSpaceCPUEngine_h
#define vtkPhaseSpaceCPUEngine_h

#include "Core/Mesh/TetMeshView.h"        // for darksheet::TetMeshView
#include "Core/Render/RayBrick.h"         // for darksheet::RayBrick
#include "Core/Render/RenderTypes.h"      // for darksheet::TransferFunction
#include "Core/Render/TransferFunction.h" // for darksheet::TransferFunction

#include "vtkType.h" // for vtkMTimeType

#include <memory> // for std::unique_ptr, std::shared_ptr
#include <string> // for std::string
#include <vector> // for std::vector

namespace darksheet
{
struct LagrangianBoxSet;
}
class vtkCamera;
class vtkOpenGLRenderWindow;
class vtkRenderer;
class vtkUnstructuredGrid;
class vtkWindow;

class vtkPhaseSpaceCPUEngine
{
public:
  vtkPhaseSpaceCPUEngine();
  ~vtkPhaseSpaceCPUEngine();
  vtkPhaseSpaceCPUEngine(const vtkPhaseSpaceCPUEngine&) = delete;
  vtkPhaseSpaceCPUEngine& operator=(const vtkPhaseSpaceCPUEngine&) = delete;

  /// The mesh (kept as a view of the input's arrays: the input must outlive the frames
  /// rendered from it). Throws darksheet::Error like vtkPhaseSpaceCoreBridge::ViewTetMesh.
  void SetMesh(vtkUnstructuredGrid* input, const std::string& densityName);
  /// Or a set of Lagrangian boxes with implicit tets (TetMeshView's box mode), shared with
  /// the caller. With a LodPixelError > 0 a frame draws each box at the level its cells
  /// allow for the camera (Core/Mesh/BoxLod.h); the tree of the boxes is built at the first
  /// such frame.
  void SetBoxes(std::shared_ptr<const darksheet::LagrangianBoxSet> boxes);
  void SetTransferFunction(const darksheet::TransferFunction& transferFunction);

  struct Frame
  {
    darksheet::RenderMode Mode = darksheet::RenderMode::EmissionAbsorption;
    int ImageReduction = 1; ///< >= 1; ignored for an off-axis (WindowCenter) camera
    /// > 0: the level of detail of Lagrangian meshes (output pixels per cell); 0 exact.
    double LodPixelError = 0.0;
    /// A progressive still frame (ImageReduction 1, on-axis camera): shows the full frame
    /// when the background job finished it for this view, else a coarse frame at
    /// CoarseImageReduction (and the frame's LodPixelError), drawn at once, while the job
    /// computes the full frame (Engine/Control/ProgressiveStillFrame.h). Other frames
    /// cancel the job.
    bool Progressive = false;
    int CoarseImageReduction = 8;
    /// The rank's brick in a distributed render (Core/Render/RayBrick.h): only the part of
    /// each ray inside it is integrated. Emission-absorption only.
    darksheet::RayBrick Brick;
  };

  /// Renders the renderer's view and composites it into the bound draw framebuffer at the
  /// renderer's tiled viewport. False with `error` set when it could not (bad camera,
  /// transfer function, mesh); GL state it changes is restored through VTK's state cache.
  bool Render(
    vtkRenderer* renderer, vtkOpenGLRenderWindow* window, const Frame& frame, std::string& error);

  /// Wall-clock milliseconds of the last frame rendered (a frame that reused the cached
  /// image keeps it), and the number of frames rendered so far.
  double GetLastMilliSeconds() const { return this->LastMilliSeconds; }
  unsigned long long GetFrameNumber() const { return this->FrameNumber; }
  /// Whether the last Render reused the cached image.
  bool GetLastFrameCached() const { return this->LastFrameCached; }
  /// Tets the last rendered frame drew (fewer than the mesh's with level of detail).
  std::size_t GetLastTetCount() const { return this->LastTetCount; }
  /// Per level 0..MaxLodLevels, the octree blocks (of the grid, or of the boxes of a box
  /// set) the last frame's level of detail drew at that level; empty when the last frame
  /// was full resolution.
  const std::vector<std::size_t>& GetLastLodLevelCounts() const;
  /// Whether the last Render showed the full-quality frame (false: a progressive frame's
  /// coarse picture).
  bool GetLastFrameFinal() const { return this->LastFrameFinal; }

  void ReleaseGraphicsResources(vtkWindow* window);

private:
  struct vtkInternals;
  std::unique_ptr<vtkInternals> Internals;
  double LastMilliSeconds = 0.0;
  unsigned long long FrameNumber = 0;
  bool LastFrameCached = false;
  std::size_t LastTetCount = 0;
  bool LastFrameFinal = true;

  bool RenderProgressive(vtkOpenGLRenderWindow* window, vtkCamera* vtkcamera,
    const darksheet::Camera& camera, int width, int height, const Frame& frame,
    const std::vector<float>& depth);
};

#endif
