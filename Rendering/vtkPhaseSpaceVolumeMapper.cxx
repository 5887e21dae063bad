#include "vtkPhaseSpaceVolumeMapper.h"

#include "vtkBoundingBox.h"
#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkFloatArray.h"
#include "vtkLogger.h"
#include "vtkMath.h"
#include "vtkMatrix4x4.h"
#include "vtkObjectFactory.h"
#include "vtkOpenGLError.h"
#include "vtkOpenGLRenderWindow.h"
#include "vtkOpenGLState.h"
#include "vtkPhaseSpaceCPUEngine.h"
#include "vtkPhaseSpaceCoreBridge.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPoints.h"
#include "vtkRenderer.h"
#include "vtkTextureObject.h"
#include "vtkUnstructuredGrid.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtk_glew.h" // only for the GL enum names passed to vtkOpenGLState

#include "Core/Common/Error.h"
#include "Core/Mesh/LagrangianBoxes.h"
#include "Core/Mesh/LagrangianLod.h"
#include "GL/GLCapabilityProbe.h"
#include "InteractiveCoarsening.h"
#include "PhaseSpaceGLEngine.h"
#include "StillFrameJob.h"

#include <algorithm>
#include <cctype>
#include <sstream>
#include <vector>

vtkStandardNewMacro(vtkPhaseSpaceVolumeMapper);

namespace
{

/// What an engine was last given, so that the mesh and the transfer function are converted
/// again only when they changed. The transfer function's scale code is -2 for the preset,
/// else the scale plus 2 where nodes are densities (TransferFunctionNodesAreDensities),
/// so switching between the preset and the property always converts again.
struct EngineInputs
{
  vtkUnstructuredGrid* Geometry = nullptr;
  vtkMTimeType GeometryTime = 0;
  vtkMTimeType TransferFunctionTime = 0;
  int TransferFunctionScale = -1;

  bool GeometryChanged(vtkUnstructuredGrid* input) const
  {
    return this->Geometry != input || this->GeometryTime < input->GetMTime();
  }
  void GeometryTaken(vtkUnstructuredGrid* input)
  {
    this->Geometry = input;
    this->GeometryTime = input->GetMTime();
  }
  bool TransferFunctionChanged(vtkMTimeType time, int scale) const
  {
    return this->TransferFunctionTime < time || this->TransferFunctionScale != scale;
  }
  void TransferFunctionTaken(vtkMTimeType time, int scale)
  {
    this->TransferFunctionTime = time;
    this->TransferFunctionScale = scale;
  }
};

} // namespace

struct vtkPhaseSpaceVolumeMapper::vtkInternals
{
  std::unique_ptr<darksheet::PhaseSpaceGLEngine> Engine{ new darksheet::PhaseSpaceGLEngine };
  bool Initialized = false;
  bool InitializationFailed = false;
  vtkSmartPointer<vtkTextureObject> OpaqueDepth;
  EngineInputs GPUInputs;
  std::vector<float> PointCopy;
  // Image reduction and LOD error of each frame (Engine/Control/InteractiveCoarsening.h):
  // it remembers the coarsening of the last interactive frames by engine frame number, as
  // the engine reads a frame's GPU time a frame or two later.
  darksheet::InteractiveCoarsening Coarsening;

  // The CPU engine and what it was last given.
  vtkPhaseSpaceCPUEngine CPU;
  EngineInputs CPUInputs;
  /// The window Automatic chose for (it probes each window once) and its choice.
  vtkRenderWindow* ChoiceWindow = nullptr;
  int Choice = vtkPhaseSpaceVolumeMapper::Automatic;
  /// The engine of the previous frame: the coarsening restarts when it changes.
  int PreviousEngine = vtkPhaseSpaceVolumeMapper::Automatic;

  // The Lagrangian box set drawn instead of the input (SetLagrangianBoxes), when set; the
  // one the CPU engine holds; the union of its boxes' unwrapped bounds.
  std::shared_ptr<const darksheet::LagrangianBoxSet> Boxes;
  double BoxesMeanDensity = 0.0;
  vtkTimeStamp BoxesTime;
  std::shared_ptr<const darksheet::LagrangianBoxSet> CPUBoxes;
  /// The CPU engine's box blocks per level last logged (a new line only when they change).
  std::vector<std::size_t> LoggedBoxLevels;
  /// The set the GPU engine last uploaded (it keeps no reference to it).
  std::shared_ptr<const darksheet::LagrangianBoxSet> GPUBoxes;
  double BoxesBounds[6] = { 1, -1, 1, -1, 1, -1 };
};

vtkPhaseSpaceVolumeMapper::vtkPhaseSpaceVolumeMapper()
  : Internals(new vtkInternals)
{
}

vtkPhaseSpaceVolumeMapper::~vtkPhaseSpaceVolumeMapper() = default;

namespace
{

vtkMTimeType PropertyTime(vtkVolumeProperty* property)
{
  vtkMTimeType t = property->GetMTime();
  if (property->GetRGBTransferFunction(0))
  {
    t = std::max(t, property->GetRGBTransferFunction(0)->GetMTime());
  }
  if (property->GetScalarOpacity(0))
  {
    t = std::max(t, property->GetScalarOpacity(0)->GetMTime());
  }
  return t;
}

glm::dmat4 ToGlm(vtkMatrix4x4* m)
{
  glm::dmat4 out(1.0);
  for (int r = 0; r < 4; ++r)
  {
    for (int c = 0; c < 4; ++c)
    {
      out[c][r] = m->GetElement(r, c); // glm is column-major
    }
  }
  return out;
}

darksheet::FrameTiming FrameTimingOf(const darksheet::GPUFrameStats& stats)
{
  darksheet::FrameTiming timing;
  timing.FrameNumber = stats.FrameNumber;
  timing.MilliSeconds = stats.MilliSeconds;
  timing.MilliSecondsFrameNumber = stats.MilliSecondsFrameNumber;
  return timing;
}

} // namespace

int vtkPhaseSpaceVolumeMapper::IsSupported(vtkRenderWindow* window)
{
  auto* glWindow = vtkOpenGLRenderWindow::SafeDownCast(window);
  if (!glWindow)
  {
    return 0;
  }
  glWindow->MakeCurrent();
  // The engine's capability probe reads the GL's version, extensions and limits only (no
  // shader is compiled). It may leave GL errors queued (limits a GL lacks), which VTK would
  // blame on its next call.
  std::string error;
  const bool ok = darksheet::PhaseSpaceGLEngine::IsSupported(error);
  vtkOpenGLClearErrorMacro();
  return ok ? 1 : 0;
}

const char* vtkPhaseSpaceVolumeMapper::GetEngineInUse() const
{
  switch (this->LastEngine)
  {
    case GPU:
      return "GPU";
    case CPUExact:
      return "CPU exact";
    default:
      return "";
  }
}

double vtkPhaseSpaceVolumeMapper::GetLastCPUMilliSeconds() const
{
  return this->Internals->CPU.GetLastMilliSeconds();
}

bool vtkPhaseSpaceVolumeMapper::GetLastFrameFinal() const
{
  return this->LastEngine != CPUExact || this->Internals->CPU.GetLastFrameFinal();
}

int vtkPhaseSpaceVolumeMapper::ChooseEngine(vtkRenderWindow* window)
{
  vtkInternals& in = *this->Internals;
  if (this->Engine != Automatic)
  {
    return this->Engine;
  }
  if (in.ChoiceWindow == window && in.Choice != Automatic)
  {
    return in.Choice;
  }
  // The GL's renderer and features (the context is current while VTK renders).
  const GLubyte* name = glGetString(GL_RENDERER);
  const std::string renderer = name ? reinterpret_cast<const char*>(name) : "(unknown)";
  std::string missing;
  const bool supported = darksheet::PhaseSpaceGLEngine::IsSupported(missing);
  vtkOpenGLClearErrorMacro();
  if (darksheet::IsSoftwareRenderer(renderer))
  {
    in.Choice = CPUExact;
    this->EngineChoice = "GL renderer '" + renderer +
      "' is a software rasterizer: the exact CPU engine is faster there";
  }
  else if (!supported)
  {
    in.Choice = CPUExact;
    this->EngineChoice =
      "GL renderer '" + renderer + "' lacks the GPU engine's needs (" + missing + ")";
  }
  else
  {
    in.Choice = GPU;
    this->EngineChoice = "GL renderer '" + renderer + "' has what the GPU engine needs";
  }
  in.ChoiceWindow = window;
  vtkLog(INFO,
    "DarkSheet phase-space mapper: engine Automatic chose "
      << (in.Choice == GPU ? "GPU" : "CPU exact") << ": " << this->EngineChoice);
  return in.Choice;
}

void vtkPhaseSpaceVolumeMapper::Render(vtkRenderer* renderer, vtkVolume* volume)
{
  auto* window = vtkOpenGLRenderWindow::SafeDownCast(renderer->GetRenderWindow());
  vtkUnstructuredGrid* input = vtkUnstructuredGrid::SafeDownCast(this->GetInput());
  vtkInternals& in = *this->Internals;
  const bool boxes = in.Boxes != nullptr;
  if (!window || (boxes ? in.Boxes->NumberOfTets() == 0
                        : !input || input->GetNumberOfCells() == 0))
  {
    return; // nothing here (a rank holding no box leaves IceT a transparent image)
  }
  int engine = this->ChooseEngine(window);
  if (engine == GPU && in.InitializationFailed && this->Engine == Automatic)
  {
    engine = CPUExact; // Automatic: the GPU engine could not start here (reported once)
  }
  if (engine != in.PreviousEngine)
  {
    in.Coarsening.Restart(); // each engine counts its own frames
    in.PreviousEngine = engine;
  }
  this->LastEngine = engine;
  if (engine == CPUExact)
  {
    this->RenderCPU(renderer, volume, input);
    return;
  }
  if (in.InitializationFailed)
  {
    return; // reported once; drawing nothing leaves the scene as it was
  }
  std::string error;
  if (!in.Initialized)
  {
    const bool initialized = in.Engine->Initialize(error);
    // The engine's capability probing may leave GL errors queued; VTK would blame them on
    // its next call, so they are drained here (the engine reports its own failures).
    vtkOpenGLClearErrorMacro();
    if (!initialized)
    {
      in.InitializationFailed = true;
      this->LastError = "Phase-space volume rendering is unavailable: " + error;
      if (this->Engine == Automatic)
      {
        vtkLog(WARNING, << this->LastError << "; Automatic uses the exact CPU engine");
        this->LastEngine = CPUExact;
        this->RenderCPU(renderer, volume, input);
        return;
      }
      vtkErrorMacro(<< this->LastError);
      return;
    }
    in.Initialized = true;
    this->Synchronisation = in.Engine->GetCapabilities().KBufferSynchronisation;
    vtkLog(INFO,
      "DarkSheet phase-space mapper on "
        << in.Engine->GetCapabilities().Renderer
        << ", k-buffer synchronisation: " << this->Synchronisation);
  }

  if (!this->UpdateGPUData(input, volume))
  {
    return;
  }

  int width = 0, height = 0, x = 0, y = 0;
  renderer->GetTiledSizeAndOrigin(&width, &height, &x, &y);
  vtkCamera* camera = renderer->GetActiveCamera();
  const double aspect = static_cast<double>(width) / std::max(height, 1);
  in.Engine->SetCamera(vtkPhaseSpaceCoreBridge::ConvertCamera(camera, aspect));

  darksheet::GPURenderSettings settings;
  settings.Width = width;
  settings.Height = height;
  settings.ViewportX = x;
  settings.ViewportY = y;
  // Interactive renders trade exactness for speed; still renders get full quality.
  const bool interactive = window->GetDesiredUpdateRate() >= 1.0;
  settings.K = interactive ? std::min(this->K, this->InteractiveK) : this->K;
  settings.GridSlices =
    interactive ? std::min(this->GridSlices, this->InteractiveGridSlices) : this->GridSlices;
  // Still renders are full resolution at LodPixelError; interactive ones coarsen to the
  // fixed InteractiveImageReduction or, automatically, to the GPU time of earlier frames.
  darksheet::CoarseningSettings coarseningSettings;
  coarseningSettings.InteractiveImageReduction = this->InteractiveImageReduction;
  coarseningSettings.MaximumInteractiveImageReduction = this->MaximumInteractiveImageReduction;
  coarseningSettings.InteractiveLodPixelError = this->InteractiveLodPixelError;
  coarseningSettings.MaximumInteractiveLodPixelError = this->MaximumInteractiveLodPixelError;
  coarseningSettings.LodPixelError = this->LodPixelError;
  darksheet::CoarseningLevels levels;
  if (interactive)
  {
    darksheet::FrameTiming measured;
    if (coarseningSettings.IsAutomatic())
    {
      in.Engine->PollFrameTime(); // the frame just drawn, if the GPU is done with it
      measured = FrameTimingOf(in.Engine->GetLastFrameStats());
    }
    levels =
      in.Coarsening.ChooseInteractive(coarseningSettings, window->GetDesiredUpdateRate(), measured);
  }
  else
  {
    levels = in.Coarsening.ChooseStill(coarseningSettings);
  }
  settings.ImageReduction = levels.ImageReduction;
  settings.LodPixelError = levels.LodPixelError;
  settings.MemoryBudgetBytes = static_cast<std::size_t>(std::max(this->MemoryBudgetMiB, 1)) << 20;
  settings.Mode = this->Mode == ColumnDensity ? darksheet::RenderMode::ColumnDensity
                                              : darksheet::RenderMode::EmissionAbsorption;
  settings.Brick = this->FrameBrick();
  settings.ReuseRayPasses = this->ReuseRayPasses;

  // Opaque geometry already drawn: copy the depth buffer so rays stop at it.
  vtkOpenGLState* state = window->GetState();
  if (!in.OpaqueDepth)
  {
    in.OpaqueDepth = vtkSmartPointer<vtkTextureObject>::New();
  }
  in.OpaqueDepth->SetContext(window);
  if (in.OpaqueDepth->GetWidth() != static_cast<unsigned int>(width) ||
    in.OpaqueDepth->GetHeight() != static_cast<unsigned int>(height))
  {
    in.OpaqueDepth->AllocateDepth(width, height, vtkTextureObject::Float32);
  }
  in.OpaqueDepth->CopyFromFrameBuffer(x, y, 0, 0, width, height);
  settings.OpaqueDepthTexture = in.OpaqueDepth->GetHandle();
  vtkMatrix4x4* viewProjection = camera->GetCompositeProjectionTransformMatrix(aspect, -1.0, 1.0);
  settings.OpaqueViewProjection = ToGlm(viewProjection);

  const bool ok = in.Engine->Render(settings, error);
  // So that this frame's GPU time, read a frame or two later, is put down to its levels.
  in.Coarsening.FrameRendered(FrameTimingOf(in.Engine->GetLastFrameStats()));
  // For logs of distributed runs (each rank renders its own brick, maybe tile by tile).
  vtkVLogF(static_cast<vtkLogger::Verbosity>(this->FrameLogVerbosity),
    "DarkSheet GPU frame: %dx%d in %d tile(s), %zu GPU bytes",
    width, height, in.Engine->GetLastFrameStats().Tiles,
    in.Engine->GetLastFrameStats().BytesAllocated);
  vtkOpenGLClearErrorMacro();
  // The engine restores what it changes; re-read VTK's cache of the state it touched
  // anyway so that raw GL in the engine can never leave VTK's view of it stale.
  state->ResetGLBlendFuncState();
  state->ResetGLBlendEquationState();
  state->ResetGLDepthMaskState();
  state->ResetGLColorMaskState();
  state->ResetGLViewportState();
  state->ResetGLScissorState();
  state->ResetGLCullFaceState();
  state->ResetGLActiveTexture();
  state->ResetEnumState(GL_BLEND);
  state->ResetEnumState(GL_DEPTH_TEST);
  state->ResetEnumState(GL_CULL_FACE);
  state->ResetEnumState(GL_SCISSOR_TEST);
  state->ResetFramebufferBindings();
  if (!ok)
  {
    this->LastError = error;
    vtkErrorMacro(<< "Phase-space volume rendering failed: " << error);
    return;
  }
  this->LastError.clear();
}

namespace
{

/// The frame's transfer function: the preset for this mesh, or the volume property's.
darksheet::TransferFunction FrameTransferFunction(bool preset, int scale, bool densityNodes,
  vtkUnstructuredGrid* input, const std::string& densityName, vtkVolumeProperty* property)
{
  return preset ? vtkPhaseSpaceCoreBridge::PresetTransferFunction(input, densityName)
                : vtkPhaseSpaceCoreBridge::ConvertTransferFunction(property,
                    scale == vtkPhaseSpaceVolumeMapper::Log10 ? darksheet::ScalarScale::Log10
                                                              : darksheet::ScalarScale::Linear,
                    densityNodes);
}

} // namespace

int vtkPhaseSpaceVolumeMapper::TransferFunctionScaleCode() const
{
  return this->UsePresetTransferFunction
    ? -2
    : this->ScalarScale + (this->TransferFunctionNodesAreDensities ? 2 : 0);
}

vtkMTimeType vtkPhaseSpaceVolumeMapper::TransferFunctionTime(
  vtkUnstructuredGrid* input, vtkVolumeProperty* property) const
{
  return this->UsePresetTransferFunction ? input->GetMTime() : PropertyTime(property);
}

bool vtkPhaseSpaceVolumeMapper::UpdateGPUData(vtkUnstructuredGrid* input, vtkVolume* volume)
{
  vtkInternals& in = *this->Internals;
  try
  {
    // Geometry: upload only when the input (or the box set) changed.
    if (in.Boxes)
    {
      if (in.GPUBoxes != in.Boxes)
      {
        in.Engine->SetLagrangianBoxes(*in.Boxes);
        in.GPUBoxes = in.Boxes;
        in.GPUInputs = EngineInputs(); // the input's mesh is not the engine's any more
      }
    }
    else if (in.GPUBoxes || in.GPUInputs.GeometryChanged(input))
    {
      in.GPUBoxes.reset();
      in.GPUInputs = EngineInputs();
      vtkPhaseSpaceCoreBridge::UploadGeometry(
        *in.Engine, input, this->DensityArrayName, in.PointCopy);
      in.GPUInputs.GeometryTaken(input);
    }
    vtkVolumeProperty* property = volume->GetProperty();
    const int scaleCode = this->TransferFunctionScaleCode();
    const vtkMTimeType tfTime = in.Boxes && this->UsePresetTransferFunction
      ? in.BoxesTime.GetMTime()
      : this->TransferFunctionTime(input, property);
    if (in.GPUInputs.TransferFunctionChanged(tfTime, scaleCode))
    {
      in.Engine->SetTransferFunction(in.Boxes && this->UsePresetTransferFunction
          ? vtkPhaseSpaceCoreBridge::PresetTransferFunction(
              in.BoxesMeanDensity, in.Boxes->BoxSize[0] / in.Boxes->Grid.Dims[0])
          : FrameTransferFunction(this->UsePresetTransferFunction, this->ScalarScale,
              this->TransferFunctionNodesAreDensities, input, this->DensityArrayName, property));
      in.GPUInputs.TransferFunctionTaken(tfTime, scaleCode);
    }
  }
  catch (const darksheet::Error& e)
  {
    this->LastError = e.what();
    vtkErrorMacro(<< e.what());
    return false;
  }
  return true;
}

bool vtkPhaseSpaceVolumeMapper::UpdateCPUData(vtkUnstructuredGrid* input, vtkVolume* volume)
{
  vtkInternals& in = *this->Internals;
  try
  {
    // The geometry and the transfer function: converted again only when they changed.
    if (in.Boxes)
    {
      if (in.CPUBoxes != in.Boxes)
      {
        in.CPU.SetBoxes(in.Boxes);
        in.CPUBoxes = in.Boxes;
        in.CPUInputs = EngineInputs(); // the input's mesh is not the engine's any more
      }
    }
    else if (in.CPUBoxes || in.CPUInputs.GeometryChanged(input))
    {
      in.CPUBoxes.reset();
      in.CPUInputs = EngineInputs();
      in.CPU.SetMesh(input, this->DensityArrayName);
      in.CPUInputs.GeometryTaken(input);
    }
    vtkVolumeProperty* property = volume->GetProperty();
    const int scaleCode = this->TransferFunctionScaleCode();
    const vtkMTimeType tfTime = in.Boxes && this->UsePresetTransferFunction
      ? in.BoxesTime.GetMTime()
      : this->TransferFunctionTime(input, property);
    if (in.CPUInputs.TransferFunctionChanged(tfTime, scaleCode))
    {
      in.CPU.SetTransferFunction(in.Boxes && this->UsePresetTransferFunction
          ? vtkPhaseSpaceCoreBridge::PresetTransferFunction(
              in.BoxesMeanDensity, in.Boxes->BoxSize[0] / in.Boxes->Grid.Dims[0])
          : FrameTransferFunction(this->UsePresetTransferFunction, this->ScalarScale,
              this->TransferFunctionNodesAreDensities, input, this->DensityArrayName, property));
      in.CPUInputs.TransferFunctionTaken(tfTime, scaleCode);
    }
  }
  catch (const darksheet::Error& e)
  {
    in.CPUInputs.Geometry = nullptr;
    in.CPUBoxes.reset();
    this->LastError = e.what();
    vtkErrorMacro(<< e.what());
    return false;
  }
  return true;
}

void vtkPhaseSpaceVolumeMapper::RenderCPU(
  vtkRenderer* renderer, vtkVolume* volume, vtkUnstructuredGrid* input)
{
  vtkInternals& in = *this->Internals;
  auto* window = vtkOpenGLRenderWindow::SafeDownCast(renderer->GetRenderWindow());
  if (!this->UpdateCPUData(input, volume))
  {
    return;
  }

  // Interactive frames coarsen as the GPU engine's do, following the CPU time instead.
  darksheet::CoarseningSettings coarseningSettings;
  coarseningSettings.InteractiveImageReduction = this->InteractiveImageReduction;
  coarseningSettings.MaximumInteractiveImageReduction = this->MaximumInteractiveImageReduction;
  coarseningSettings.InteractiveLodPixelError = this->InteractiveLodPixelError;
  coarseningSettings.MaximumInteractiveLodPixelError = this->MaximumInteractiveLodPixelError;
  coarseningSettings.LodPixelError = this->LodPixelError;
  const bool interactive = window->GetDesiredUpdateRate() >= 1.0;
  darksheet::FrameTiming measured;
  measured.FrameNumber = in.CPU.GetFrameNumber();
  if (measured.FrameNumber > 0)
  {
    measured.MilliSeconds = in.CPU.GetLastMilliSeconds();
    measured.MilliSecondsFrameNumber = measured.FrameNumber;
  }
  const darksheet::CoarseningLevels levels = interactive
    ? in.Coarsening.ChooseInteractive(coarseningSettings, window->GetDesiredUpdateRate(), measured)
    : in.Coarsening.ChooseStill(coarseningSettings);

  vtkPhaseSpaceCPUEngine::Frame frame;
  frame.Mode = this->Mode == ColumnDensity ? darksheet::RenderMode::ColumnDensity
                                           : darksheet::RenderMode::EmissionAbsorption;
  frame.ImageReduction = levels.ImageReduction;
  // Boxes too: the CPU engine draws each box's octree blocks at their levels (BoxLod.h).
  frame.LodPixelError = levels.LodPixelError;
  // In a GUI (vtkPhaseSpaceStillFrames), a still frame shows a coarse picture at once, at
  // the interactive frames' largest reduction, while the full frame is computed in the
  // background; the GUI renders again when it is done. (No interactive level of detail for
  // it: the first LOD frame of new data builds the LOD tree, which took longer than the
  // reduced frame itself at 64^3.)
  frame.Progressive =
    !interactive && this->ProgressiveStillFrames && darksheet::GetProgressiveStillFrames();
  frame.Brick = this->FrameBrick();
  frame.CoarseImageReduction = this->InteractiveImageReduction > 0
    ? this->InteractiveImageReduction
    : this->MaximumInteractiveImageReduction;
  std::string error;
  const bool ok = in.CPU.Render(renderer, window, frame, error);
  if (!in.CPU.GetLastFrameCached())
  {
    darksheet::FrameTiming drawn;
    drawn.FrameNumber = in.CPU.GetFrameNumber();
    in.Coarsening.FrameRendered(drawn);
  }
  const std::vector<std::size_t>& boxLevels = in.CPU.GetLastLodLevelCounts();
  if (ok && in.Boxes && !boxLevels.empty() && boxLevels != in.LoggedBoxLevels)
  {
    std::ostringstream perLevel;
    for (std::size_t l = 0; l < boxLevels.size(); ++l)
    {
      perLevel << (l ? ", " : "") << boxLevels[l];
    }
    vtkLog(INFO,
      "DarkSheet box level of detail at " << frame.LodPixelError << " px: "
                                          << in.Boxes->Boxes.size()
                                          << " boxes drawn as blocks per level 0.."
                                          << boxLevels.size() - 1 << ": " << perLevel.str()
                                          << " (" << in.CPU.GetLastTetCount() << " tets)");
    in.LoggedBoxLevels = boxLevels;
  }
  vtkOpenGLClearErrorMacro();
  if (!ok)
  {
    this->LastError = error;
    vtkErrorMacro(<< "Phase-space volume rendering failed: " << error);
    return;
  }
  this->LastError.clear();
}

void vtkPhaseSpaceVolumeMapper::SetLagrangianBoxes(
  std::shared_ptr<const darksheet::LagrangianBoxSet> boxes, double meanDensity)
{
  vtkInternals& in = *this->Internals;
  if (in.Boxes == boxes && in.BoxesMeanDensity == meanDensity)
  {
    return;
  }
  in.Boxes = std::move(boxes);
  in.BoxesMeanDensity = meanDensity;
  in.BoxesTime.Modified();
  // The prop's bounds (culling, clipping range): the input is empty in the box path.
  vtkBoundingBox bounds;
  for (std::size_t b = 0; in.Boxes && b < in.Boxes->Boxes.size(); ++b)
  {
    bounds.AddBounds(darksheet::UnwrappedBounds(*in.Boxes, b).data());
  }
  vtkMath::UninitializeBounds(in.BoxesBounds);
  if (bounds.IsValid())
  {
    bounds.GetBounds(in.BoxesBounds);
  }
  this->Modified();
}

void vtkPhaseSpaceVolumeMapper::RemoveLagrangianBoxes()
{
  vtkInternals& in = *this->Internals;
  if (in.Boxes)
  {
    in.Boxes.reset();
    in.BoxesTime.Modified();
    this->Modified();
  }
}

bool vtkPhaseSpaceVolumeMapper::HasLagrangianBoxes() const
{
  return this->Internals->Boxes != nullptr;
}

double* vtkPhaseSpaceVolumeMapper::GetBounds()
{
  vtkInternals& in = *this->Internals;
  if (!in.Boxes)
  {
    return this->Superclass::GetBounds();
  }
  std::copy(in.BoxesBounds, in.BoxesBounds + 6, this->Bounds);
  return this->Bounds;
}

void vtkPhaseSpaceVolumeMapper::SetBrick(const double bounds[6])
{
  if (this->HasBrick && std::equal(bounds, bounds + 6, this->Brick))
  {
    return;
  }
  std::copy(bounds, bounds + 6, this->Brick);
  this->HasBrick = true;
  this->Modified();
}

void vtkPhaseSpaceVolumeMapper::RemoveBrick()
{
  if (this->HasBrick)
  {
    this->HasBrick = false;
    this->Modified();
  }
}

bool vtkPhaseSpaceVolumeMapper::GetBrick(double bounds[6]) const
{
  std::copy(this->Brick, this->Brick + 6, bounds);
  return this->HasBrick;
}

darksheet::RayBrick vtkPhaseSpaceVolumeMapper::FrameBrick() const
{
  darksheet::RayBrick brick;
  brick.Enabled = this->HasBrick && this->Mode == EmissionAbsorption;
  if (brick.Enabled)
  {
    brick.Min = { this->Brick[0], this->Brick[2], this->Brick[4] };
    brick.Max = { this->Brick[1], this->Brick[3], this->Brick[5] };
  }
  return brick;
}

int vtkPhaseSpaceVolumeMapper::GetLastImageReduction() const
{
  return this->Internals->Coarsening.GetLast().ImageReduction;
}

double vtkPhaseSpaceVolumeMapper::GetLastLodPixelError() const
{
  return this->Internals->Coarsening.GetLast().LodPixelError;
}

vtkIdType vtkPhaseSpaceVolumeMapper::GetLastLodLevelCount(int level) const
{
  const std::vector<std::size_t>& counts = this->Internals->CPU.GetLastLodLevelCounts();
  return level >= 0 && static_cast<std::size_t>(level) < counts.size()
    ? static_cast<vtkIdType>(counts[static_cast<std::size_t>(level)])
    : 0;
}

void vtkPhaseSpaceVolumeMapper::ReleaseGraphicsResources(vtkWindow* window)
{
  vtkInternals& in = *this->Internals;
  // The engine's GL objects are names in this window's context. ParaView's teardown calls
  // this with another view's context current (two render views, at exit): deleting the
  // names there would delete that view's objects of the same names (GL_INVALID_VALUE from
  // glDeleteProgram when that view then frees its own). So the window's context is made
  // current for the release, and the caller's put back. Without a window there is no
  // context to free GL objects in: the engine then only forgets them (the context that
  // owned them is gone with its window).
  auto* glWindow = vtkOpenGLRenderWindow::SafeDownCast(window);
  if (glWindow)
  {
    glWindow->PushContext();
  }
  if (in.Initialized && window)
  {
    in.Engine->ReleaseGraphicsResources();
    vtkOpenGLClearErrorMacro();
  }
  in.Engine.reset(new darksheet::PhaseSpaceGLEngine);
  in.CPU.ReleaseGraphicsResources(window);
  in.ChoiceWindow = nullptr; // a new window or context is probed again
  in.Choice = Automatic;
  if (in.OpaqueDepth && window)
  {
    in.OpaqueDepth->ReleaseGraphicsResources(window);
  }
  if (glWindow)
  {
    glWindow->PopContext();
  }
  in.OpaqueDepth = nullptr;
  in.Initialized = false;
  in.InitializationFailed = false;
  in.GPUInputs = EngineInputs();
  in.GPUBoxes.reset(); // the new engine has no geometry
  // The new engine counts frames from 0 again.
  in.Coarsening.Restart();
}

void vtkPhaseSpaceVolumeMapper::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "K: " << this->K << "\n";
  os << indent << "GridSlices: " << this->GridSlices << "\n";
  os << indent << "LodPixelError: " << this->LodPixelError
     << " InteractiveLodPixelError: " << this->InteractiveLodPixelError << "\n";
  // The last CPU LOD frame's blocks per level (Python sees this mapper only as its VTK
  // base, but prints it).
  os << indent << "LastLodLevelCounts:";
  for (int level = 0; level <= darksheet::MaxLodLevels; ++level)
  {
    os << " " << this->GetLastLodLevelCount(level);
  }
  os << "\n";
  os << indent << "InteractiveImageReduction: " << this->InteractiveImageReduction
     << " (0: automatic) MaximumInteractiveImageReduction: "
     << this->MaximumInteractiveImageReduction
     << " MaximumInteractiveLodPixelError: " << this->MaximumInteractiveLodPixelError << "\n";
  os << indent << "MemoryBudgetMiB: " << this->MemoryBudgetMiB << "\n";
  os << indent << "InteractiveK: " << this->InteractiveK
     << " InteractiveGridSlices: " << this->InteractiveGridSlices << "\n";
  os << indent << "Mode: " << (this->Mode == ColumnDensity ? "ColumnDensity" : "EmissionAbsorption")
     << "\n";
  os << indent << "ScalarScale: " << (this->ScalarScale == Log10 ? "Log10" : "Linear") << "\n";
  os << indent << "TransferFunctionNodesAreDensities: " << this->TransferFunctionNodesAreDensities
     << "\n";
  os << indent << "DensityArrayName: " << this->DensityArrayName << "\n";
  os << indent << "Synchronisation: " << this->Synchronisation << "\n";
  os << indent << "UsePresetTransferFunction: " << this->UsePresetTransferFunction << "\n";
  os << indent << "ReuseRayPasses: " << this->ReuseRayPasses << "\n";
  os << indent << "ProgressiveStillFrames: " << this->ProgressiveStillFrames
     << " (process-wide: " << darksheet::GetProgressiveStillFrames() << ")\n";
  os << indent << "Engine: "
     << (this->Engine == Automatic ? "Automatic" : (this->Engine == GPU ? "GPU" : "CPUExact"))
     << " (in use: " << this->GetEngineInUse() << "; " << this->EngineChoice << ")\n";
}
