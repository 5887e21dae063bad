#include "vtkPhaseSpaceCPUEngine.h"

#include "vtkCamera.h"
#include "vtkMatrix4x4.h"
#include "vtkOpenGLQuadHelper.h"
#include "vtkOpenGLRenderWindow.h"
#include "vtkOpenGLShaderCache.h"
#include "vtkOpenGLState.h"
#include "vtkPhaseSpaceCoreBridge.h"
#include "vtkRenderer.h"
#include "vtkSMPTools.h"
#include "vtkShaderProgram.h"
#include "vtkTextureObject.h"
#include "vtkUnstructuredGrid.h"
#include "vtk_glew.h"

#include "Core/Common/Error.h"
#include "Core/Mesh/BoxLod.h"
#include "Core/Mesh/LagrangianBoxes.h"
#include "Core/Render/Camera.h"
#include "Core/Render/ReferenceRenderer.h"
#include "EngineLayout.h"
#include "PhaseSpaceLodMesh.h"
#include "ProgressiveStillFrame.h"

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>

namespace
{

// The frame's image over the viewport: texCoord in [0, 1] over the output viewport maps to
// the image's texture coordinates by texScale and texOffset (identity at full resolution;
// a reduced frame's pixels are r output pixels wide, centred on the viewport).
const char* CompositeFragmentShader = R"(//VTK::System::Dec
in vec2 texCoord;
uniform sampler2D frameImage;
uniform vec2 texScale;
uniform vec2 texOffset;
//VTK::Output::Dec
void main()
{
  gl_FragData[0] = texture(frameImage, texCoord * texScale + texOffset);
}
)";

/// Everything a frame's image depends on besides the mesh and the transfer function.
struct FrameKey
{
  darksheet::Camera View;
  int Width = 0, Height = 0;
  darksheet::RenderMode Mode = darksheet::RenderMode::EmissionAbsorption;
  int ImageReduction = 1;
  double LodPixelError = 0.0;
  darksheet::RayBrick Brick;

  bool operator==(const FrameKey& o) const
  {
    const darksheet::Camera& a = this->View;
    const darksheet::Camera& b = o.View;
    return a.Position == b.Position && a.FocalPoint == b.FocalPoint && a.ViewUp == b.ViewUp &&
      a.ViewAngleDegrees == b.ViewAngleDegrees && a.Parallel == b.Parallel &&
      a.ParallelScale == b.ParallelScale && a.WindowCenter == b.WindowCenter &&
      this->Width == o.Width && this->Height == o.Height && this->Mode == o.Mode &&
      this->ImageReduction == o.ImageReduction && this->LodPixelError == o.LodPixelError &&
      this->Brick.Enabled == o.Brick.Enabled && this->Brick.Min == o.Brick.Min &&
      this->Brick.Max == o.Brick.Max;
  }
};

/// The reduced frame of an on-axis camera (the GPU engine's RenderReduced): ceil(W / r) x
/// ceil(H / r) pixels of r x r output pixels, centred on the viewport, the view widened by
/// the overhang so that each reduced pixel's ray is the output's ray through its centre.
struct ReducedFrame
{
  darksheet::Camera View;
  int Width = 0, Height = 0;
  double OverhangX = 0.0, OverhangY = 0.0; ///< output pixels the frame sticks out per side
};

ReducedFrame Reduce(const darksheet::Camera& camera, int width, int height, int r)
{
  ReducedFrame reduced;
  reduced.View = camera;
  reduced.Width = (width + r - 1) / r;
  reduced.Height = (height + r - 1) / r;
  const double grow = static_cast<double>(reduced.Height) * r / height;
  if (camera.Parallel)
  {
    reduced.View.ParallelScale *= grow;
  }
  else
  {
    const double halfAngle = 0.5 * glm::radians(camera.ViewAngleDegrees);
    reduced.View.ViewAngleDegrees = 2.0 * glm::degrees(std::atan(std::tan(halfAngle) * grow));
  }
  reduced.OverhangX = 0.5 * (reduced.Width * r - width);
  reduced.OverhangY = 0.5 * (reduced.Height * r - height);
  return reduced;
}

} // namespace

struct vtkPhaseSpaceCPUEngine::vtkInternals
{
  darksheet::TetMeshView Mesh;
  std::vector<float> PointCopy;
  bool HasMesh = false;
  // Level of detail (Lagrangian meshes and box sets): the grid, or the boxes, its tree
  // (built at the first LOD frame: the octree of the grid, or the boxes as childless roots)
  // and the mesh of the last selection.
  bool Lagrangian = false;
  darksheet::LodGrid Grid;
  darksheet::LodTree Tree;
  /// For a box set (its Tree is the one selected from); shared with BoxLod's selections.
  std::shared_ptr<const darksheet::BoxLodTree> BoxTree;
  bool HasTree = false;
  std::vector<darksheet::LodDrawItem> LodItems;
  darksheet::LodMesh Lod; ///< a grid's selection, as an explicit mesh
  /// A box set's selection, its tets implicit (drawn in the renderer's box LOD mode).
  std::shared_ptr<const darksheet::BoxLodSelection> BoxLod;
  /// Octree blocks (of the grid, or of the boxes) of the last frame's mesh per level; empty
  /// at full resolution.
  std::vector<std::size_t> LevelCounts;
  /// Whether the last FrameMesh returned Lod's view (else the input's or the boxes').
  bool UsesLod = false;
  darksheet::TetMeshView FrameMesh(
    const darksheet::Camera& camera, int width, int height, double pixelError);
  darksheet::TransferFunction Transfer;
  bool HasTransfer = false;
  /// Bumped by SetMesh and SetTransferFunction: the cached image is then stale.
  unsigned long long Version = 0;

  // The cached image and what it was rendered from.
  FrameKey Key;
  unsigned long long KeyVersion = ~0ull;
  std::vector<float> KeyDepth;
  bool HasImage = false;
  int ImageWidth = 0, ImageHeight = 0;
  float TexScale[2] = { 1.0f, 1.0f };
  float TexOffset[2] = { 0.0f, 0.0f };
  bool Linear = false;

  /// What the exact renderer is asked for one frame, and where its image goes on the
  /// viewport (texture coordinates over the viewport: see CompositeFragmentShader).
  struct FramePlan
  {
    darksheet::Camera View;
    darksheet::ReferenceRenderSettings Settings;
    float TexScale[2] = { 1.0f, 1.0f };
    float TexOffset[2] = { 0.0f, 0.0f };
    bool Linear = false;
  };
  /// A frame's image, ready to upload.
  struct FrameImage
  {
    darksheet::Image Pixels;
    float TexScale[2] = { 1.0f, 1.0f };
    float TexOffset[2] = { 0.0f, 0.0f };
    bool Linear = false;
  };
  /// Plans a frame of the viewport at reduction r (reads the VTK camera's matrices).
  static FramePlan PlanFrame(vtkCamera* vtkcamera, const darksheet::Camera& camera, int width,
    int height, int r, const Frame& frame, const std::vector<float>& depth);
  /// Renders a plan (any thread: it touches neither VTK nor GL).
  static FrameImage RenderFrame(const FramePlan& plan, const darksheet::TetMeshView& mesh,
    const darksheet::TransferFunction& transfer);

  // Progressive still frames (Engine/Control/ProgressiveStillFrame.h): the mesh's input,
  // shallow-copied for the background job, or the box set it shares; the picture in the
  // texture now.
  vtkUnstructuredGrid* MeshInput = nullptr;
  std::shared_ptr<const darksheet::LagrangianBoxSet> Boxes;
  std::string DensityName;
  using Progressive = darksheet::ProgressiveStillFrame<FrameImage>;
  Progressive Frames;
  std::shared_ptr<const FrameImage> ShownPicture;

  vtkSmartPointer<vtkTextureObject> Texture;
  std::unique_ptr<vtkOpenGLQuadHelper> Quad;

  /// The bound framebuffer's depths over the viewport (window depths in [0, 1]).
  static std::vector<float> ReadDepth(int x, int y, int width, int height);
  /// Per pixel of the rendered frame, the ray parameter of the opaque surface (infinity
  /// where there is none).
  static std::vector<float> RayEnds(const std::vector<float>& depth, int width, int height,
    vtkMatrix4x4* inverseProjection, const darksheet::CameraFrame& camera, int frameWidth,
    int frameHeight, double scale, double offsetX, double offsetY);
  bool Upload(vtkOpenGLRenderWindow* window, const FrameImage& frame);
  void Composite(vtkOpenGLRenderWindow* window, int x, int y, int width, int height);
};

std::vector<float> vtkPhaseSpaceCPUEngine::vtkInternals::ReadDepth(
  int x, int y, int width, int height)
{
  std::vector<float> depth(static_cast<std::size_t>(width) * height, 1.0f);
  GLint drawFramebuffer = 0, readFramebuffer = 0;
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &drawFramebuffer);
  glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &readFramebuffer);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, drawFramebuffer);
  GLint packAlignment = 4;
  glGetIntegerv(GL_PACK_ALIGNMENT, &packAlignment);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadPixels(x, y, width, height, GL_DEPTH_COMPONENT, GL_FLOAT, depth.data());
  glPixelStorei(GL_PACK_ALIGNMENT, packAlignment);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, readFramebuffer);
  return depth;
}

std::vector<float> vtkPhaseSpaceCPUEngine::vtkInternals::RayEnds(const std::vector<float>& depth,
  int width, int height, vtkMatrix4x4* inverseProjection, const darksheet::CameraFrame& camera,
  int frameWidth, int frameHeight, double scale, double offsetX, double offsetY)
{
  std::vector<float> ends(static_cast<std::size_t>(frameWidth) * frameHeight);
  const float none = std::numeric_limits<float>::infinity();
  vtkSMPTools::For(0, frameHeight,
    [&](vtkIdType rowBegin, vtkIdType rowEnd)
    {
      for (vtkIdType py = rowBegin; py < rowEnd; ++py)
      {
        for (int px = 0; px < frameWidth; ++px)
        {
          // The output pixel coordinate of this frame pixel's centre (reduced frames read
          // the full-resolution depth there, as the GPU engine does).
          const double ox = (px + 0.5) * scale - offsetX;
          const double oy = (py + 0.5) * scale - offsetY;
          const int tx = std::clamp(static_cast<int>(std::floor(ox)), 0, width - 1);
          const int ty = std::clamp(static_cast<int>(std::floor(oy)), 0, height - 1);
          const double d = depth[static_cast<std::size_t>(ty) * width + tx];
          float& end = ends[static_cast<std::size_t>(py) * frameWidth + px];
          if (!(d < 1.0))
          {
            end = none;
            continue;
          }
          const double ndc[4] = { 2.0 * ox / width - 1.0, 2.0 * oy / height - 1.0, 2.0 * d - 1.0,
            1.0 };
          double world[4];
          inverseProjection->MultiplyPoint(ndc, world);
          const glm::dvec3 p = glm::dvec3(world[0], world[1], world[2]) / world[3];
          const glm::dvec3 r = p - camera.Eye;
          const double t = camera.Parallel ? glm::dot(r, camera.Forward) : glm::length(r);
          end = static_cast<float>(std::max(t, 0.0));
        }
      }
    });
  return ends;
}

/// The mesh a frame renders: the input's, or with level of detail the tets of the blocks
/// (or boxes) and levels SelectLod picks for this camera (as the GPU engine picks them:
/// pixel error in output pixels), rebuilt only when the selection changes.
darksheet::TetMeshView vtkPhaseSpaceCPUEngine::vtkInternals::FrameMesh(
  const darksheet::Camera& camera, int width, int height, double pixelError)
{
  if (!(pixelError > 0.0) || !this->Lagrangian)
  {
    this->LevelCounts.clear();
    this->UsesLod = false;
    return this->Mesh;
  }
  if (!this->HasTree)
  {
    if (this->Boxes)
    {
      this->BoxTree =
        std::make_shared<const darksheet::BoxLodTree>(darksheet::BuildBoxLodTree(*this->Boxes));
    }
    else
    {
      this->Tree = darksheet::BuildLodTree(
        this->Grid.Positions, this->Grid.Dims, this->Grid.Box, darksheet::layout::LodRootCells);
    }
    this->HasTree = true;
  }
  const darksheet::CameraFrame frame = darksheet::CameraFrame::Make(camera, width, height);
  darksheet::LodProjection projection;
  projection.Eye = frame.Eye;
  projection.Forward = frame.Forward;
  projection.Parallel = frame.Parallel;
  projection.PixelsPerUnit = frame.Height / (2.0 * frame.HalfHeight);
  std::vector<darksheet::LodDrawItem> items =
    darksheet::SelectLod(this->Boxes ? this->BoxTree->Tree : this->Tree, projection, pixelError);
  this->LevelCounts.assign(darksheet::MaxLodLevels + 1, 0);
  for (const darksheet::LodDrawItem& item : items)
  {
    ++this->LevelCounts[static_cast<std::size_t>(item.Level)];
  }
  // A box set's selection keeps its tets implicit (16 B per item; an explicit mesh would
  // hold 68 B per tet): drawn in the renderer's box LOD mode, the same tets in the same
  // order, so the image is the explicit LOD mesh's. One that keeps every box at full
  // resolution draws the boxes as they are.
  if (this->Boxes && this->LevelCounts[0] == items.size())
  {
    this->LevelCounts.assign(darksheet::MaxLodLevels + 1, 0);
    this->LevelCounts[0] = this->Boxes->Boxes.size(); // what is drawn: the boxes
    this->BoxLod.reset();
    this->LodItems.clear();
    this->UsesLod = false;
    return this->Mesh;
  }
  const auto same = [](const darksheet::LodDrawItem& a, const darksheet::LodDrawItem& b)
  { return a.Node == b.Node && a.Level == b.Level; };
  const bool held = this->Boxes ? this->BoxLod != nullptr : !this->Lod.Density.empty();
  if (items.size() != this->LodItems.size() ||
    !std::equal(items.begin(), items.end(), this->LodItems.begin(), same) || !held)
  {
    if (this->Boxes)
    {
      this->BoxLod = std::make_shared<const darksheet::BoxLodSelection>(
        darksheet::SelectBoxLodTets(this->Boxes, this->BoxTree, items));
    }
    else
    {
      this->Lod = darksheet::BuildLodMesh(this->Grid, this->Tree, items);
    }
    this->LodItems = std::move(items);
  }
  this->UsesLod = true;
  return this->Boxes ? darksheet::ViewOfBoxLod(*this->BoxLod) : this->Lod.View();
}

bool vtkPhaseSpaceCPUEngine::vtkInternals::Upload(
  vtkOpenGLRenderWindow* window, const FrameImage& frame)
{
  const darksheet::Image& image = frame.Pixels;
  this->Linear = frame.Linear;
  std::copy(frame.TexScale, frame.TexScale + 2, this->TexScale);
  std::copy(frame.TexOffset, frame.TexOffset + 2, this->TexOffset);
  if (!this->Texture)
  {
    this->Texture = vtkSmartPointer<vtkTextureObject>::New();
  }
  this->Texture->SetContext(window);
  std::vector<float> rgba(4 * image.RGBA.size());
  for (std::size_t i = 0; i < image.RGBA.size(); ++i)
  {
    for (int c = 0; c < 4; ++c)
    {
      rgba[4 * i + c] = image.RGBA[i][c];
    }
  }
  this->Texture->SetWrapS(vtkTextureObject::ClampToEdge);
  this->Texture->SetWrapT(vtkTextureObject::ClampToEdge);
  const int filter = this->Linear ? vtkTextureObject::Linear : vtkTextureObject::Nearest;
  this->Texture->SetMinificationFilter(filter);
  this->Texture->SetMagnificationFilter(filter);
  return this->Texture->Create2DFromRaw(
    image.Width, image.Height, 4, VTK_FLOAT, static_cast<void*>(rgba.data()));
}

void vtkPhaseSpaceCPUEngine::vtkInternals::Composite(
  vtkOpenGLRenderWindow* window, int x, int y, int width, int height)
{
  vtkOpenGLState* state = window->GetState();
  vtkOpenGLState::ScopedglEnableDisable blend(state, GL_BLEND);
  vtkOpenGLState::ScopedglEnableDisable depthTest(state, GL_DEPTH_TEST);
  vtkOpenGLState::ScopedglBlendFuncSeparate blendFunc(state);
  vtkOpenGLState::ScopedglDepthMask depthMask(state);
  vtkOpenGLState::ScopedglViewport viewport(state);
  state->vtkglEnable(GL_BLEND);
  state->vtkglDisable(GL_DEPTH_TEST);
  state->vtkglDepthMask(GL_FALSE);
  state->vtkglBlendFuncSeparate(GL_ONE, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  state->vtkglViewport(x, y, width, height);
  if (!this->Quad)
  {
    this->Quad.reset(new vtkOpenGLQuadHelper(window, nullptr, CompositeFragmentShader, nullptr));
  }
  window->GetShaderCache()->ReadyShaderProgram(this->Quad->Program);
  this->Texture->Activate();
  this->Quad->Program->SetUniformi("frameImage", this->Texture->GetTextureUnit());
  this->Quad->Program->SetUniform2f("texScale", this->TexScale);
  this->Quad->Program->SetUniform2f("texOffset", this->TexOffset);
  this->Quad->Render();
  this->Texture->Deactivate();
}

vtkPhaseSpaceCPUEngine::vtkPhaseSpaceCPUEngine()
  : Internals(new vtkInternals)
{
}

vtkPhaseSpaceCPUEngine::~vtkPhaseSpaceCPUEngine() = default;

const std::vector<std::size_t>& vtkPhaseSpaceCPUEngine::GetLastLodLevelCounts() const
{
  return this->Internals->LevelCounts;
}

void vtkPhaseSpaceCPUEngine::SetMesh(vtkUnstructuredGrid* input, const std::string& densityName)
{
  vtkInternals& in = *this->Internals;
  in.HasMesh = false;
  ++in.Version;
  in.Mesh = vtkPhaseSpaceCoreBridge::ViewTetMesh(input, densityName, in.PointCopy);
  in.Boxes.reset();
  in.MeshInput = input;
  in.DensityName = densityName;
  in.HasMesh = true;
  const vtkPhaseSpaceCoreBridge::LagrangianInfo lagrangian =
    vtkPhaseSpaceCoreBridge::GetLagrangianInfo(input);
  in.Lagrangian = lagrangian.Valid;
  in.HasTree = false;
  in.LodItems.clear();
  in.LevelCounts.clear();
  in.BoxTree.reset();
  in.BoxLod.reset();
  in.Lod = darksheet::LodMesh();
  if (in.Lagrangian)
  {
    in.Grid.Positions = in.Mesh.Points; // float points: the particles come first
    for (int a = 0; a < 3; ++a)
    {
      in.Grid.Dims[a] = lagrangian.Dims[a];
      in.Grid.Box[a] = lagrangian.BoxSize[a];
    }
    in.Grid.TetMass = lagrangian.TetrahedronMass;
  }
}

void vtkPhaseSpaceCPUEngine::SetBoxes(std::shared_ptr<const darksheet::LagrangianBoxSet> boxes)
{
  vtkInternals& in = *this->Internals;
  in.HasMesh = false;
  ++in.Version;
  in.PointCopy.clear();
  in.MeshInput = nullptr;
  in.Boxes = std::move(boxes);
  in.Mesh = darksheet::ViewOfBoxes(*in.Boxes);
  in.HasMesh = true;
  // Level of detail per box (Core/Mesh/BoxLod.h); in.Grid is not used for boxes.
  in.Lagrangian = true;
  in.Grid = darksheet::LodGrid();
  in.HasTree = false;
  in.LodItems.clear();
  in.LevelCounts.clear();
  in.BoxTree.reset();
  in.BoxLod.reset();
  in.Lod = darksheet::LodMesh();
}

void vtkPhaseSpaceCPUEngine::SetTransferFunction(
  const darksheet::TransferFunction& transferFunction)
{
  this->Internals->Transfer = transferFunction;
  this->Internals->HasTransfer = true;
  ++this->Internals->Version;
}

bool vtkPhaseSpaceCPUEngine::Render(
  vtkRenderer* renderer, vtkOpenGLRenderWindow* window, const Frame& frame, std::string& error)
{
  vtkInternals& in = *this->Internals;
  if (!in.HasMesh || !in.HasTransfer)
  {
    error = "CPU engine: no mesh or no transfer function set";
    return false;
  }
  int width = 0, height = 0, x = 0, y = 0;
  renderer->GetTiledSizeAndOrigin(&width, &height, &x, &y);
  if (width <= 0 || height <= 0)
  {
    return true; // nothing to draw into
  }
  vtkCamera* vtkcamera = renderer->GetActiveCamera();
  const double aspect = static_cast<double>(width) / height;
  const darksheet::Camera camera = vtkPhaseSpaceCoreBridge::ConvertCamera(vtkcamera, aspect);
  const bool column = frame.Mode == darksheet::RenderMode::ColumnDensity;
  const bool offAxis = camera.WindowCenter != glm::dvec2(0.0);
  const int r = offAxis ? 1 : std::max(frame.ImageReduction, 1);

  FrameKey key;
  key.View = camera;
  key.Width = width;
  key.Height = height;
  key.Mode = frame.Mode;
  key.ImageReduction = r;
  key.LodPixelError = frame.LodPixelError;
  key.Brick = frame.Brick;
  // Opaque geometry: VTK's depth over the viewport (column images are not cut by it).
  std::vector<float> depth;
  if (!column)
  {
    depth = vtkInternals::ReadDepth(x, y, width, height);
  }
  this->LastFrameCached =
    in.HasImage && in.Key == key && in.KeyVersion == in.Version && in.KeyDepth == depth;
  this->LastFrameFinal = true;
  if (this->LastFrameCached)
  {
    in.Composite(window, x, y, width, height);
    return true;
  }

  try
  {
    if (frame.Progressive && r == 1 && !offAxis)
    {
      if (!this->RenderProgressive(window, vtkcamera, camera, width, height, frame, depth))
      {
        error = "CPU engine: could not upload the frame's float RGBA image";
        in.HasImage = false;
        return false;
      }
      // Not the engine's cache: the progressive frame changes from coarse to full.
      in.HasImage = false;
      in.Composite(window, x, y, width, height);
      return true;
    }
    in.Frames.Cancel(); // an interactive frame, a screenshot, or not progressive
    in.ShownPicture.reset();
    const vtkInternals::FramePlan plan =
      vtkInternals::PlanFrame(vtkcamera, camera, width, height, r, frame, depth);
    const auto start = std::chrono::steady_clock::now();
    const darksheet::TetMeshView mesh = in.FrameMesh(camera, width, height, frame.LodPixelError);
    this->LastTetCount = mesh.NumberOfTets;
    const vtkInternals::FrameImage image = vtkInternals::RenderFrame(plan, mesh, in.Transfer);
    this->LastMilliSeconds =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    ++this->FrameNumber;
    if (!in.Upload(window, image))
    {
      error = "CPU engine: could not upload the " + std::to_string(image.Pixels.Width) + " x " +
        std::to_string(image.Pixels.Height) + " float RGBA image";
      in.HasImage = false;
      return false;
    }
  }
  catch (const darksheet::Error& e)
  {
    error = std::string("CPU engine: ") + e.what();
    in.HasImage = false;
    return false;
  }
  in.HasImage = true;
  in.Key = key;
  in.KeyVersion = in.Version;
  in.KeyDepth = std::move(depth);
  in.Composite(window, x, y, width, height);
  return true;
}

vtkPhaseSpaceCPUEngine::vtkInternals::FramePlan vtkPhaseSpaceCPUEngine::vtkInternals::PlanFrame(
  vtkCamera* vtkcamera, const darksheet::Camera& camera, int width, int height, int r,
  const Frame& frame, const std::vector<float>& depth)
{
  const darksheet::RenderMode mode = frame.Mode;
  // The frame the renderer draws: reduced, or the off-axis camera unfolded into a region
  // of its on-axis image, or the view as it is.
  const ReducedFrame reduced = Reduce(camera, width, height, r);
  const darksheet::UnfoldedCamera unfolded =
    darksheet::UnfoldWindowCenter(reduced.View, reduced.Width, reduced.Height);
  FramePlan plan;
  plan.View = unfolded.View;
  darksheet::ReferenceRenderSettings& settings = plan.Settings;
  settings.Width = unfolded.Width;
  settings.Height = unfolded.Height;
  settings.Mode = mode;
  settings.RegionX = unfolded.RegionX;
  settings.RegionY = unfolded.RegionY;
  settings.RegionWidth = reduced.Width;
  settings.RegionHeight = reduced.Height;
  // All cores: through vtkSMPTools when its backend is parallel; where it is Sequential
  // (Debian's VTK defaults to it unless VTK_SMP_BACKEND_IN_USE says otherwise) the
  // renderer's own std::threads, one per core. The image is the same either way.
  if (std::string(vtkSMPTools::GetBackend()) != "Sequential")
  {
    settings.ParallelFor = [](int count, const std::function<void(int)>& work)
    {
      vtkSMPTools::For(0, count,
        [&work](vtkIdType begin, vtkIdType end)
        {
          for (vtkIdType i = begin; i < end; ++i)
          {
            work(static_cast<int>(i));
          }
        });
    };
  }
  if (mode != darksheet::RenderMode::ColumnDensity)
  {
    // A rank's brick of a distributed render (emission-absorption only: column images are
    // summed by the mass map filters, not composited).
    settings.Brick = frame.Brick;
    const double aspect = static_cast<double>(width) / height;
    vtkMatrix4x4* projection = vtkcamera->GetCompositeProjectionTransformMatrix(aspect, -1.0, 1.0);
    vtkNew<vtkMatrix4x4> inverse;
    vtkMatrix4x4::Invert(projection, inverse);
    // Region pixel (px, py) is frame pixel (px + RegionX, ...): its ray is the output's
    // ray through ((px + 0.5) r - overhang, ...) (r = 1 and no overhang when unfolded).
    const darksheet::CameraFrame rays =
      darksheet::CameraFrame::Make(unfolded.View, unfolded.Width, unfolded.Height);
    settings.RayEnd = vtkInternals::RayEnds(depth, width, height, inverse, rays, reduced.Width,
      reduced.Height, r, reduced.OverhangX, reduced.OverhangY);
  }
  plan.Linear = r > 1;
  const float spanX = static_cast<float>(r) * reduced.Width;
  const float spanY = static_cast<float>(r) * reduced.Height;
  plan.TexScale[0] = static_cast<float>(width) / spanX;
  plan.TexScale[1] = static_cast<float>(height) / spanY;
  plan.TexOffset[0] = static_cast<float>(reduced.OverhangX) / spanX;
  plan.TexOffset[1] = static_cast<float>(reduced.OverhangY) / spanY;
  return plan;
}

vtkPhaseSpaceCPUEngine::vtkInternals::FrameImage vtkPhaseSpaceCPUEngine::vtkInternals::RenderFrame(
  const FramePlan& plan, const darksheet::TetMeshView& mesh,
  const darksheet::TransferFunction& transfer)
{
  FrameImage out;
  out.Pixels = darksheet::RenderReference(mesh, plan.View, transfer, plan.Settings);
  darksheet::Image& image = out.Pixels;
  if (plan.Settings.Mode == darksheet::RenderMode::ColumnDensity)
  {
    // As the GPU engine shows a column on screen: colour(s) * opacity(s), opacity(s).
    for (std::size_t i = 0; i < image.ColumnDensity.size(); ++i)
    {
      const double value = image.ColumnDensity[i];
      glm::dvec3 color(0.0);
      double opacity = 0.0;
      if (value > 0.0)
      {
        darksheet::LookupTransferFunction(transfer, value, color, opacity);
        opacity = std::clamp(opacity, 0.0, 1.0);
      }
      image.RGBA[i] = glm::vec4(glm::dvec3(color * opacity), opacity);
    }
  }
  out.Linear = plan.Linear;
  std::copy(plan.TexScale, plan.TexScale + 2, out.TexScale);
  std::copy(plan.TexOffset, plan.TexOffset + 2, out.TexOffset);
  return out;
}

bool vtkPhaseSpaceCPUEngine::RenderProgressive(vtkOpenGLRenderWindow* window, vtkCamera* vtkcamera,
  const darksheet::Camera& camera, int width, int height, const Frame& frame,
  const std::vector<float>& depth)
{
  vtkInternals& in = *this->Internals;
  darksheet::StillFrameKey key;
  key.Add(&camera.Position[0], 3).Add(&camera.FocalPoint[0], 3).Add(&camera.ViewUp[0], 3);
  key.Add(camera.ViewAngleDegrees).Add(camera.ParallelScale);
  key.Add(static_cast<std::uint64_t>(camera.Parallel));
  key.Add(static_cast<std::uint64_t>(width)).Add(static_cast<std::uint64_t>(height));
  key.Add(static_cast<std::uint64_t>(frame.Mode)).Add(static_cast<std::uint64_t>(in.Version));
  key.Add(frame.LodPixelError);
  key.Add(static_cast<std::uint64_t>(frame.Brick.Enabled));
  key.Add(&frame.Brick.Min[0], 3).Add(&frame.Brick.Max[0], 3);
  key.AddBytes(depth.data(), depth.size() * sizeof(float));

  // The full frame, computed by the job's thread from what it owns, copied here when the
  // job starts: the plan, the transfer function, and the mesh: a shallow copy of the input
  // (its arrays stay alive whatever the pipeline does to the input) or a copy of the
  // still frames' level-of-detail mesh.
  auto makeFull = [&]() -> vtkInternals::Progressive::FullFrame
  {
    vtkInternals::FramePlan full =
      vtkInternals::PlanFrame(vtkcamera, camera, width, height, 1, frame, depth);
    full.Settings.ParallelFor = nullptr; // the renderer's own threads, not VTK's SMP pool
    std::shared_ptr<const darksheet::LodMesh> lod;
    std::shared_ptr<const darksheet::BoxLodSelection> boxLod;
    if (frame.LodPixelError > 0.0 && in.Lagrangian)
    {
      in.FrameMesh(camera, width, height, frame.LodPixelError);
      if (in.UsesLod && in.Boxes) // else the input's mesh or the boxes, below
      {
        boxLod = in.BoxLod; // owns its boxes and tree: the job may outlive them here
      }
      else if (in.UsesLod)
      {
        lod = std::make_shared<const darksheet::LodMesh>(in.Lod);
      }
    }
    vtkSmartPointer<vtkUnstructuredGrid> mesh;
    if (in.MeshInput)
    {
      mesh = vtkSmartPointer<vtkUnstructuredGrid>::New();
      mesh->ShallowCopy(in.MeshInput);
    }
    return [full, mesh, boxes = in.Boxes, lod, boxLod, densityName = in.DensityName,
             transfer = in.Transfer](const darksheet::StillFrameControl& control) mutable
    {
      full.Settings.Cancel = [control]() { return control.IsCancelled(); };
      full.Settings.Progress = [control](double fraction) { control.SetProgress(fraction); };
      std::vector<float> pointCopy;
      const darksheet::TetMeshView view = boxLod ? darksheet::ViewOfBoxLod(*boxLod)
        : lod                                   ? lod->View()
        : boxes                                 ? darksheet::ViewOfBoxes(*boxes)
                : vtkPhaseSpaceCoreBridge::ViewTetMesh(mesh, densityName, pointCopy);
      return std::make_shared<const vtkInternals::FrameImage>(
        vtkInternals::RenderFrame(full, view, transfer));
    };
  };
  // The coarse frame, at once on this thread: the still frame at the coarse reduction.
  auto renderCoarse = [&]()
  {
    const int r = std::max(frame.CoarseImageReduction, 1);
    const auto start = std::chrono::steady_clock::now();
    const darksheet::TetMeshView mesh = in.FrameMesh(camera, width, height, frame.LodPixelError);
    this->LastTetCount = mesh.NumberOfTets;
    auto image = std::make_shared<const vtkInternals::FrameImage>(vtkInternals::RenderFrame(
      vtkInternals::PlanFrame(vtkcamera, camera, width, height, r, frame, depth), mesh,
      in.Transfer));
    this->LastMilliSeconds =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    ++this->FrameNumber;
    return image;
  };
  const auto shown = in.Frames.Render(key, renderCoarse, makeFull);
  this->LastFrameCached = !shown.Drawn;
  this->LastFrameFinal = shown.Final;
  if (shown.Picture != in.ShownPicture)
  {
    if (!in.Upload(window, *shown.Picture))
    {
      return false;
    }
    in.ShownPicture = shown.Picture;
  }
  return true;
}

void vtkPhaseSpaceCPUEngine::ReleaseGraphicsResources(vtkWindow* window)
{
  vtkInternals& in = *this->Internals;
  if (in.Quad && window)
  {
    in.Quad->ReleaseGraphicsResources(window);
  }
  in.Quad.reset();
  if (in.Texture && window)
  {
    in.Texture->ReleaseGraphicsResources(window);
  }
  in.Texture = nullptr;
  in.HasImage = false;
  in.ShownPicture.reset(); // the texture that held it is gone
}
