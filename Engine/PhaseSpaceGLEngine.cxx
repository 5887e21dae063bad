// DarkSheet GL engine: the facade. It owns the parts (Documentation/engine.md, "Where
// things live") and runs a frame: the tile plan (FramePlan.h), then per tile the passes
// (Passes/), then the readback or the magnification. One tile loop serves Render() and
// RenderToImage(); a frame is described by value (FrameDescription), so a reduced
// interactive frame is a different description, not a change of the engine's members.
#include "PhaseSpaceGLEngine.h"

#include "Core/Common/Error.h"
#include "Core/Render/TransferFunction.h"
#include "EngineContext.h"
#include "FramePlan.h"
#include "GL/GLDebug.h"
#include "GL/GLStateGuard.h"
#include "GL/GLTimers.h"
#include "ImageReadback.h"
#include "Passes/ColumnPass.h"
#include "Passes/DepthRangePass.h"
#include "Passes/FloorCalibration.h"
#include "Passes/KBufferPass.h"
#include "Passes/MagnifyPass.h"
#include "Passes/RayBuffers.h"
#include "Passes/ResolvePass.h"
#include "RayState.h"
#include "TetGeometry.h"
#include "TetRasterizer.h"

#include <glm/common.hpp>
#include <glm/trigonometric.hpp>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <optional>
#include <stdexcept>

namespace darksheet
{
namespace
{

/// One frame: its settings and camera, and where its tiles resolve to.
struct FrameDescription
{
  GPURenderSettings Settings;
  Camera View;
  /// Target.ViewportX/Y: the whole image's origin in the output; each tile adds its own.
  /// Offscreen frames resolve into the engine's image target (RenderTiles).
  ResolveTarget Target;
  /// The pixels drawn: [RegionX, RegionX + RegionWidth) x [RegionY, ...) of the
  /// Settings.Width x Settings.Height image (the whole image but for an off-axis camera).
  int RegionX = 0;
  int RegionY = 0;
  int RegionWidth = 0;
  int RegionHeight = 0;
};

/// The frame of `settings` seen by `camera`. An off-axis camera (vtkCamera's WindowCenter,
/// e.g. a tile of a magnified screenshot) is drawn as its region of the on-axis image that
/// contains it (UnfoldWindowCenter): every pass keeps its on-axis projection, each pixel
/// its ray, and the opaque depth texture (the output's size) is read at region pixels.
FrameDescription DescribeFrame(
  const GPURenderSettings& settings, const Camera& camera, const ResolveTarget& target)
{
  FrameDescription frame{ settings, camera, target };
  frame.RegionWidth = settings.Width;
  frame.RegionHeight = settings.Height;
  if (camera.WindowCenter == glm::dvec2(0.0))
  {
    return frame;
  }
  const UnfoldedCamera unfolded = UnfoldWindowCenter(camera, settings.Width, settings.Height);
  frame.View = unfolded.View;
  frame.Settings.Width = unfolded.Width;
  frame.Settings.Height = unfolded.Height;
  frame.Settings.ImageReduction = 1; // reduced frames are on-axis only (EngineTypes.h)
  frame.RegionX = unfolded.RegionX;
  frame.RegionY = unfolded.RegionY;
  if (!target.Offscreen) // offscreen tiles resolve into the image target's corner
  {
    frame.Target.ViewportX -= unfolded.RegionX;
    frame.Target.ViewportY -= unfolded.RegionY;
  }
  frame.Target.OpaqueOffset = glm::vec2(unfolded.RegionX, unfolded.RegionY);
  frame.Target.OpaqueSize = glm::ivec2(settings.Width, settings.Height);
  return frame;
}

} // namespace

struct PhaseSpaceGLEngine::Internals
{
  // The context first: the parts register their GL objects with its registry.
  EngineContext Context;
  bool ForceSpinLock = false;
  std::optional<KBufferLock> LockForTesting;
  bool BuildWithSpinLockInstead(std::string& error);
  TetGeometry Geometry{ Context };
  TetRasterizer Rasterizer{ Context, Geometry };
  RayBuffers Rays{ Context };
  ColumnPass Column{ Context };
  ResolvePass Resolve{ Context };
  MagnifyPass Magnify{ Context };
  FloorCalibration Floor{ Context };
  /// Offscreen RGBA + column (RenderToImage, emission-absorption).
  ColorTarget ImageTarget{ Context.Registry };
  GLuint EmptyVAO = 0;
  FrameTimer Timer;
  PassTimers TileTimers;

  TransferFunction Transfer;
  bool HasTransfer = false;
  std::string TransferError; ///< why the tables' last upload failed
  Camera View;
  bool HasCamera = false;
  GPUFrameStats Stats;
  /// The octree of the Lagrangian boxes held (Core/Mesh/BoxLod.h), for their level of
  /// detail; empty without boxes. Its roots' bounds hold every level's corners.
  BoxLodTree BoxLod;
  glm::dvec3 BoxLodLo{ 0.0 }, BoxLodHi{ 0.0 };
  bool HasBoxLod() const { return this->Geometry.HasBoxes() && !this->BoxLod.Tree.Nodes.empty(); }
  void ForgetBoxLod();
  /// The scene's bounds: the geometry's, widened by the box LOD's coarse cells.
  glm::dvec3 SceneLo() const;
  glm::dvec3 SceneHi() const;

  /// The engine may outlive its context: its GL objects are then the context's to free.
  ~Internals()
  {
    this->Context.Registry.AbandonAll();
    this->Context.Shaders.Abandon();
  }

  bool Validate(const GPURenderSettings& settings, std::string& error) const;
  /// `lodItems`: the frame's SelectLodItems count (its draw list; TetRasterizer::DrawListBytes).
  std::size_t FixedBytes(const GPURenderSettings& settings, std::size_t lodItems) const;
  std::size_t FrameBytes(const GPURenderSettings& settings, std::size_t lodItems, bool offscreen,
    int width, int height) const;
  TilePlanRequest PlanRequest(
    const GPURenderSettings& settings, std::size_t lodItems, bool offscreen) const;
  std::size_t ReleaseUnneeded(
    const GPURenderSettings& settings, std::size_t lodItems, bool offscreen, const Tile& tile);
  void OfferSpareToSetUp(const GPURenderSettings& settings, std::size_t held);
  std::vector<LodDrawItem> SelectLodItems(const FrameDescription& frame) const;
  /// Whether the frame draws the grid's fixed full-resolution items (SelectLodItems).
  static bool DrawsFullResolutionItems(const GPURenderSettings& settings);
  bool RenderTiles(const FrameDescription& frame, Image* image, std::string& error);
  /// `resolveOnly`: the ray buffers hold this tile's passes already (RayState.h).
  bool RenderTile(const FrameDescription& frame, const ResolveTarget& target,
    const std::vector<LodDrawItem>& lodItems, const Tile& tile, bool firstTile, bool resolveOnly,
    std::string& error);
  bool RenderReduced(const FrameDescription& full, std::string& error);
  void CollectStats(const GPURenderSettings& settings, const Tile& tile, bool accumulate);
  std::size_t TileChordsThroughList = 0; ///< the tile's k-buffer list draw (statistics)
  bool UploadTransferFunction();
  /// RayState.h: bumped by whatever changes the drawn geometry; the key of the tile whose
  /// ray passes the ray buffers hold (a frame's last tile; none after a column or
  /// calibrated frame).
  std::uint64_t GeometryVersion = 0;
  std::optional<RayStateKey> HeldRays;
  void GeometryChanged()
  {
    ++this->GeometryVersion;
    this->HeldRays.reset();
  }
  RayStateKey KeyOf(const FrameDescription& frame, const Tile& tile) const;
  /// The index of the tile whose rays the buffers hold, or tiles.size().
  std::size_t HeldTile(const FrameDescription& frame, const std::vector<Tile>& tiles) const;
};

RayStateKey PhaseSpaceGLEngine::Internals::KeyOf(
  const FrameDescription& frame, const Tile& tile) const
{
  const GPURenderSettings& s = frame.Settings;
  RayStateKey key;
  key.GeometryVersion = this->GeometryVersion;
  key.View = frame.View;
  key.Width = s.Width;
  key.Height = s.Height;
  key.RegionX = frame.RegionX;
  key.RegionY = frame.RegionY;
  key.RegionWidth = frame.RegionWidth;
  key.RegionHeight = frame.RegionHeight;
  key.Pixels = tile;
  key.K = s.K;
  key.GridSlices = s.GridSlices;
  key.Brick = s.Brick;
  key.RectangleCoverage = s.RectangleCoverage;
  key.SetUpPrePass = s.SetUpPrePass;
  key.DepthTestRejection = s.DepthTestRejection;
  key.LodPixelError = s.LodPixelError;
  return key;
}

bool PhaseSpaceGLEngine::Internals::Validate(
  const GPURenderSettings& settings, std::string& error) const
{
  if (!this->Context.Initialized)
  {
    error = "PhaseSpaceGLEngine: not initialised (call Initialize with a current context)";
  }
  else if (settings.Width <= 0 || settings.Height <= 0 || settings.K < 1 || settings.GridSlices < 1)
  {
    error = "PhaseSpaceGLEngine: need Width, Height, K, GridSlices >= 1";
  }
  else if (settings.ImageReduction < 1)
  {
    error = "PhaseSpaceGLEngine: need ImageReduction >= 1 (1: full resolution)";
  }
  else if (!this->HasCamera)
  {
    error = "PhaseSpaceGLEngine: no camera set";
  }
  else if (!this->HasTransfer && settings.Mode == RenderMode::EmissionAbsorption)
  {
    error = "PhaseSpaceGLEngine: no transfer function set";
  }
  else if (!this->Geometry.Error().empty())
  {
    error = this->Geometry.Error();
  }
  else if (!this->TransferError.empty())
  {
    error = this->TransferError;
  }
  else
  {
    try
    {
      ValidateBrick(settings.Brick, "PhaseSpaceGLEngine");
    }
    catch (const Error& e)
    {
      error = e.what();
      return false;
    }
    return true;
  }
  return false;
}

/// Bytes held whatever the image size: geometry, transfer function, the draw list (a box
/// set's, or the frame's `lodItems`), (when the GL has it) one batch of the set-up pre-pass
/// and, in column-density mode, the column pass's mass bound.
std::size_t PhaseSpaceGLEngine::Internals::FixedBytes(
  const GPURenderSettings& settings, std::size_t lodItems) const
{
  return this->Geometry.Bytes() + this->Resolve.Bytes() + this->Rasterizer.DrawListBytes(lodItems) +
    (settings.Mode == RenderMode::ColumnDensity ? layout::ColumnBoundBytes : 0) +
    (this->Context.Caps.SetUpPrePass ? this->Rasterizer.SetUpBytes() : 0);
}

/// What a frame of width x height pixels holds: the fixed bytes and its buffers and targets.
std::size_t PhaseSpaceGLEngine::Internals::FrameBytes(const GPURenderSettings& settings,
  std::size_t lodItems, bool offscreen, int width, int height) const
{
  return this->FixedBytes(settings, lodItems) +
    TileBytes(settings.Mode, settings.K, settings.GridSlices, this->Context.SpinLock(), offscreen,
      width, height);
}

TilePlanRequest PhaseSpaceGLEngine::Internals::PlanRequest(
  const GPURenderSettings& settings, std::size_t lodItems, bool offscreen) const
{
  TilePlanRequest request;
  request.Width = settings.Width;
  request.Height = settings.Height;
  request.Mode = settings.Mode;
  request.K = settings.K;
  request.GridSlices = settings.GridSlices;
  request.SpinLock = this->Context.SpinLock();
  request.Offscreen = offscreen;
  request.FixedBytes = this->FixedBytes(settings, lodItems);
  request.BudgetBytes = settings.MemoryBudgetBytes;
  request.BlockLimit = this->Context.BlockLimit();
  return request;
}

/// Frees the targets of the other mode / the offscreen image when keeping them would take
/// the frame over the budget (the engine otherwise keeps them for the next frame); the
/// bytes the frame then holds (its own and those it keeps).
std::size_t PhaseSpaceGLEngine::Internals::ReleaseUnneeded(
  const GPURenderSettings& settings, std::size_t lodItems, bool offscreen, const Tile& tile)
{
  const bool ea = settings.Mode == RenderMode::EmissionAbsorption;
  const std::size_t needed =
    this->FrameBytes(settings, lodItems, offscreen, tile.BufferWidth, tile.BufferHeight);
  const std::size_t column = this->Column.Bytes();
  const std::size_t image = this->ImageTarget.Bytes();
  const std::size_t unused = ea ? column + (offscreen ? 0 : image) : this->Rays.Bytes() + image;
  if (needed + unused <= settings.MemoryBudgetBytes)
  {
    return needed + unused;
  }
  if (ea)
  {
    this->Column.Release();
    if (!offscreen)
    {
      this->ImageTarget.Release();
    }
  }
  else
  {
    this->Rays.Release();
    this->ImageTarget.Release();
  }
  return needed;
}

/// What the budget leaves beside the `held` bytes (ReleaseUnneeded) goes to more set-up
/// batches: where all of them fit, the k-buffer pass's draws reuse the depth-range pass's
/// records (TetRasterizer::SetSpareSetUpBytes). Emission-absorption only: the column pass
/// draws the tets once.
void PhaseSpaceGLEngine::Internals::OfferSpareToSetUp(
  const GPURenderSettings& settings, std::size_t held)
{
  const bool ea = settings.Mode == RenderMode::EmissionAbsorption;
  this->Rasterizer.SetSpareSetUpBytes(
    ea && settings.MemoryBudgetBytes > held ? settings.MemoryBudgetBytes - held : 0);
}

bool PhaseSpaceGLEngine::Internals::DrawsFullResolutionItems(const GPURenderSettings& settings)
{
  return settings.LodPixelError <= 0.0 && settings.CullFullResolutionPerTile;
}

/// The frame's levels of detail (camera only, so every tile draws the same levels); at full
/// resolution the grid's fixed level-0 nodes (GPURenderSettings::CullFullResolutionPerTile);
/// else empty.
std::vector<LodDrawItem> PhaseSpaceGLEngine::Internals::SelectLodItems(
  const FrameDescription& frame) const
{
  const GPURenderSettings& settings = frame.Settings;
  if (DrawsFullResolutionItems(settings))
  {
    return this->Geometry.FullResolutionItems(); // empty but for a Lagrangian grid
  }
  if (settings.LodPixelError <= 0.0 || !(this->Geometry.HasLod() || this->HasBoxLod()))
  {
    return {};
  }
  CameraFrame camera;
  try
  {
    camera = CameraFrame::Make(frame.View, settings.Width, settings.Height);
  }
  catch (const std::exception&)
  {
    return {}; // RenderTile reports the camera's error
  }
  LodProjection projection;
  projection.Eye = camera.Eye;
  projection.Forward = camera.Forward;
  projection.Parallel = camera.Parallel;
  projection.PixelsPerUnit = camera.Height / (2.0 * camera.HalfHeight);
  return SelectLod(this->HasBoxLod() ? this->BoxLod.Tree : this->Geometry.Lod(), projection,
    settings.LodPixelError);
}

void PhaseSpaceGLEngine::Internals::ForgetBoxLod()
{
  this->BoxLod = BoxLodTree();
  this->BoxLodLo = this->BoxLodHi = glm::dvec3(0.0);
  this->Rasterizer.SetBoxLod(nullptr);
}

glm::dvec3 PhaseSpaceGLEngine::Internals::SceneLo() const
{
  return this->HasBoxLod() ? glm::min(this->Geometry.Lo(), this->BoxLodLo) : this->Geometry.Lo();
}

glm::dvec3 PhaseSpaceGLEngine::Internals::SceneHi() const
{
  return this->HasBoxLod() ? glm::max(this->Geometry.Hi(), this->BoxLodHi) : this->Geometry.Hi();
}

/// The one tile loop: plans the tiles, renders each, and (with `image`, offscreen) reads
/// each back into its rectangle of the image.
bool PhaseSpaceGLEngine::Internals::RenderTiles(
  const FrameDescription& frame, Image* image, std::string& error)
{
  const GPURenderSettings& settings = frame.Settings;
  const bool offscreen = image != nullptr;
  GPURenderSettings region = settings;
  region.Width = frame.RegionWidth;
  region.Height = frame.RegionHeight;
  // The levels first: their draw list counts in the budget that the tiles share.
  const std::vector<LodDrawItem> lodItems = this->SelectLodItems(frame);
  std::vector<Tile> tiles;
  if (!PlanTiles(this->PlanRequest(region, lodItems.size(), offscreen), tiles, error))
  {
    return false;
  }
  for (Tile& tile : tiles)
  {
    tile.X += frame.RegionX;
    tile.Y += frame.RegionY;
  }
  this->Stats.Tiles = static_cast<int>(tiles.size());
  std::fill(
    std::begin(this->Stats.FloorMilliSeconds), std::end(this->Stats.FloorMilliSeconds), -1.0);
  this->Stats.SetUpMilliSeconds = -1.0;
  this->Stats.FloorWalkMilliSeconds = -1.0;
  this->Stats.TetsDrawnPerLevel.assign(this->HasBoxLod() ? this->BoxLod.Tree.MaxLevel + 1
      : this->Geometry.Lagrangian()                      ? this->Geometry.Lod().MaxLevel + 1
                                                         : 1,
    0);
  const bool ea = settings.Mode == RenderMode::EmissionAbsorption;
  this->OfferSpareToSetUp(
    settings, this->ReleaseUnneeded(settings, lodItems.size(), offscreen, tiles[0]));
  this->Rasterizer.ResetSetUpDispatches();
  // RayState.h: the tile whose rays the buffers still hold (the previous frame's last)
  // goes first and runs the resolve alone; tiles are independent, so their order is free.
  const bool holdable = ea && !settings.CalibrateFloor;
  const std::size_t held =
    holdable && settings.ReuseRayPasses ? this->HeldTile(frame, tiles) : tiles.size();
  if (held < tiles.size())
  {
    std::swap(tiles[0], tiles[held]);
  }
  this->HeldRays.reset(); // until this frame's passes have run
  this->Stats.TilesResolvedAlone = held < tiles.size() ? 1 : 0;
  for (std::size_t i = 0; i < tiles.size(); ++i)
  {
    const Tile& tile = tiles[i];
    // On screen each tile resolves into its rectangle of the output; offscreen into the
    // image target's corner, read back into its rectangle of the image.
    ResolveTarget target = frame.Target;
    target.ViewportX += offscreen ? 0 : tile.X;
    target.ViewportY += offscreen ? 0 : tile.Y;
    if (offscreen && ea)
    {
      if (!this->ImageTarget.Ensure(tile.BufferWidth, tile.BufferHeight, { GL_RGBA32F, GL_R32F },
            false, "offscreen image", error))
      {
        return false;
      }
      target.Framebuffer = this->ImageTarget.Framebuffer();
      glBindFramebuffer(GL_DRAW_FRAMEBUFFER, target.Framebuffer);
      const GLfloat zero[4] = { 0, 0, 0, 0 };
      glClearBufferfv(GL_COLOR, 0, zero);
      glClearBufferfv(GL_COLOR, 1, zero);
    }
    const bool resolveOnly = i == 0 && held < tiles.size();
    if (!this->RenderTile(frame, target, lodItems, tile, i == 0, resolveOnly, error))
    {
      return false;
    }
    if (offscreen)
    {
      Tile inImage = tile; // the image holds the region only
      inImage.X -= frame.RegionX;
      inImage.Y -= frame.RegionY;
      ReadTile(
        ea ? this->ImageTarget.Framebuffer() : this->Column.Framebuffer(), ea, inImage, *image);
    }
    if (offscreen || settings.CollectStatistics)
    {
      this->CollectStats(settings, tile, i > 0);
    }
    if (offscreen)
    {
      this->TileTimers.Accumulate(i == 0, this->Stats.PassMilliSeconds);
    }
  }
  this->Stats.SetUpBatchesRun = this->Rasterizer.SetUpDispatches();
  if (holdable)
  {
    this->HeldRays = this->KeyOf(frame, tiles.back());
  }
  return true;
}

std::size_t PhaseSpaceGLEngine::Internals::HeldTile(
  const FrameDescription& frame, const std::vector<Tile>& tiles) const
{
  const GPURenderSettings& s = frame.Settings;
  if (!this->HeldRays ||
    !this->Rays.Holds(tiles[0].BufferWidth, tiles[0].BufferHeight, s.K, s.GridSlices))
  {
    return tiles.size();
  }
  for (std::size_t i = 0; i < tiles.size(); ++i)
  {
    if (*this->HeldRays == this->KeyOf(frame, tiles[i]))
    {
      return i;
    }
  }
  return tiles.size();
}

/// One tile's passes: emission-absorption depth range, k-buffer, resolve; column mode the
/// column pass, and on screen its resolve. The raster, buffers and targets are the tile's;
/// the camera stays the whole image's.
bool PhaseSpaceGLEngine::Internals::RenderTile(const FrameDescription& frame,
  const ResolveTarget& target, const std::vector<LodDrawItem>& lodItems, const Tile& tile,
  bool firstTile, bool resolveOnly, std::string& error)
{
  const GPURenderSettings& settings = frame.Settings;
  const bool offscreen = frame.Target.Offscreen;
  const bool column = settings.Mode == RenderMode::ColumnDensity;
  CameraFrame camera;
  try
  {
    camera = CameraFrame::Make(frame.View, settings.Width, settings.Height);
    if ((!column || !offscreen) && this->HasTransfer)
    {
      ValidateTransferFunction(this->Transfer);
    }
  }
  catch (const std::exception& e)
  {
    error = std::string("PhaseSpaceGLEngine: ") + e.what();
    return false;
  }
  // A draw list of the grid's nodes: levels of detail, or the full-resolution nodes.
  const bool lod = !lodItems.empty();
  TileDraw draw;
  // A tile resolved alone submits no tets: its plan is counted nowhere.
  std::vector<std::size_t> notSubmitted(this->Stats.TetsDrawnPerLevel.size(), 0);
  if (!this->Rasterizer.Plan(lod, lodItems, camera, tile,
        settings.SetUpPrePass && settings.RectangleCoverage, column && camera.Parallel,
        resolveOnly ? notSubmitted : this->Stats.TetsDrawnPerLevel, draw, error) ||
    (!column && !this->Rasterizer.ChooseListBuild(settings.K, settings.RegisterList, draw, error)))
  {
    return false;
  }
  this->Stats.KBufferListSlots = draw.ListSlots;
  draw.WalkDepthRange = WalksDepthRange(settings.DepthRange, draw, this->Context.Caps);
  // Built at the first frame that walks: a GPU rasterises (Automatic) and never needs it.
  if (!column && draw.WalkDepthRange &&
    !this->Context.Shaders.Ensure(ProgramKind::DepthRangeWalk, MeshKind::Generic, error))
  {
    return false;
  }
  this->Stats.DepthRangeWalked = !column && draw.WalkDepthRange;
  const PassFrame pass{ settings, camera, tile, draw, this->Geometry, this->Rasterizer,
    SliceScene{ this->SceneLo(), this->SceneHi(), this->Geometry.TypicalDensity() } };
  SetPassState();
  glBindVertexArray(this->EmptyVAO);
  this->Geometry.Bind();
  if (firstTile)
  {
    this->Timer.MarkStart();
  }
  this->TileTimers.Mark(0);
  if (column)
  {
    if (!this->Column.Draw(pass, error))
    {
      return false;
    }
    this->TileTimers.Mark(1);
    this->TileTimers.Mark(2);
    if (offscreen)
    {
      this->Timer.MarkEnd();
      this->TileTimers.Mark(3);
      return true;
    }
    // On screen: the resolve maps the column density through the transfer function.
    glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT);
  }
  else
  {
    if (!this->Rays.Ensure(
          tile.BufferWidth, tile.BufferHeight, settings.K, settings.GridSlices, error))
    {
      return false;
    }
    if (!resolveOnly)
    {
      this->Rays.Clear();
    }
    this->Rays.BindForTetPasses();
    glViewport(0, 0, tile.Width, tile.Height);
    if (this->Geometry.NumberOfTets() > 0 && !resolveOnly)
    {
      DrawDepthRangePass(pass, this->Context.Shaders, this->Rays);
      this->TileTimers.Mark(1);
      const bool counting = offscreen || settings.CollectStatistics;
      this->TileChordsThroughList =
        DrawKBufferPass(pass, this->Context.Shaders, this->Rays, counting);
    }
    else
    {
      this->TileTimers.Mark(1);
    }
    this->TileTimers.Mark(2);
  }
  this->Resolve.Draw(pass, this->Transfer, target, this->Rays,
    settings.Mode == RenderMode::EmissionAbsorption ? this->Rays.ColumnTexture()
                                                    : this->Column.Texture());
  this->Timer.MarkEnd();
  this->TileTimers.Mark(3);
  if (settings.CalibrateFloor && offscreen && draw.PrePass && this->Geometry.NumberOfTets() > 0)
  {
    return this->Floor.Run(pass, this->Rays, firstTile, this->Stats, error);
  }
  return true;
}

/// Render()'s frame at 1/r resolution (r = ImageReduction): the image of ceil(W/r) x
/// ceil(H/r) pixels of r x r output pixels each, centred on the viewport (its camera's view
/// is widened by the overhang, so every reduced pixel's ray is the output image's ray
/// through that pixel's centre), rendered into the magnify pass's target and magnified
/// bilinearly over the output. The LOD pixel error stays in output pixels; opaque depths
/// are read at each reduced pixel's centre.
bool PhaseSpaceGLEngine::Internals::RenderReduced(const FrameDescription& full, std::string& error)
{
  const GPURenderSettings& settings = full.Settings;
  const int r = settings.ImageReduction;
  FrameDescription reduced = full;
  reduced.Settings.ImageReduction = 1;
  reduced.Settings.ViewportX = reduced.Settings.ViewportY = 0;
  reduced.Settings.Width = (settings.Width + r - 1) / r;
  reduced.Settings.Height = (settings.Height + r - 1) / r;
  reduced.Settings.LodPixelError = settings.LodPixelError / r;
  reduced.RegionWidth = reduced.Settings.Width;
  reduced.RegionHeight = reduced.Settings.Height;
  const double grow = static_cast<double>(reduced.Settings.Height) * r / settings.Height;
  if (full.View.Parallel)
  {
    reduced.View.ParallelScale *= grow;
  }
  else
  {
    const double halfAngle = 0.5 * glm::radians(full.View.ViewAngleDegrees);
    reduced.View.ViewAngleDegrees = 2.0 * glm::degrees(std::atan(std::tan(halfAngle) * grow));
  }
  const glm::vec2 overhang(0.5f * static_cast<float>(reduced.Settings.Width * r - settings.Width),
    0.5f * static_cast<float>(reduced.Settings.Height * r - settings.Height));
  if (!this->Magnify.Prepare(reduced.Settings.Width, reduced.Settings.Height, error))
  {
    return false;
  }
  reduced.Target.Framebuffer = this->Magnify.Framebuffer();
  reduced.Target.ViewportX = reduced.Target.ViewportY = 0;
  reduced.Target.OpaqueScale = static_cast<float>(r);
  reduced.Target.OpaqueOffset = overhang;
  reduced.Target.OpaqueSize = glm::ivec2(settings.Width, settings.Height);
  if (!this->RenderTiles(reduced, nullptr, error))
  {
    return false;
  }
  this->Magnify.Draw(full.Target.Framebuffer, settings.ViewportX, settings.ViewportY,
    settings.Width, settings.Height, r, overhang, reduced.Settings.Width, reduced.Settings.Height);
  this->Timer.MarkEnd();
  return true;
}

void PhaseSpaceGLEngine::Internals::CollectStats(
  const GPURenderSettings& settings, const Tile& tile, bool accumulate)
{
  if (!accumulate)
  {
    this->Stats.FragmentsTotal = 0;
    this->Stats.EventsOverflowed = 0;
    this->Stats.MaxEventsPerPixel = 0;
    this->Stats.ChordsThroughList = 0;
    std::fill(std::begin(this->Stats.RecordsPerDrawClass),
      std::end(this->Stats.RecordsPerDrawClass), std::size_t(0));
  }
  if (settings.Mode != RenderMode::EmissionAbsorption)
  {
    return;
  }
  const EventCounts counts = this->Rays.CountEvents(tile, settings.K);
  this->Stats.FragmentsTotal += counts.Fragments;
  this->Stats.ChordsThroughList += this->TileChordsThroughList;
  this->TileChordsThroughList = 0;
  this->Stats.EventsOverflowed += counts.Overflowed;
  this->Stats.MaxEventsPerPixel = std::max(this->Stats.MaxEventsPerPixel, counts.Worst);
  std::size_t classes[3];
  this->Rays.CountRecordClasses(classes);
  for (int c = 0; c < 3; ++c)
  {
    this->Stats.RecordsPerDrawClass[c] += classes[c];
  }
}

bool PhaseSpaceGLEngine::Internals::UploadTransferFunction()
{
  this->TransferError.clear();
  return this->Resolve.SetTransferFunction(this->Transfer, this->TransferError);
}

// ---------------------------------------------------------------------------------------

PhaseSpaceGLEngine::PhaseSpaceGLEngine()
  : Impl(new Internals)
{
}

PhaseSpaceGLEngine::~PhaseSpaceGLEngine() = default;

void PhaseSpaceGLEngine::SetIndexRangeForTesting(std::uint64_t range)
{
  this->Impl->Context.IndexRange = range > 0 ? range : std::uint64_t(1) << 32;
  this->Impl->GeometryChanged();
}

void PhaseSpaceGLEngine::SetMaximumStorageBufferBytes(std::size_t bytes)
{
  this->Impl->Context.StorageLimit = bytes;
  this->Impl->GeometryChanged();
}

void PhaseSpaceGLEngine::SetForceSpinLock(bool force)
{
  this->Impl->ForceSpinLock = force;
}

void PhaseSpaceGLEngine::SetKBufferLockForTesting(KBufferLock lock)
{
  this->Impl->LockForTesting = lock;
}

namespace
{
/// A compile or link error in one line: the program and stage of its first line (without
/// "PhaseSpaceGLEngine: " and the #line legend), then the log's first line.
std::string FirstReason(const std::string& error)
{
  std::string head = error.substr(0, error.find('\n'));
  head = head.substr(0, head.find(" failed"));
  const std::string prefix = "PhaseSpaceGLEngine: ";
  if (head.rfind(prefix, 0) == 0)
  {
    head = head.substr(prefix.size());
  }
  std::size_t line = error.find('\n');
  while (line != std::string::npos && line + 1 < error.size() && error[line + 1] == '\n')
  {
    ++line;
  }
  const std::string log =
    line == std::string::npos ? "" : error.substr(line + 1, error.find('\n', line + 1) - line - 1);
  return log.empty() ? head : head + ": " + log;
}
} // namespace

/// After the interlock build failed with `error`: the spin lock, which needs nothing beyond
/// what the probe checked, keeps the engine usable; the capabilities keep the first line of
/// why. False (with the spin lock's own error) when it was the spin lock that failed.
bool PhaseSpaceGLEngine::Internals::BuildWithSpinLockInstead(std::string& error)
{
  if (this->Context.Lock == KBufferLock::SpinLock)
  {
    return false;
  }
  const std::string interlock = KBufferLockName(this->Context.Lock);
  const std::string why = FirstReason(error);
  this->Context.Lock = KBufferLock::SpinLock;
  if (!this->Context.Shaders.Build(this->Context.Caps, this->Context.Lock, error))
  {
    return false;
  }
  error.clear();
  this->Context.Caps.KBufferSynchronisation = std::string(KBufferLockName(KBufferLock::SpinLock)) +
    " (" + interlock + " did not build: " + why + ")";
  return true;
}

bool PhaseSpaceGLEngine::IsSupported(std::string& error)
{
  GLCapabilities caps;
  KBufferLock lock = KBufferLock::SpinLock;
  return ProbeCapabilities(false, caps, lock, error);
}

bool PhaseSpaceGLEngine::Initialize(std::string& error)
{
  Internals& d = *this->Impl;
  if (d.Context.Initialized)
  {
    return true;
  }
  if (!ProbeCapabilities(d.ForceSpinLock, d.Context.Caps, d.Context.Lock, error))
  {
    return false;
  }
  if (d.LockForTesting)
  {
    d.Context.Lock = *d.LockForTesting;
  }
  if (!d.Context.Shaders.Build(d.Context.Caps, d.Context.Lock, error) &&
    !d.BuildWithSpinLockInstead(error))
  {
    this->ReleaseGraphicsResources();
    return false;
  }
  glGenVertexArrays(1, &d.EmptyVAO);
  d.Timer.Create();
  d.TileTimers.Create();
  d.Context.Initialized = true;
  if (d.HasTransfer)
  {
    d.UploadTransferFunction(); // set before Initialize()
  }
  return true;
}

const GLCapabilities& PhaseSpaceGLEngine::GetCapabilities() const
{
  return this->Impl->Context.Caps;
}

void PhaseSpaceGLEngine::SetLagrangianParticles(
  const float* positions, const int dims[3], const double boxSize[3], double tetMass)
{
  this->Impl->GeometryChanged();
  this->Impl->ForgetBoxLod();
  this->Impl->Geometry.SetLagrangian(positions, dims, boxSize, tetMass);
}

void PhaseSpaceGLEngine::SetLagrangianBoxes(const LagrangianBoxSet& boxes)
{
  Internals& d = *this->Impl;
  d.GeometryChanged();
  d.ForgetBoxLod();
  d.Geometry.SetLagrangianBoxes(boxes);
  if (!d.Geometry.Error().empty() || boxes.Boxes.empty())
  {
    return; // a malformed set is reported by the next frame; no tree of it
  }
  // Built now: the points live on the GPU only once this returns.
  d.BoxLod = BuildBoxLodTree(boxes);
  d.BoxLodLo = glm::dvec3(1e300);
  d.BoxLodHi = glm::dvec3(-1e300);
  for (std::size_t r = 0; r < d.BoxLod.Tree.RootCount; ++r)
  {
    d.BoxLodLo = glm::min(d.BoxLodLo, glm::dvec3(d.BoxLod.Tree.Nodes[r].Lo));
    d.BoxLodHi = glm::max(d.BoxLodHi, glm::dvec3(d.BoxLod.Tree.Nodes[r].Hi));
  }
  d.Rasterizer.SetBoxLod(&d.BoxLod);
}

void PhaseSpaceGLEngine::SetTetrahedra(const float* points, std::size_t numberOfPoints,
  const std::uint32_t* connectivity, const float* density, std::size_t numberOfTets)
{
  this->Impl->GeometryChanged();
  this->Impl->ForgetBoxLod();
  this->Impl->Geometry.SetTetrahedra(points, numberOfPoints, connectivity, density, numberOfTets);
}

void PhaseSpaceGLEngine::SetTransferFunction(const TransferFunction& transferFunction)
{
  Internals& d = *this->Impl;
  d.Transfer = transferFunction;
  d.HasTransfer = true;
  if (d.Context.Initialized)
  {
    d.UploadTransferFunction();
  }
}

void PhaseSpaceGLEngine::SetCamera(const Camera& camera)
{
  this->Impl->View = camera;
  this->Impl->HasCamera = true;
}

std::size_t PhaseSpaceGLEngine::EstimateBytes(
  const GPURenderSettings& settings, bool offscreenImage) const
{
  // The levels of detail depend on the camera: only the full-resolution list is known here.
  const std::size_t lodItems = Internals::DrawsFullResolutionItems(settings)
    ? this->Impl->Geometry.FullResolutionItems().size()
    : 0;
  return this->Impl->FrameBytes(
    settings, lodItems, offscreenImage, settings.Width, settings.Height);
}

bool PhaseSpaceGLEngine::PollFrameTime()
{
  Internals& d = *this->Impl;
  double milliSeconds = 0.0;
  if (!d.Timer.Poll(milliSeconds))
  {
    return false;
  }
  d.Stats.MilliSeconds = milliSeconds;
  d.Stats.MilliSecondsFrameNumber = d.Timer.Frame();
  return true;
}

namespace
{
/// The frame's GL error, if it left one, as the engine's error.
bool CheckFrameErrors(bool ok, std::string& error)
{
  const GLenum code = glGetError();
  if (ok && code != GL_NO_ERROR)
  {
    error = std::string("PhaseSpaceGLEngine: GL error during the frame: ") + GLErrorName(code);
    return false;
  }
  return ok;
}
} // namespace

bool PhaseSpaceGLEngine::Render(const GPURenderSettings& settings, std::string& error)
{
  Internals& d = *this->Impl;
  if (!d.Validate(settings, error))
  {
    return false;
  }
  if (!d.HasTransfer)
  {
    error = "PhaseSpaceGLEngine: no transfer function set";
    return false;
  }
  DrainErrors();
  this->PollFrameTime();
  ++d.Stats.FrameNumber;
  bool ok = true;
  try
  {
    GLStateGuard saved;
    const FrameDescription frame = DescribeFrame(settings, d.View,
      ResolveTarget{ saved.DrawFramebuffer(), settings.ViewportX, settings.ViewportY, false });
    ok = frame.Settings.ImageReduction > 1 ? d.RenderReduced(frame, error)
                                           : d.RenderTiles(frame, nullptr, error);
  }
  catch (const std::exception& e) // logic errors, a bad WindowCenter (darksheet::Error)
  {
    error = e.what();
    ok = false;
  }
  // A frame that ran the resolve alone says nothing of what a frame of this view costs
  // (the interactive coarsening adapts to these times): the last full frame's time stays.
  d.Timer.SetPending(ok && d.Stats.TilesResolvedAlone == 0, d.Stats.FrameNumber);
  d.Stats.BytesAllocated = d.Context.Registry.HeldBytes();
  return CheckFrameErrors(ok, error);
}

bool PhaseSpaceGLEngine::RenderToImage(
  const GPURenderSettings& settings, Image& image, std::string& error)
{
  Internals& d = *this->Impl;
  if (!d.Validate(settings, error))
  {
    return false;
  }
  DrainErrors();
  const std::size_t pixels = static_cast<std::size_t>(settings.Width) * settings.Height;
  image.Width = settings.Width;
  image.Height = settings.Height;
  image.RGBA.assign(pixels, glm::vec4(0.0f));
  image.ColumnDensity.assign(pixels, 0.0f);
  bool ok = true;
  try
  {
    GLStateGuard saved;
    ResolveTarget offscreen;
    offscreen.Offscreen = true;
    const FrameDescription frame = DescribeFrame(settings, d.View, offscreen);
    ok = d.RenderTiles(frame, &image, error);
    if (ok)
    {
      d.Stats.MilliSeconds = d.Timer.Wait();
      if (settings.CalibrateFloor && d.Stats.Tiles > 1)
      {
        // The frame's stamps enclose the calibration of every tile but the last: the
        // frame is then its tiles' passes alone.
        d.Stats.MilliSeconds =
          d.Stats.PassMilliSeconds[0] + d.Stats.PassMilliSeconds[1] + d.Stats.PassMilliSeconds[2];
      }
    }
  }
  catch (const std::exception& e) // logic errors, a bad WindowCenter (darksheet::Error)
  {
    error = e.what();
    ok = false;
  }
  d.Stats.BytesAllocated = d.Context.Registry.HeldBytes();
  return CheckFrameErrors(ok, error);
}

const GPUFrameStats& PhaseSpaceGLEngine::GetLastFrameStats() const
{
  return this->Impl->Stats;
}

void PhaseSpaceGLEngine::GetMeshBounds(double lo[3], double hi[3]) const
{
  for (int a = 0; a < 3; ++a)
  {
    lo[a] = this->Impl->Geometry.Lo()[a];
    hi[a] = this->Impl->Geometry.Hi()[a];
  }
}

void PhaseSpaceGLEngine::ReleaseGraphicsResources()
{
  Internals& d = *this->Impl;
  d.GeometryChanged();
  d.Geometry.Release();
  d.ForgetBoxLod(); // with the geometry it is the level of detail of
  d.Rasterizer.ReleaseSetUp();
  d.Rays.Release();
  d.Context.Registry.ReleaseAll();
  d.Context.Shaders.Release();
  if (d.EmptyVAO)
  {
    glDeleteVertexArrays(1, &d.EmptyVAO);
    d.EmptyVAO = 0;
  }
  d.Timer.Release();
  d.TileTimers.Release();
  d.Floor.Release();
  d.Context.Initialized = false;
  d.Stats = GPUFrameStats();
}

} // namespace darksheet
