// DarkSheet core: the exact CPU reference renderer (see ReferenceRenderer.h).
//
// Pipeline: validate -> project every point once into "view space" -> bin visible tets into
// fixed image tiles by their pixel footprints (counting sort, so each tile's list is in tet
// order) -> worker threads take tiles and render each from its own list -> the calling
// thread reports progress. View space is chosen so the per-tile work is cheap:
//  - parallel camera: (x, y) in pixel units (pixel (i, j) covers [i, i+1) x [j, j+1)) and
//    depth w in world units, so rays are x, y = const with t = w, pixel columns are
//    axis-aligned boxes and a volume in these units times rho is directly the pixel value;
//  - perspective camera: world units in the camera frame (right, up, forward) relative to
//    the eye, so rays start at the origin.
#include "Core/Render/ReferenceRenderer.h"

#include "Core/Common/Error.h"
#include "Core/Mesh/BoxLod.h"
#include "Core/Mesh/LagrangianBoxes.h"
#include "Core/Mesh/PhaseSpaceMesh.h"
#include "Core/Render/ConvexClip.h"

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <limits>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace darksheet
{
namespace
{

/// Tile edge in pixels. Ray modes keep one event list per tile pixel; column-density
/// clipping re-clips tets straddling tile edges, so it prefers bigger tiles.
constexpr int RayTileSize = 16;
constexpr int ColumnTileSize = 32;

/// A tet is ignored as flat when |det| <= this times the product of its edge lengths from
/// corner 0 (a scale-free sliver test: such a tet has no meaningful volume or density).
constexpr double FlatTetTolerance = 1e-12;

/// Slack, in pixels, when deciding which pixel centres a tet's projection may cover; the
/// exact ray/tet test decides, this only keeps rounding from dropping a grazed pixel.
constexpr double FootprintSlack = 1e-7;

// ---------------------------------------------------------------------------------------
// Ray / tetrahedron clipping.

/// The four face planes of a tet, outward, relative to corner 0 (for precision).
struct PreparedTet
{
  glm::dvec3 Origin;
  glm::dvec3 Normals[4];
  double Offsets[4];
};

double Determinant(const glm::dvec3 corners[4])
{
  return glm::dot(
    corners[1] - corners[0], glm::cross(corners[2] - corners[0], corners[3] - corners[0]));
}

bool IsFlat(const glm::dvec3 corners[4], double determinant)
{
  const double scale = glm::length(corners[1] - corners[0]) * glm::length(corners[2] - corners[0]) *
    glm::length(corners[3] - corners[0]);
  return !(std::abs(determinant) > FlatTetTolerance * scale);
}

/// Orientation comes from the opposite corner, so the corner order (winding) of the input
/// does not matter.
void PrepareTetPlanes(const glm::dvec3 corners[4], PreparedTet& tet)
{
  tet.Origin = corners[0];
  glm::dvec3 local[4];
  for (int k = 0; k < 4; ++k)
  {
    local[k] = corners[k] - tet.Origin;
  }
  for (int face = 0; face < 4; ++face)
  {
    const glm::dvec3& a = local[(face + 1) % 4];
    const glm::dvec3& b = local[(face + 2) % 4];
    const glm::dvec3& c = local[(face + 3) % 4];
    glm::dvec3 normal = glm::cross(b - a, c - a);
    double offset = glm::dot(normal, a);
    if (glm::dot(normal, local[face]) > offset)
    {
      normal = -normal;
      offset = -offset;
    }
    tet.Normals[face] = normal;
    tet.Offsets[face] = offset;
  }
}

bool PrepareTet(const glm::dvec3 corners[4], PreparedTet& tet)
{
  if (IsFlat(corners, Determinant(corners)))
  {
    return false;
  }
  PrepareTetPlanes(corners, tet);
  return true;
}

/// Tie-break for a ray lying exactly in a face's plane: the tet owns the ray when its
/// outward normal is lexicographically positive. This is the outcome of shifting the ray by
/// an infinitesimal -(1, e, e^2), so exactly one of two tets sharing the face owns it, and
/// exactly one tet around a shared edge (as the top-left rule does for rasterisers).
bool OwnsTiedFace(const glm::dvec3& normal)
{
  if (normal.x != 0.0)
  {
    return normal.x > 0.0;
  }
  if (normal.y != 0.0)
  {
    return normal.y > 0.0;
  }
  return normal.z > 0.0;
}

/// ClipChord for a ray parallel to some face (a zero slope): outside that face, or exactly
/// in its plane. The latter happens for real with axis-aligned cameras on lattice meshes,
/// where both tets sharing the face would otherwise claim (or both drop) the whole chord;
/// see OwnsTiedFace.
bool ClipChordWithParallelFace(
  const PreparedTet& tet, const double room[4], const double slope[4], double& tIn, double& tOut)
{
  double enter = 0.0;
  double leave = std::numeric_limits<double>::infinity();
  for (int face = 0; face < 4; ++face)
  {
    if (slope[face] == 0.0)
    {
      if (room[face] < 0.0 || (room[face] == 0.0 && !OwnsTiedFace(tet.Normals[face])))
      {
        return false;
      }
      continue;
    }
    const double t = room[face] / slope[face];
    if (slope[face] > 0.0)
    {
      leave = std::min(leave, t);
    }
    else
    {
      enter = std::max(enter, t);
    }
  }
  tIn = enter;
  tOut = leave;
  return enter < leave;
}

/// Cyrus-Beck on precomputed terms: the ray o + t d is inside face f where
/// t * slope[f] <= room[f], slope = Normal·d and room = Offset - Normal·(o - Origin).
/// The tile renderer computes the terms that do not change between its rays once per tet.
/// The four faces are clipped without a branch (selects, no early exit: enter only grows
/// and leave only shrinks, so the chord is empty at the end exactly when it was empty after
/// some face); a zero slope takes ClipChordWithParallelFace.
inline bool ClipChord(
  const PreparedTet& tet, const double room[4], const double slope[4], double& tIn, double& tOut)
{
  double enter = 0.0;
  double leave = std::numeric_limits<double>::infinity();
  bool parallel = false;
  for (int face = 0; face < 4; ++face)
  {
    const double t = room[face] / slope[face];
    enter = slope[face] < 0.0 ? std::max(enter, t) : enter;
    leave = slope[face] > 0.0 ? std::min(leave, t) : leave;
    parallel |= slope[face] == 0.0;
  }
  if (parallel)
  {
    return ClipChordWithParallelFace(tet, room, slope, tIn, tOut);
  }
  tIn = enter;
  tOut = leave;
  return enter < leave;
}

/// The room terms of ClipChord for rays from `origin`.
inline void RayRooms(const PreparedTet& tet, const glm::dvec3& origin, double room[4])
{
  const glm::dvec3 localOrigin = origin - tet.Origin;
  for (int face = 0; face < 4; ++face)
  {
    room[face] = tet.Offsets[face] - glm::dot(tet.Normals[face], localOrigin);
  }
}

/// The slope terms of ClipChord for rays along `direction`.
inline void RaySlopes(const PreparedTet& tet, const glm::dvec3& direction, double slope[4])
{
  for (int face = 0; face < 4; ++face)
  {
    slope[face] = glm::dot(tet.Normals[face], direction);
  }
}

/// Clips the ray o + t d, t >= 0, to the tet.
bool ClipRay(const PreparedTet& tet, const glm::dvec3& origin, const glm::dvec3& direction,
  double& tIn, double& tOut)
{
  double room[4], slope[4];
  RayRooms(tet, origin, room);
  RaySlopes(tet, direction, slope);
  return ClipChord(tet, room, slope, tIn, tOut);
}

// ---------------------------------------------------------------------------------------
// The prepared scene: camera frame, view-space points, validated inputs.

struct Scene
{
  const TetMeshView* Mesh = nullptr;
  /// Box mode (TetMeshView::Boxes): tets are made from the boxes on the fly, and nothing
  /// is held per point (no ViewPoints).
  const LagrangianBoxSet* Boxes = nullptr;
  std::optional<BoxTetGeometry> BoxTets;
  /// Box LOD mode (TetMeshView::BoxLod): the tets are the selection's, made on the fly.
  const BoxLodSelection* BoxLod = nullptr;
  const TransferFunction* Transfer = nullptr;
  CameraFrame Frame;
  RenderMode Mode = RenderMode::EmissionAbsorption;
  bool ClipColumns = false; ///< parallel ColumnDensity: exact mass per pixel column
  int TileSize = RayTileSize;
  int TilesX = 0;
  int TilesY = 0;
  std::vector<glm::dvec3> ViewPoints;
  double PixelSize = 1.0; ///< world units per pixel (parallel)
  /// The rendered pixels (inclusive, whole-image coordinates) and the first tile of the
  /// whole image's tile grid that they touch: tiles stay anchored to the whole image, so a
  /// region computes every pixel exactly as the whole image does.
  int RegionX0 = 0, RegionY0 = 0, RegionX1 = -1, RegionY1 = -1;
  int FirstTileX = 0, FirstTileY = 0;
  /// ReferenceRenderSettings::RayEnd (per region pixel), or null.
  const float* RayEnd = nullptr;
  /// ReferenceRenderSettings::Brick.
  RayBrick Brick;
  /// ReferenceRenderSettings::PixelEvents, or null.
  const std::function<void(int, int, const std::vector<DensityEvent>&)>* PixelEvents = nullptr;

  /// A point in view space (see the file comment), from its float coordinates.
  glm::dvec3 ToView(const float* xyz) const
  {
    const glm::dvec3 p(xyz[0], xyz[1], xyz[2]);
    const glm::dvec3 d = p - this->Frame.Eye;
    glm::dvec3 view(
      glm::dot(d, this->Frame.Right), glm::dot(d, this->Frame.Up), glm::dot(d, this->Frame.Forward));
    if (this->Frame.Parallel)
    {
      view.x = (view.x + this->Frame.HalfWidth) / this->PixelSize;
      view.y = (view.y + this->Frame.HalfHeight) / this->PixelSize;
    }
    return view;
  }

  /// The tet's corners in view space and its density. In box mode both come from the
  /// boxes (LagrangianBoxes.h: the explicit mesh's float corners and density, bit for bit),
  /// and the corners take the same ToView as the explicit mesh's points.
  float Tet(std::size_t tet, glm::dvec3 corners[4]) const
  {
    return this->Boxes ? this->BoxTet(tet, corners) : this->ExplicitTet(tet, corners);
  }

  float ExplicitTet(std::size_t tet, glm::dvec3 corners[4]) const
  {
    const float* xyz[4];
    for (int k = 0; k < 4; ++k)
    {
      const auto point = static_cast<std::size_t>(this->Mesh->Vertex(tet, k));
      corners[k] = this->ViewPoints[point];
      xyz[k] = &this->Mesh->Points[3 * point];
    }
    return this->OutsideBrick(xyz) ? 0.0f : this->Mesh->Density[tet];
  }

  /// True when the tet with world corners `xyz` lies outside the closed brick: every ray's
  /// chord through it then lies outside the ray's brick interval, so it adds nothing, and
  /// it is drawn as invisible (density 0: no footprint) instead of being clipped away
  /// pixel by pixel. A rank of a distributed render holds every tet of every Lagrangian
  /// box that meets its brick, and most tets of a box stretched across a cut miss it.
  bool OutsideBrick(const float* const xyz[4]) const
  {
    if (!this->Brick.Enabled)
    {
      return false;
    }
    for (int a = 0; a < 3; ++a)
    {
      const float lo = std::min(std::min(xyz[0][a], xyz[1][a]), std::min(xyz[2][a], xyz[3][a]));
      const float hi = std::max(std::max(xyz[0][a], xyz[1][a]), std::max(xyz[2][a], xyz[3][a]));
      if (hi < this->Brick.Min[a] || lo > this->Brick.Max[a])
      {
        return true;
      }
    }
    return false;
  }

  float BoxTet(std::size_t tet, glm::dvec3 corners[4]) const
  {
    // Threads walk tets mostly in order: the box (or item) of the last one is the best guess.
    thread_local std::size_t lastBox = 0;
    float xyz[4][3];
    float density = 0.0f;
    if (this->BoxLod)
    {
      const std::size_t item = this->BoxLod->ItemOfTet(tet, lastBox);
      lastBox = item;
      density = this->BoxLod->Tet(item, tet - this->BoxLod->FirstTet[item], xyz);
    }
    else
    {
      const std::size_t box = this->BoxTets->BoxOfTet(tet, lastBox);
      lastBox = box;
      density = this->BoxTets->Tet(box, tet - this->Boxes->FirstTet[box], xyz);
    }
    for (int k = 0; k < 4; ++k)
    {
      corners[k] = this->ToView(xyz[k]);
    }
    const float* world[4] = { xyz[0], xyz[1], xyz[2], xyz[3] };
    return this->OutsideBrick(world) ? 0.0f : density;
  }

  int RegionWidth() const { return this->RegionX1 - this->RegionX0 + 1; }

  /// Index in the output (region) image of pixel (px, py) of the whole image.
  std::size_t OutputIndex(int px, int py) const
  {
    return static_cast<std::size_t>(py - this->RegionY0) * this->RegionWidth() +
      (px - this->RegionX0);
  }

  /// The ray end of pixel (px, py) of the whole image, +inf without RayEnd.
  double RayEndAt(int px, int py) const
  {
    if (!this->RayEnd)
    {
      return std::numeric_limits<double>::infinity();
    }
    return this->RayEnd[this->OutputIndex(px, py)];
  }

  /// Pixel coordinates of a view-space point (w > 0 for perspective).
  glm::dvec2 ToPixel(const glm::dvec3& p) const
  {
    if (this->Frame.Parallel)
    {
      return { p.x, p.y };
    }
    return { (p.x / (p.z * this->Frame.HalfWidth) + 1.0) * 0.5 * this->Frame.Width,
      (p.y / (p.z * this->Frame.HalfHeight) + 1.0) * 0.5 * this->Frame.Height };
  }

  /// The view-space ray through image point (x, y) in pixel units.
  void ViewRay(double x, double y, glm::dvec3& origin, glm::dvec3& direction) const
  {
    if (this->Frame.Parallel)
    {
      origin = { x, y, 0.0 };
      direction = { 0.0, 0.0, 1.0 };
      return;
    }
    origin = glm::dvec3(0.0);
    const double a = (2.0 * x / this->Frame.Width - 1.0) * this->Frame.HalfWidth;
    const double b = (2.0 * y / this->Frame.Height - 1.0) * this->Frame.HalfHeight;
    direction = glm::normalize(glm::dvec3(a, b, 1.0));
  }
};

/// Inclusive pixel rectangle.
struct PixelRange
{
  int X0 = 0, X1 = -1, Y0 = 0, Y1 = -1;
  bool IsEmpty() const { return this->X0 > this->X1 || this->Y0 > this->Y1; }
};

int ClampToInt(double value)
{
  constexpr double limit = 1e9; // far outside any image, safely inside int
  return static_cast<int>(std::max(-limit, std::min(limit, value)));
}

/// A tet's corners projected to pixel coordinates (valid when Bounded: not for a
/// perspective tet straddling the eye plane, whose projection is unbounded).
struct ProjectedTet
{
  bool Bounded = false;
  glm::dvec2 Corners[4];
};

/// The pixels whose sample a tet (its view-space corners and density, Scene::Tet) can
/// affect: pixel centres inside its projected bounds in ray modes, pixel columns it
/// overlaps when clipping columns. Empty for tets that are invisible (behind the camera,
/// off screen, rho <= 0 or flat). Unclamped indices are returned through `unclamped` (used
/// by the column clipper's fast path), the projected corners through `projected`.
PixelRange Footprint(const Scene& scene, const glm::dvec3 corners[4], float density,
  PixelRange* unclamped = nullptr, ProjectedTet* projected = nullptr)
{
  PixelRange none;
  if (!(density > 0.0f) || !std::isfinite(density))
  {
    return none;
  }
  if (IsFlat(corners, Determinant(corners)))
  {
    return none;
  }
  double wMin = corners[0].z;
  double wMax = corners[0].z;
  for (int k = 1; k < 4; ++k)
  {
    wMin = std::min(wMin, corners[k].z);
    wMax = std::max(wMax, corners[k].z);
  }
  if (!(wMax > 0.0))
  {
    return none; // entirely behind the eye / the camera plane
  }

  const int width = scene.Frame.Width;
  const int height = scene.Frame.Height;
  PixelRange range;
  if (!scene.Frame.Parallel && !(wMin > 0.0))
  {
    // Straddles the eye plane: its projection is unbounded, so every pixel may see it; the
    // ray clipping (t >= 0) gets each pixel right.
    range = { 0, width - 1, 0, height - 1 };
  }
  else
  {
    glm::dvec2 lo = scene.ToPixel(corners[0]);
    glm::dvec2 hi = lo;
    if (projected)
    {
      projected->Bounded = true;
      projected->Corners[0] = lo;
    }
    for (int k = 1; k < 4; ++k)
    {
      const glm::dvec2 p = scene.ToPixel(corners[k]);
      lo = glm::min(lo, p);
      hi = glm::max(hi, p);
      if (projected)
      {
        projected->Corners[k] = p;
      }
    }
    if (scene.ClipColumns)
    {
      range = { ClampToInt(std::floor(lo.x)), ClampToInt(std::floor(hi.x)),
        ClampToInt(std::floor(lo.y)), ClampToInt(std::floor(hi.y)) };
    }
    else
    {
      range = { ClampToInt(std::ceil(lo.x - 0.5 - FootprintSlack)),
        ClampToInt(std::floor(hi.x - 0.5 + FootprintSlack)),
        ClampToInt(std::ceil(lo.y - 0.5 - FootprintSlack)),
        ClampToInt(std::floor(hi.y - 0.5 + FootprintSlack)) };
    }
  }
  if (unclamped)
  {
    *unclamped = range;
  }
  range.X0 = std::max(range.X0, scene.RegionX0);
  range.Y0 = std::max(range.Y0, scene.RegionY0);
  range.X1 = std::min(range.X1, scene.RegionX1);
  range.Y1 = std::min(range.Y1, scene.RegionY1);
  return range;
}

/// Box mode: the set's bookkeeping agrees with its boxes (what Scene::Tet relies on to
/// stay inside the arrays), and the view has no explicit arrays besides.
void ValidateBoxes(const TetMeshView& mesh)
{
  const LagrangianBoxSet& set = *mesh.Boxes;
  auto fail = [](const std::string& why)
  { throw Error("RenderReference: the Lagrangian box set " + why); };
  if (mesh.Points || mesh.Connectivity32 || mesh.Connectivity64 || mesh.Density)
  {
    fail("comes with points, connectivity or density; a box-mode view has none");
  }
  const std::size_t tets = mesh.BoxLod ? mesh.BoxLod->NumberOfTets() : set.NumberOfTets();
  if (mesh.NumberOfTets != tets)
  {
    fail("has " + std::to_string(tets) + (mesh.BoxLod ? " level-of-detail" : "") +
      " tets, the view says " + std::to_string(mesh.NumberOfTets));
  }
  if (tets > std::numeric_limits<std::uint32_t>::max())
  {
    fail("has more than 2^32 - 1 tets, which are not supported");
  }
  if (mesh.BoxLod && (mesh.BoxLod->Boxes.get() != &set || !mesh.BoxLod->Tree ||
                       mesh.BoxLod->FirstTet.size() != mesh.BoxLod->Items.size() + 1))
  {
    fail("has a level-of-detail selection of another set, or without its tree");
  }
  for (std::size_t k = 0; mesh.BoxLod && k < mesh.BoxLod->Items.size(); ++k)
  {
    const LodDrawItem& item = mesh.BoxLod->Items[k];
    if (item.Node < 0 || static_cast<std::size_t>(item.Node) >= mesh.BoxLod->Tree->Tree.Nodes.size() ||
      item.Level < 0 ||
      item.Level > mesh.BoxLod->Tree->Tree.Nodes[static_cast<std::size_t>(item.Node)].MaxLevel)
    {
      fail("has a level-of-detail item that is not a node of its tree at a level it allows");
    }
  }
  if (set.Boxes.empty())
  {
    if (set.NumberOfTets() != 0 || !set.Points.empty())
    {
      fail("has tets or points but no boxes");
    }
    return;
  }
  if (set.FirstPoint.size() != set.Boxes.size() + 1 || set.FirstTet.size() != set.Boxes.size() + 1 ||
    set.FirstPoint[0] != 0 || set.FirstTet[0] != 0 || 3 * set.FirstPoint.back() != set.Points.size())
  {
    fail("has box offsets that do not match its boxes and points");
  }
  for (int a = 0; a < 3; ++a)
  {
    if (set.Grid.Dims[a] < 1 || !(set.BoxSize[a] > 0.0) || !std::isfinite(set.BoxSize[a]))
    {
      fail("has no grid or no positive box size");
    }
  }
  for (std::size_t b = 0; b < set.Boxes.size(); ++b)
  {
    const LagrangianBox& box = set.Boxes[b];
    if (box.Cells[0] < 1 || box.Cells[1] < 1 || box.Cells[2] < 1 ||
      set.FirstPoint[b + 1] - set.FirstPoint[b] != box.PointCount() ||
      set.FirstTet[b + 1] - set.FirstTet[b] != TetsPerCell * box.CellCount())
    {
      fail("box " + std::to_string(b) + " has cells, points or tets that do not agree");
    }
  }
}

void ValidateMesh(const TetMeshView& mesh)
{
  if (mesh.Boxes)
  {
    ValidateBoxes(mesh);
    return;
  }
  if (mesh.NumberOfTets == 0)
  {
    return;
  }
  if (!mesh.Points || !mesh.Density || (!mesh.Connectivity32 && !mesh.Connectivity64))
  {
    throw Error("RenderReference: the mesh has tets but no points, connectivity or density");
  }
  if (mesh.NumberOfTets > std::numeric_limits<std::uint32_t>::max())
  {
    throw Error("RenderReference: more than 2^32 - 1 tets are not supported");
  }
  const auto pointCount = static_cast<std::int64_t>(mesh.NumberOfPoints);
  for (std::size_t tet = 0; tet < mesh.NumberOfTets; ++tet)
  {
    for (int corner = 0; corner < 4; ++corner)
    {
      const std::int64_t index = mesh.Vertex(tet, corner);
      if (index < 0 || index >= pointCount)
      {
        throw Error("RenderReference: tet " + std::to_string(tet) + " corner " +
          std::to_string(corner) + " refers to point " + std::to_string(index) +
          ", out of range for " + std::to_string(pointCount) + " points");
      }
    }
  }
}

// ---------------------------------------------------------------------------------------
// Threads.

int ResolveThreadCount(int requested)
{
  if (requested < 0)
  {
    throw Error("RenderReference: NumberOfThreads must be >= 0 (0 = all cores), got " +
      std::to_string(requested));
  }
  if (requested > 0)
  {
    return requested;
  }
  return std::max(1u, std::thread::hardware_concurrency());
}

/// Runs a frame's work items: on the settings' executor or on our own threads, polling the
/// cancellation callback between items, rethrowing the first failure, and reporting
/// progress only from the thread that called RenderReference.
class WorkRunner
{
public:
  explicit WorkRunner(const ReferenceRenderSettings& settings)
    : ThreadCount(ResolveThreadCount(settings.NumberOfThreads))
    , Executor(settings.ParallelFor ? &settings.ParallelFor : nullptr)
    , Cancel(settings.Cancel ? &settings.Cancel : nullptr)
  {
  }

  /// body(item) for item in [0, count); onDone(done) reports progress (calling thread).
  void Run(std::size_t count, const std::function<void(std::size_t)>& body,
    const std::function<void(std::size_t)>& onDone = nullptr);

private:
  struct Batch;
  void RunOnOwnThreads(Batch& batch, const std::function<void(std::size_t)>& onDone);
  void RunOnExecutor(Batch& batch, const std::function<void(std::size_t)>& onDone);

  int ThreadCount;
  const std::function<void(int, const std::function<void(int)>&)>* Executor;
  const std::function<bool()>* Cancel;
};

/// The shared state of one Run.
struct WorkRunner::Batch
{
  std::size_t Count = 0;
  const std::function<void(std::size_t)>* Body = nullptr;
  const std::function<bool()>* Cancel = nullptr;
  std::atomic<std::size_t> Done{ 0 };
  std::atomic<bool> Stop{ false };
  bool Cancelled = false;     ///< under Mutex
  std::exception_ptr Failure; ///< under Mutex
  std::mutex Mutex;
  std::condition_variable Wake;

  void Fail(std::exception_ptr failure)
  {
    std::lock_guard<std::mutex> lock(this->Mutex);
    if (!this->Failure)
    {
      this->Failure = failure;
    }
    this->Stop = true;
  }

  /// One work item, unless the batch stopped or the caller asks to cancel.
  void Item(std::size_t item)
  {
    if (this->Stop)
    {
      return;
    }
    try
    {
      if (this->Cancel && (*this->Cancel)())
      {
        std::lock_guard<std::mutex> lock(this->Mutex);
        this->Cancelled = true;
        this->Stop = true;
        return;
      }
      (*this->Body)(item);
    }
    catch (...)
    {
      this->Fail(std::current_exception());
    }
    {
      std::lock_guard<std::mutex> lock(this->Mutex);
      ++this->Done;
    }
    this->Wake.notify_one();
  }
};

void WorkRunner::Run(std::size_t count, const std::function<void(std::size_t)>& body,
  const std::function<void(std::size_t)>& onDone)
{
  Batch batch;
  batch.Count = count;
  batch.Body = &body;
  batch.Cancel = this->Cancel;
  if (this->Executor)
  {
    this->RunOnExecutor(batch, onDone);
  }
  else
  {
    this->RunOnOwnThreads(batch, onDone);
  }
  if (batch.Failure)
  {
    std::rethrow_exception(batch.Failure);
  }
  if (batch.Cancelled)
  {
    throw Cancelled("RenderReference: cancelled by the caller");
  }
}

void WorkRunner::RunOnOwnThreads(Batch& batch, const std::function<void(std::size_t)>& onDone)
{
  std::atomic<std::size_t> next{ 0 };
  auto worker = [&]()
  {
    for (std::size_t item = next++; item < batch.Count && !batch.Stop; item = next++)
    {
      batch.Item(item);
    }
  };
  const std::size_t workers =
    std::max<std::size_t>(1, std::min<std::size_t>(this->ThreadCount, batch.Count));
  std::vector<std::thread> threads;
  threads.reserve(workers);
  for (std::size_t i = 0; i < workers; ++i)
  {
    threads.emplace_back(worker);
  }
  if (onDone)
  {
    std::size_t reported = 0;
    std::unique_lock<std::mutex> lock(batch.Mutex);
    while (reported < batch.Count && !batch.Stop)
    {
      batch.Wake.wait_for(lock, std::chrono::milliseconds(100));
      if (batch.Done != reported)
      {
        reported = batch.Done;
        lock.unlock();
        try
        {
          onDone(reported); // a throwing callback must not leave threads unjoined
        }
        catch (...)
        {
          batch.Fail(std::current_exception());
        }
        lock.lock();
      }
    }
  }
  for (std::thread& thread : threads)
  {
    thread.join();
  }
}

void WorkRunner::RunOnExecutor(Batch& batch, const std::function<void(std::size_t)>& onDone)
{
  if (batch.Count > static_cast<std::size_t>(std::numeric_limits<int>::max()))
  {
    throw Error(
      "RenderReference: too many work items for ParallelFor (" + std::to_string(batch.Count) + ")");
  }
  const std::thread::id caller = std::this_thread::get_id();
  std::size_t reported = 0; // only touched on the calling thread
  (*this->Executor)(static_cast<int>(batch.Count),
    [&](int item)
    {
      batch.Item(static_cast<std::size_t>(item));
      if (onDone && !batch.Stop && std::this_thread::get_id() == caller)
      {
        const std::size_t done = batch.Done;
        if (done > reported)
        {
          reported = done;
          try
          {
            onDone(done);
          }
          catch (...)
          {
            batch.Fail(std::current_exception());
          }
        }
      }
    });
}

void ProjectPoints(Scene& scene, WorkRunner& runner)
{
  const TetMeshView& mesh = *scene.Mesh;
  scene.ViewPoints.resize(mesh.NumberOfTets > 0 && !scene.Boxes ? mesh.NumberOfPoints : 0);
  const std::size_t count = scene.ViewPoints.size();
  const std::size_t chunkSize = 1 << 16;
  const std::size_t chunks = (count + chunkSize - 1) / chunkSize;
  runner.Run(chunks,
    [&](std::size_t chunk)
    {
      const std::size_t end = std::min(count, (chunk + 1) * chunkSize);
      for (std::size_t i = chunk * chunkSize; i < end; ++i)
      {
        scene.ViewPoints[i] = scene.ToView(&mesh.Points[3 * i]);
      }
    });
}

// ---------------------------------------------------------------------------------------
// Binning: a counting sort of visible tets into tiles, in tet order within each tile.
//
// The lists hold groups of consecutive tets: single tets for an explicit mesh; in box mode
// BoxTetGroup tets, binned by the union of their footprints, and a tile skips those of its
// groups' tets whose own footprint misses it (BoxTileTets, MeetsTile). Either way a tile
// renders exactly the tets whose footprint meets it, in tet order, so the images are the
// same bit for bit; the groups cut the lists' 4 bytes per tet and tile (some 65 bytes per
// particle at 64^3 and 512^2) by the group size, so that box mode holds little per
// particle. The price: a tile computes the corners of its groups' tets that miss it.

/// Tets per binned group in box mode: one cell. Larger groups shrink the lists further but
/// make every tile compute more tets that miss it (Zel'dovich 32^3 at 256^2: groups of 6
/// cost box mode 1 % more CPU time than tets binned singly, groups of 12 10 %, of 24 19 %).
constexpr std::size_t BoxTetGroup = TetsPerCell;

struct TileLists
{
  std::vector<std::size_t> Offsets; ///< tile -> start in Groups (size tiles + 1)
  std::vector<std::uint32_t> Groups;
  std::size_t GroupSize = 1; ///< tets per group: group g is tets [g * size, (g + 1) * size)
};

/// The pixels a tet can affect (Footprint), from the tet's index.
PixelRange TetFootprint(const Scene& scene, std::size_t tet)
{
  glm::dvec3 corners[4];
  const float density = scene.Tet(tet, corners);
  return Footprint(scene, corners, density);
}

/// The union of the footprints of the tets of group `group` (empty when all are).
PixelRange GroupFootprint(const Scene& scene, std::size_t group, std::size_t groupSize)
{
  const std::size_t end = std::min(scene.Mesh->NumberOfTets, (group + 1) * groupSize);
  PixelRange all;
  for (std::size_t tet = group * groupSize; tet < end; ++tet)
  {
    const PixelRange range = TetFootprint(scene, tet);
    if (range.IsEmpty())
    {
      continue;
    }
    if (all.IsEmpty())
    {
      all = range;
      continue;
    }
    all.X0 = std::min(all.X0, range.X0);
    all.Y0 = std::min(all.Y0, range.Y0);
    all.X1 = std::max(all.X1, range.X1);
    all.Y1 = std::max(all.Y1, range.Y1);
  }
  return all;
}

template <typename Visit>
void ForEachTileOfRange(const Scene& scene, const PixelRange& range, Visit&& visit)
{
  if (range.IsEmpty())
  {
    return;
  }
  const int size = scene.TileSize;
  for (int ty = range.Y0 / size; ty <= range.Y1 / size; ++ty)
  {
    for (int tx = range.X0 / size; tx <= range.X1 / size; ++tx)
    {
      visit(
        static_cast<std::size_t>(ty - scene.FirstTileY) * scene.TilesX + (tx - scene.FirstTileX));
    }
  }
}

TileLists BinTets(const Scene& scene, WorkRunner& runner)
{
  TileLists lists;
  lists.GroupSize = scene.Boxes ? BoxTetGroup : 1;
  const std::size_t groupSize = lists.GroupSize;
  const std::size_t groupCount = (scene.Mesh->NumberOfTets + groupSize - 1) / groupSize;
  const std::size_t tileCount = static_cast<std::size_t>(scene.TilesX) * scene.TilesY;
  // The filling pass recomputes the footprints rather than hold them from the counting
  // pass (16 bytes a group, as much as the lists).
  auto rangeOf = [&](std::size_t group)
  {
    return groupSize == 1 ? TetFootprint(scene, group) : GroupFootprint(scene, group, groupSize);
  };
  // A fixed chunk size keeps the work split independent of the thread count (the lists
  // come out in group order either way).
  const std::size_t chunkSize = (1 << 18) / groupSize;
  const std::size_t chunks = std::max<std::size_t>(1, (groupCount + chunkSize - 1) / chunkSize);
  std::vector<std::size_t> counts(chunks * tileCount, 0);
  runner.Run(chunks,
    [&](std::size_t chunk)
    {
      std::size_t* chunkCounts = &counts[chunk * tileCount];
      const std::size_t end = std::min(groupCount, (chunk + 1) * chunkSize);
      for (std::size_t group = chunk * chunkSize; group < end; ++group)
      {
        ForEachTileOfRange(
          scene, rangeOf(group), [&](std::size_t tile) { ++chunkCounts[tile]; });
      }
    });

  // Turn counts into per-(chunk, tile) write positions: tiles in order, chunks in order.
  lists.Offsets.assign(tileCount + 1, 0);
  std::size_t position = 0;
  for (std::size_t tile = 0; tile < tileCount; ++tile)
  {
    lists.Offsets[tile] = position;
    for (std::size_t chunk = 0; chunk < chunks; ++chunk)
    {
      const std::size_t count = counts[chunk * tileCount + tile];
      counts[chunk * tileCount + tile] = position;
      position += count;
    }
  }
  lists.Offsets[tileCount] = position;
  lists.Groups.resize(position);

  runner.Run(chunks,
    [&](std::size_t chunk)
    {
      std::size_t* cursor = &counts[chunk * tileCount];
      const std::size_t end = std::min(groupCount, (chunk + 1) * chunkSize);
      for (std::size_t group = chunk * chunkSize; group < end; ++group)
      {
        ForEachTileOfRange(scene, rangeOf(group), [&](std::size_t tile)
          { lists.Groups[cursor[tile]++] = static_cast<std::uint32_t>(group); });
      }
    });
  return lists;
}

// ---------------------------------------------------------------------------------------
// Tile rendering.

struct Tile
{
  int X0, Y0, X1, Y1; ///< inclusive pixel bounds
};

/// Whether a footprint meets the tile's pixels (always, for a tet binned on its own).
bool MeetsTile(const PixelRange& range, const Tile& tile)
{
  return !range.IsEmpty() && range.X0 <= tile.X1 && range.X1 >= tile.X0 && range.Y0 <= tile.Y1 &&
    range.Y1 >= tile.Y0;
}

/// The tets a tile renders, for the tile loops (templates on it, so that the explicit
/// mode's loops stay the simple loops they were): an explicit mesh's tile list, whose tets
/// all meet the tile...
class ExplicitTileTets
{
public:
  static constexpr bool Grouped = false;

  ExplicitTileTets(const TileLists& lists, std::size_t tile)
    : Tets(lists.Groups.data() + lists.Offsets[tile])
    , Count(lists.Offsets[tile + 1] - lists.Offsets[tile])
  {
  }

  bool Next(std::size_t& tet)
  {
    if (this->N == this->Count)
    {
      return false;
    }
    tet = this->Tets[this->N++];
    return true;
  }

  static float Tet(const Scene& scene, std::size_t tet, glm::dvec3 corners[4])
  {
    return scene.ExplicitTet(tet, corners);
  }

private:
  const std::uint32_t* Tets;
  std::size_t Count;
  std::size_t N = 0;
};

/// ...or the tets of a box-mode tile's binned groups, in tet order, some of which may miss
/// the tile (MeetsTile).
class BoxTileTets
{
public:
  static constexpr bool Grouped = true;

  BoxTileTets(const TileLists& lists, std::size_t tile, std::size_t tetCount)
    : Groups(lists.Groups.data())
    , Group(lists.Offsets[tile])
    , GroupEnd(lists.Offsets[tile + 1])
    , GroupSize(lists.GroupSize)
    , TetCount(tetCount)
  {
  }

  bool Next(std::size_t& tet)
  {
    while (this->Current == this->End)
    {
      if (this->Group == this->GroupEnd)
      {
        return false;
      }
      this->Current = static_cast<std::size_t>(this->Groups[this->Group++]) * this->GroupSize;
      this->End = std::min(this->TetCount, this->Current + this->GroupSize);
    }
    tet = this->Current++;
    return true;
  }

  static float Tet(const Scene& scene, std::size_t tet, glm::dvec3 corners[4])
  {
    return scene.BoxTet(tet, corners);
  }

private:
  const std::uint32_t* Groups;
  std::size_t Group, GroupEnd, GroupSize, TetCount;
  std::size_t Current = 0, End = 0;
};

Tile TileBounds(const Scene& scene, std::size_t tile)
{
  const int size = scene.TileSize;
  const int tx = static_cast<int>(tile % scene.TilesX) + scene.FirstTileX;
  const int ty = static_cast<int>(tile / scene.TilesX) + scene.FirstTileY;
  return { tx * size, ty * size, std::min(scene.Frame.Width, (tx + 1) * size) - 1,
    std::min(scene.Frame.Height, (ty + 1) * size) - 1 };
}

/// Per-thread scratch for ray tiles.
struct RayScratch
{
  std::vector<std::vector<DensityEvent>> Events; ///< per tile pixel
  std::vector<double> Column;                    ///< per tile pixel
  std::vector<glm::dvec3> Rays; ///< per tile pixel: direction (perspective) or origin
  std::vector<double> Start;    ///< per tile pixel: where the ray enters the brick (or 0)
  std::vector<double> End;      ///< per tile pixel: min(brick exit, RayEnd)
  TransferFunctionMemo Memo;    ///< reset per tile (the transfer function is the frame's)
};

/// Slack, in pixels, of the row spans below. A ray the exact test accepts lies inside the
/// tet's projection up to rounding, which the flatness tolerance bounds far below this;
/// a wider span only costs a few more exact tests.
constexpr double SpanSlack = 0.05;

/// The six corner-to-corner segments of a projected tet, set up once per tet for RowSpan:
/// each non-horizontal one's y range and dx/dy (the quotient RowSpan's crossing takes, so
/// it is the same bits as dividing per row).
struct ProjectedSegments
{
  int Count = 0;
  glm::dvec2 Start[6];
  double Lo[6], Hi[6], Slope[6];

  ProjectedSegments() = default; // no segments: an unbounded projection
  explicit ProjectedSegments(const ProjectedTet& tet)
  {
    for (int i = 0; i < 4; ++i)
    {
      for (int j = i + 1; j < 4; ++j)
      {
        const glm::dvec2& a = tet.Corners[i];
        const glm::dvec2& b = tet.Corners[j];
        const double lo = std::min(a.y, b.y);
        const double hi = std::max(a.y, b.y);
        if (!(hi > lo))
        {
          continue; // horizontal: its ends are corners, which RowSpan takes on their own
        }
        this->Start[this->Count] = a;
        this->Lo[this->Count] = lo;
        this->Hi[this->Count] = hi;
        this->Slope[this->Count] = (b.x - a.x) / (b.y - a.y);
        ++this->Count;
      }
    }
  }
};

/// The x range of the projected tet (the convex hull of its four projected corners) over
/// the band of heights [y - SpanSlack, y + SpanSlack], widened by SpanSlack: every pixel
/// centre on row y the exact ray test can accept. Returns false when the band misses it.
/// The hull's extent at a height is that of the six corner-to-corner segments there (its
/// edges are among them, and all lie inside it); over a band it is reached at the band's
/// two edges or at a corner inside it.
[[gnu::always_inline]] inline bool RowSpan(const ProjectedTet& tet,
  const ProjectedSegments& segments, double y, double& x0, double& x1)
{
  x0 = std::numeric_limits<double>::infinity();
  x1 = -x0;
  const double bandLo = y - SpanSlack;
  const double bandHi = y + SpanSlack;
  for (int i = 0; i < 4; ++i)
  {
    const glm::dvec2& a = tet.Corners[i];
    if (a.y >= bandLo && a.y <= bandHi)
    {
      x0 = std::min(x0, a.x);
      x1 = std::max(x1, a.x);
    }
  }
  for (int k = 0; k < segments.Count; ++k)
  {
    for (const double height : { bandLo, bandHi })
    {
      if (height >= segments.Lo[k] && height <= segments.Hi[k])
      {
        const double x = segments.Start[k].x + (height - segments.Start[k].y) * segments.Slope[k];
        x0 = std::min(x0, x);
        x1 = std::max(x1, x);
      }
    }
  }
  x0 -= SpanSlack;
  x1 += SpanSlack;
  return x0 <= x1;
}

/// The part [start, end] of pixel (px, py)'s ray that is integrated: from the brick's
/// entry (or 0) to the nearer of its exit and the ray end. The brick interval comes from
/// the world ray of the pixel (CameraFrame::RayThrough has the renderer's parameter t:
/// distance from the eye, or depth from the camera plane).
void RayInterval(const Scene& scene, int px, int py, double& start, double& end)
{
  start = 0.0;
  end = scene.RayEndAt(px, py);
  if (!scene.Brick.Enabled)
  {
    return;
  }
  double t0, t1;
  BrickInterval(scene.Brick, scene.Frame.RayThrough(px + 0.5, py + 0.5), t0, t1);
  start = std::max(start, t0);
  end = std::min(end, t1);
}

/// Ray modes: per pixel centre, the chords of every tet in the tile's list. Per tet, the
/// ray terms shared by all pixels (perspective: every ray starts at the eye; parallel:
/// every ray has the same direction) are computed once, and per row only the pixels of the
/// tet's projected outline are tested; each test computes exactly what ClipRay computes.
template <typename TileTets>
[[gnu::noinline]] std::uint64_t RenderRayTile(
  const Scene& scene, const Tile& tile, TileTets tets, RayScratch& scratch, ReferenceImage& image)
{
  std::uint64_t chords = 0;
  const int tileWidth = tile.X1 - tile.X0 + 1;
  const int pixelCount = tileWidth * (tile.Y1 - tile.Y0 + 1);
  const bool composite = scene.Mode == RenderMode::EmissionAbsorption;
  const bool parallel = scene.Frame.Parallel;
  scratch.Events.resize(std::max<std::size_t>(scratch.Events.size(), pixelCount));
  scratch.Column.assign(pixelCount, 0.0);
  scratch.Rays.resize(pixelCount);
  scratch.Start.resize(pixelCount);
  scratch.End.resize(pixelCount);
  for (int py = tile.Y0; py <= tile.Y1; ++py)
  {
    for (int px = tile.X0; px <= tile.X1; ++px)
    {
      const int local = (py - tile.Y0) * tileWidth + (px - tile.X0);
      scratch.Events[local].clear();
      glm::dvec3 origin, direction;
      scene.ViewRay(px + 0.5, py + 0.5, origin, direction);
      scratch.Rays[local] = parallel ? origin : direction;
      RayInterval(scene, px, py, scratch.Start[local], scratch.End[local]);
    }
  }
  if (composite)
  {
    scratch.Memo.Reset(*scene.Transfer);
  }
  glm::dvec3 sharedOrigin, sharedDirection; // the eye, or the parallel rays' direction
  scene.ViewRay(tile.X0 + 0.5, tile.Y0 + 0.5, sharedOrigin, sharedDirection);

  for (std::size_t tet = 0; tets.Next(tet);)
  {
    glm::dvec3 corners[4];
    const float storedDensity = TileTets::Tet(scene, tet, corners);
    ProjectedTet projected;
    const PixelRange range = Footprint(scene, corners, storedDensity, nullptr, &projected);
    if (TileTets::Grouped && !MeetsTile(range, tile))
    {
      continue; // a tet of a group that meets the tile, itself missing it
    }
    PreparedTet prepared;
    PrepareTetPlanes(corners, prepared); // binned tets are not flat (Footprint)
    const double density = storedDensity;
    double room[4] = {}, slope[4] = {};
    if (parallel)
    {
      RaySlopes(prepared, sharedDirection, slope);
    }
    else
    {
      RayRooms(prepared, sharedOrigin, room);
    }
    const ProjectedSegments segments =
      projected.Bounded ? ProjectedSegments(projected) : ProjectedSegments();
    for (int py = std::max(range.Y0, tile.Y0); py <= std::min(range.Y1, tile.Y1); ++py)
    {
      int first = std::max(range.X0, tile.X0);
      int last = std::min(range.X1, tile.X1);
      if (projected.Bounded)
      {
        double x0, x1;
        if (!RowSpan(projected, segments, py + 0.5, x0, x1))
        {
          continue;
        }
        first = std::max(first, ClampToInt(std::ceil(x0 - 0.5)));
        last = std::min(last, ClampToInt(std::floor(x1 - 0.5)));
      }
      for (int px = first; px <= last; ++px)
      {
        const int local = (py - tile.Y0) * tileWidth + (px - tile.X0);
        if (parallel)
        {
          RayRooms(prepared, scratch.Rays[local], room);
        }
        else
        {
          RaySlopes(prepared, scratch.Rays[local], slope);
        }
        double tIn = 0.0;
        double tOut = 0.0;
        if (!ClipChord(prepared, room, slope, tIn, tOut))
        {
          continue;
        }
        ++chords;
        tIn = std::max(tIn, scratch.Start[local]);
        tOut = std::min(tOut, scratch.End[local]);
        if (!(tIn < tOut))
        {
          continue; // behind the opaque geometry, or outside the brick
        }
        scratch.Column[local] += density * (tOut - tIn);
        if (composite)
        {
          scratch.Events[local].push_back({ tIn, density });
          scratch.Events[local].push_back({ tOut, -density });
        }
      }
    }
  }

  for (int py = std::max(tile.Y0, scene.RegionY0); py <= std::min(tile.Y1, scene.RegionY1); ++py)
  {
    for (int px = std::max(tile.X0, scene.RegionX0); px <= std::min(tile.X1, scene.RegionX1); ++px)
    {
      const int local = (py - tile.Y0) * tileWidth + (px - tile.X0);
      const std::size_t pixel = scene.OutputIndex(px, py);
      image.ColumnDensity[pixel] = scratch.Column[local];
      if (composite)
      {
        image.RGBA[pixel] = CompositeEvents(scratch.Events[local], scratch.Memo);
        if (scene.PixelEvents)
        {
          (*scene.PixelEvents)(px, py, scratch.Events[local]);
        }
      }
    }
  }
  return 2 * chords;
}

// Column masses. For a convex body the volume inside a vertical column S is, by the
// divergence theorem, the sum over its faces of sign(outward n_w) * ∫_{proj(face) ∩ S} w dA
// (the column's own walls are vertical and contribute nothing). Each face projects to a
// polygon on which w is linear, so the per-pixel work is 2D: slice the projected face by
// the pixel grid (Sutherland-Hodgman on polygons carrying w) and integrate w exactly on
// each piece. Consecutive pieces share one split, so they partition the face and the
// pixel values of a tet sum to its volume to rounding. (A pixel the tet only grazes can
// get a value of the order of rounding, of either sign; it is left unclamped so that mass
// is conserved.)

constexpr int MaxPolygonVertices = 8; ///< a triangle cut by 4 axis lines has at most 7

/// A projected convex polygon: (x, y) in shifted pixel units, z = depth relative to a
/// reference depth (for precision). Winding is kept through clipping.
struct Polygon
{
  int Count = 0;
  glm::dvec3 Vertices[MaxPolygonVertices];
};

/// Splits a polygon by the line coordinate[axis] = value into its two sides.
void SplitPolygon(const Polygon& input, int axis, double value, Polygon& below, Polygon& above)
{
  below.Count = 0;
  above.Count = 0;
  for (int k = 0; k < input.Count; ++k)
  {
    const glm::dvec3& current = input.Vertices[k];
    const glm::dvec3& next = input.Vertices[k + 1 < input.Count ? k + 1 : 0];
    const double dCurrent = current[axis] - value;
    const double dNext = next[axis] - value;
    if (dCurrent <= 0.0)
    {
      below.Vertices[below.Count++] = current;
    }
    if (dCurrent >= 0.0)
    {
      above.Vertices[above.Count++] = current;
    }
    if ((dCurrent < 0.0 && dNext > 0.0) || (dCurrent > 0.0 && dNext < 0.0))
    {
      // Interpolating x, y and w along the edge is exact for the linear w of a face.
      glm::dvec3 crossing = current + (next - current) * (dCurrent / (dCurrent - dNext));
      crossing[axis] = value;
      below.Vertices[below.Count++] = crossing;
      above.Vertices[above.Count++] = crossing;
    }
  }
  if (below.Count < 3)
  {
    below.Count = 0;
  }
  if (above.Count < 3)
  {
    above.Count = 0;
  }
}

/// ∫ w dA over the polygon, signed by its winding (counter-clockwise positive).
double SignedDepthIntegral(const Polygon& polygon)
{
  double sum6 = 0.0;
  const glm::dvec3& first = polygon.Vertices[0];
  for (int k = 1; k + 1 < polygon.Count; ++k)
  {
    const glm::dvec3& b = polygon.Vertices[k];
    const glm::dvec3& c = polygon.Vertices[k + 1];
    const double area2 = (b.x - first.x) * (c.y - first.y) - (b.y - first.y) * (c.x - first.x);
    sum6 += area2 * (first.z + b.z + c.z);
  }
  return sum6 / 6.0;
}

/// Cuts `input` at the integer lines of `axis` into unit cells and calls emit(cell, piece)
/// for the cells in [first, last] it overlaps; cell c spans [c - shift, c - shift + 1).
template <typename Emit>
void SlicePolygon(const Polygon& input, int axis, int shift, int first, int last, Emit&& emit)
{
  double lo = input.Vertices[0][axis];
  double hi = lo;
  for (int k = 1; k < input.Count; ++k)
  {
    lo = std::min(lo, input.Vertices[k][axis]);
    hi = std::max(hi, input.Vertices[k][axis]);
  }
  const int cellLo = ClampToInt(std::floor(lo)) + shift;
  const int cellHi = ClampToInt(std::floor(hi)) + shift;
  const int begin = std::max(cellLo, first);
  const int end = std::min(cellHi, last);
  if (begin > end)
  {
    return;
  }
  Polygon buffers[2];
  Polygon piece;
  const Polygon* remainder = &input;
  int spare = 0;
  if (cellLo < begin)
  {
    SplitPolygon(*remainder, axis, begin - shift, piece, buffers[spare]);
    remainder = &buffers[spare];
    spare = 1 - spare;
  }
  for (int cell = begin; cell <= end && remainder->Count > 0; ++cell)
  {
    if (cell == cellHi)
    {
      emit(cell, *remainder);
      break;
    }
    SplitPolygon(*remainder, axis, cell + 1 - shift, piece, buffers[spare]);
    remainder = &buffers[spare];
    spare = 1 - spare;
    if (piece.Count > 0)
    {
      emit(cell, piece);
    }
  }
}

/// The polygon's area, signed by its winding (counter-clockwise positive).
double SignedArea(const Polygon& polygon)
{
  double area2 = 0.0;
  const glm::dvec3& first = polygon.Vertices[0];
  for (int k = 1; k + 1 < polygon.Count; ++k)
  {
    const glm::dvec3& b = polygon.Vertices[k];
    const glm::dvec3& c = polygon.Vertices[k + 1];
    area2 += (b.x - first.x) * (c.y - first.y) - (b.y - first.y) * (c.x - first.x);
  }
  return area2 / 2.0;
}

/// ∫ min(w, end) dA over the polygon, signed by its winding: the face integral of a body
/// cut by the plane w = end (the volume below a face and above the plane is not counted).
double SignedClampedDepthIntegral(const Polygon& polygon, double end)
{
  double wMax = polygon.Vertices[0].z;
  for (int k = 1; k < polygon.Count; ++k)
  {
    wMax = std::max(wMax, polygon.Vertices[k].z);
  }
  if (!(wMax > end))
  {
    return SignedDepthIntegral(polygon);
  }
  Polygon below, above;
  SplitPolygon(polygon, 2, end, below, above);
  return (below.Count > 0 ? SignedDepthIntegral(below) : 0.0) +
    (above.Count > 0 ? end * SignedArea(above) : 0.0);
}

/// Where one tet's column pieces go: the tile being rendered, the tet's depth shift (for
/// RayEnd) and the output image.
struct ColumnTarget
{
  const Scene* View = nullptr;
  const Tile* Bounds = nullptr;
  double DepthShift = 0.0; ///< view depth of the tet's local w = 0
  double Density = 0.0;
  ReferenceImage* Image = nullptr;
};

/// Adds rho * sign * ∫ w dA of one outward-wound projected face to the tile's pixels. The
/// slicing starts at the tile's first column and row (not the region's), so the pieces
/// and their rounding are those of the whole image.
void DepositFace(const Polygon& face, const PixelRange& shift, const ColumnTarget& target)
{
  const Scene& scene = *target.View;
  const Tile& tile = *target.Bounds;
  SlicePolygon(face, 0, shift.X0, tile.X0, std::min(tile.X1, scene.RegionX1),
    [&](int column, const Polygon& strip)
    {
      if (column < scene.RegionX0)
      {
        return;
      }
      SlicePolygon(strip, 1, shift.Y0, tile.Y0, std::min(tile.Y1, scene.RegionY1),
        [&](int row, const Polygon& piece)
        {
          if (row < scene.RegionY0)
          {
            return;
          }
          double integral = 0.0;
          if (scene.RayEnd)
          {
            const double end = scene.RayEndAt(column, row);
            if (!(end > 0.0))
            {
              return;
            }
            integral = SignedClampedDepthIntegral(piece, end - target.DepthShift);
          }
          else
          {
            integral = SignedDepthIntegral(piece);
          }
          target.Image->ColumnDensity[scene.OutputIndex(column, row)] += target.Density * integral;
        });
    });
}

/// A tet's four faces wound so that their normals point out of the tet.
void DepositTet(const glm::dvec3 corners[4], const PixelRange& shift, const ColumnTarget& target)
{
  for (int face = 0; face < 4; ++face)
  {
    const glm::dvec3& a = corners[(face + 1) % 4];
    glm::dvec3 b = corners[(face + 2) % 4];
    glm::dvec3 c = corners[(face + 3) % 4];
    if (glm::dot(glm::cross(b - a, c - a), corners[face] - a) > 0.0)
    {
      std::swap(b, c);
    }
    Polygon polygon;
    polygon.Count = 3;
    polygon.Vertices[0] = a;
    polygon.Vertices[1] = b;
    polygon.Vertices[2] = c;
    DepositFace(polygon, shift, target);
  }
}

/// The same for a clipped tet (a convex polyhedron whose faces have arbitrary winding):
/// each face is wound outward (Newell normal against the vertex mean) and fanned into
/// triangles, which keeps every projected piece within MaxPolygonVertices.
void DepositPolyhedron(
  const ConvexPolyhedron& body, const PixelRange& shift, const ColumnTarget& target)
{
  glm::dvec3 mean(0.0);
  for (const glm::dvec3& vertex : body.Vertices)
  {
    mean += vertex;
  }
  mean /= static_cast<double>(std::max<std::size_t>(1, body.Vertices.size()));
  for (int face = 0; face < body.NumberOfFaces(); ++face)
  {
    const int begin = body.FaceOffsets[face];
    const int end = body.FaceOffsets[face + 1];
    glm::dvec3 normal(0.0);
    for (int k = begin; k < end; ++k)
    {
      const glm::dvec3& p = body.Vertices[body.FaceVertices[k]];
      const glm::dvec3& q = body.Vertices[body.FaceVertices[k + 1 < end ? k + 1 : begin]];
      normal += glm::cross(p, q);
    }
    const glm::dvec3& anchor = body.Vertices[body.FaceVertices[begin]];
    const bool reversed = glm::dot(normal, mean - anchor) > 0.0;
    for (int k = begin + 1; k + 1 < end; ++k)
    {
      Polygon triangle;
      triangle.Count = 3;
      triangle.Vertices[0] = anchor;
      triangle.Vertices[1] = body.Vertices[body.FaceVertices[reversed ? k + 1 : k]];
      triangle.Vertices[2] = body.Vertices[body.FaceVertices[reversed ? k : k + 1]];
      DepositFace(triangle, shift, target);
    }
  }
}

/// Per-thread scratch for column tiles.
struct ColumnScratch
{
  ConvexPolyhedron Tet;
  ConvexPolyhedron Front;
};

/// Parallel ColumnDensity: rho * volume(tet ∩ pixel column ∩ {w >= 0}) for every pixel of
/// the tile. View-space volumes are world volumes / pixel area, i.e. already pixel values.
/// Returns the number of tets clipped (those meeting the tile).
template <typename TileTets>
std::uint64_t RenderColumnTile(const Scene& scene, const Tile& tile, TileTets tets,
  ColumnScratch& scratch, ReferenceImage& image)
{
  std::uint64_t clipped = 0;
  for (std::size_t tet = 0; tets.Next(tet);)
  {
    PixelRange cells;
    glm::dvec3 corners[4];
    const float storedDensity = TileTets::Tet(scene, tet, corners);
    const PixelRange range = Footprint(scene, corners, storedDensity, &cells);
    if (TileTets::Grouped && !MeetsTile(range, tile))
    {
      continue; // a tet of a group that meets the tile, itself missing it
    }
    ++clipped;
    const double density = storedDensity;
    // Shift by whole pixels so the cut lines sit at small integers (exact subtraction),
    // and measure depth from corner 0 so that top and bottom faces do not cancel digits.
    const double w0 = corners[0].z;
    const glm::dvec3 shift(cells.X0, cells.Y0, w0);
    double wMin = std::numeric_limits<double>::infinity();
    double wMax = -std::numeric_limits<double>::infinity();
    for (glm::dvec3& corner : corners)
    {
      wMin = std::min(wMin, corner.z);
      wMax = std::max(wMax, corner.z);
      corner -= shift;
    }
    ColumnTarget target;
    target.View = &scene;
    target.Bounds = &tile;
    target.DepthShift = w0;
    target.Density = density;
    target.Image = &image;

    if (cells.X0 == cells.X1 && cells.Y0 == cells.Y1 && wMin >= 0.0 &&
      wMax <= scene.RayEndAt(cells.X0, cells.Y0))
    {
      // Inside one column (and so inside this tile and the region, by binning) and in
      // front of its ray end: the whole mass.
      image.ColumnDensity[scene.OutputIndex(cells.X0, cells.Y0)] +=
        density * std::abs(Determinant(corners)) / 6.0;
    }
    else if (wMin >= 0.0)
    {
      DepositTet(corners, cells, target);
    }
    else
    {
      // Straddles the camera plane: keep the part with w >= 0 (w' = w - w0 >= -w0).
      scratch.Tet.AssignTetrahedron(corners[0], corners[1], corners[2], corners[3]);
      Plane front;
      front.Normal = { 0.0, 0.0, -1.0 };
      front.Offset = w0;
      ClipConvexPolyhedron(scratch.Tet, front, scratch.Front);
      DepositPolyhedron(scratch.Front, cells, target);
    }
  }
  return clipped;
}

/// The region's pixels and tiles (tiles of the whole image's grid), RayEnd's size and values.
void SetRegion(Scene& scene, const ReferenceRenderSettings& settings)
{
  const bool whole = settings.RegionWidth == 0 || settings.RegionHeight == 0;
  if (!whole)
  {
    const std::int64_t x = settings.RegionX, y = settings.RegionY;
    const std::int64_t w = settings.RegionWidth, h = settings.RegionHeight;
    if (x < 0 || y < 0 || w < 0 || h < 0 || x + w > settings.Width || y + h > settings.Height)
    {
      throw Error("RenderReference: the region " + std::to_string(w) + " x " + std::to_string(h) +
        " at (" + std::to_string(x) + ", " + std::to_string(y) + ") is not inside the " +
        std::to_string(settings.Width) + " x " + std::to_string(settings.Height) + " image");
    }
  }
  else if (settings.RegionWidth < 0 || settings.RegionHeight < 0)
  {
    throw Error("RenderReference: the region size must not be negative, got " +
      std::to_string(settings.RegionWidth) + " x " + std::to_string(settings.RegionHeight));
  }
  scene.RegionX0 = whole ? 0 : settings.RegionX;
  scene.RegionY0 = whole ? 0 : settings.RegionY;
  scene.RegionX1 = (whole ? settings.Width : settings.RegionX + settings.RegionWidth) - 1;
  scene.RegionY1 = (whole ? settings.Height : settings.RegionY + settings.RegionHeight) - 1;
  const int size = scene.TileSize;
  scene.FirstTileX = scene.RegionX0 / size;
  scene.FirstTileY = scene.RegionY0 / size;
  scene.TilesX = scene.RegionX1 / size - scene.FirstTileX + 1;
  scene.TilesY = scene.RegionY1 / size - scene.FirstTileY + 1;

  if (!settings.RayEnd.empty())
  {
    const std::size_t expected =
      static_cast<std::size_t>(scene.RegionWidth()) * (scene.RegionY1 - scene.RegionY0 + 1);
    if (settings.RayEnd.size() != expected)
    {
      throw Error("RenderReference: RayEnd has " + std::to_string(settings.RayEnd.size()) +
        " values, expected one per pixel of the " + std::to_string(scene.RegionWidth()) + " x " +
        std::to_string(scene.RegionY1 - scene.RegionY0 + 1) + (whole ? " image" : " region"));
    }
    for (std::size_t i = 0; i < expected; ++i)
    {
      if (std::isnan(settings.RayEnd[i]))
      {
        throw Error("RenderReference: RayEnd[" + std::to_string(i) + "] is NaN");
      }
    }
    scene.RayEnd = settings.RayEnd.data();
  }
}

Scene PrepareScene(const TetMeshView& mesh, const Camera& camera,
  const TransferFunction& transferFunction, const ReferenceRenderSettings& settings)
{
  Scene scene;
  scene.Mesh = &mesh;
  scene.Boxes = mesh.Boxes;
  scene.BoxLod = mesh.BoxLod;
  scene.Transfer = &transferFunction;
  scene.Mode = settings.Mode;
  scene.Frame = CameraFrame::Make(camera, settings.Width, settings.Height);
  if (settings.Mode == RenderMode::EmissionAbsorption)
  {
    ValidateTransferFunction(transferFunction);
  }
  else if (settings.Mode != RenderMode::ColumnDensity)
  {
    throw Error("RenderReference: unknown render mode");
  }
  ValidateMesh(mesh);
  if (mesh.Boxes)
  {
    scene.BoxTets.emplace(*mesh.Boxes);
  }
  scene.ClipColumns = settings.Mode == RenderMode::ColumnDensity && scene.Frame.Parallel;
  scene.TileSize = scene.ClipColumns ? ColumnTileSize : RayTileSize;
  SetRegion(scene, settings);
  ValidateBrick(settings.Brick, "RenderReference");
  if (settings.Brick.Enabled && scene.ClipColumns)
  {
    throw Error("RenderReference: a brick clips rays; a parallel column-density (mass) map "
                "is summed across ranks instead and takes no brick");
  }
  scene.Brick = settings.Brick;
  scene.PixelSize = 2.0 * scene.Frame.HalfHeight / settings.Height;
  return scene;
}

} // namespace

// -----------------------------------------------------------------------------------------
// Public building blocks.

bool IntersectRayTetrahedron(const Ray& ray, const glm::dvec3 corners[4], double& tIn, double& tOut)
{
  PreparedTet prepared;
  return PrepareTet(corners, prepared) && ClipRay(prepared, ray.Origin, ray.Direction, tIn, tOut);
}

Image ReferenceImage::ToImage() const
{
  Image image;
  image.Width = this->Width;
  image.Height = this->Height;
  image.RGBA.resize(this->RGBA.size());
  image.ColumnDensity.resize(this->ColumnDensity.size());
  for (std::size_t i = 0; i < this->RGBA.size(); ++i)
  {
    image.RGBA[i] = glm::vec4(this->RGBA[i]);
  }
  for (std::size_t i = 0; i < this->ColumnDensity.size(); ++i)
  {
    image.ColumnDensity[i] = static_cast<float>(this->ColumnDensity[i]);
  }
  return image;
}

namespace
{

/// An off-axis camera (WindowCenter): the same pixels as a region of the on-axis image
/// UnfoldWindowCenter gives (the projection to pixels assumes an on-axis frame), with the
/// caller's region, ray ends and pixel coordinates kept in the off-axis image.
ReferenceImage RenderOffAxis(const TetMeshView& mesh, const Camera& camera,
  const TransferFunction& transferFunction, const ReferenceRenderSettings& settings)
{
  CameraFrame::Make(camera, settings.Width, settings.Height); // validates the sizes
  const UnfoldedCamera unfolded = UnfoldWindowCenter(camera, settings.Width, settings.Height);
  if (!unfolded.Exact)
  {
    throw Error("RenderReference: camera WindowCenter (" + DescribeNumber(camera.WindowCenter.x) +
      ", " + DescribeNumber(camera.WindowCenter.y) + ") does not put the image centre on a " +
      "pixel edge or centre of the " + std::to_string(settings.Width) + " x " +
      std::to_string(settings.Height) + " image");
  }
  const bool whole = settings.RegionWidth == 0 || settings.RegionHeight == 0;
  if (!whole &&
    (settings.RegionX < 0 || settings.RegionY < 0 ||
      std::int64_t(settings.RegionX) + settings.RegionWidth > settings.Width ||
      std::int64_t(settings.RegionY) + settings.RegionHeight > settings.Height))
  {
    throw Error("RenderReference: the region is not inside the " + std::to_string(settings.Width) +
      " x " + std::to_string(settings.Height) + " image");
  }
  ReferenceRenderSettings onAxis = settings;
  onAxis.Width = unfolded.Width;
  onAxis.Height = unfolded.Height;
  onAxis.RegionX = unfolded.RegionX + (whole ? 0 : settings.RegionX);
  onAxis.RegionY = unfolded.RegionY + (whole ? 0 : settings.RegionY);
  onAxis.RegionWidth = whole ? settings.Width : settings.RegionWidth;
  onAxis.RegionHeight = whole ? settings.Height : settings.RegionHeight;
  if (settings.PixelEvents)
  {
    onAxis.PixelEvents = [&settings, &unfolded](
                           int px, int py, const std::vector<DensityEvent>& events)
    { settings.PixelEvents(px - unfolded.RegionX, py - unfolded.RegionY, events); };
  }
  return RenderReferenceExact(mesh, unfolded.View, transferFunction, onAxis);
}

} // namespace

ReferenceImage RenderReferenceExact(const TetMeshView& mesh, const Camera& camera,
  const TransferFunction& transferFunction, const ReferenceRenderSettings& settings)
{
  if (camera.WindowCenter != glm::dvec2(0.0))
  {
    return RenderOffAxis(mesh, camera, transferFunction, settings);
  }
  Scene scene = PrepareScene(mesh, camera, transferFunction, settings);
  scene.PixelEvents = settings.PixelEvents ? &settings.PixelEvents : nullptr;
  WorkRunner runner(settings);
  if (settings.Progress)
  {
    settings.Progress(0.0);
  }
  ProjectPoints(scene, runner);
  const TileLists lists = BinTets(scene, runner);

  ReferenceImage image;
  image.Width = scene.RegionWidth();
  image.Height = scene.RegionY1 - scene.RegionY0 + 1;
  const std::size_t pixelCount = static_cast<std::size_t>(image.Width) * image.Height;
  image.RGBA.assign(pixelCount, glm::dvec4(0.0));
  image.ColumnDensity.assign(pixelCount, 0.0);

  const std::size_t tileCount = lists.Offsets.size() - 1;
  std::function<void(std::size_t)> report;
  if (settings.Progress)
  {
    // Binning is cheap next to rendering; count it as the first 5 %.
    report = [&](std::size_t done)
    { settings.Progress(0.05 + 0.95 * static_cast<double>(done) / tileCount); };
    settings.Progress(0.05);
  }
  std::atomic<std::uint64_t> events{ 0 };
  runner.Run(
    tileCount,
    [&](std::size_t tile)
    {
      thread_local RayScratch rayScratch;
      thread_local ColumnScratch columnScratch;
      const Tile bounds = TileBounds(scene, tile);
      if (scene.Boxes)
      {
        const BoxTileTets tets(lists, tile, scene.Mesh->NumberOfTets);
        events += scene.ClipColumns ? RenderColumnTile(scene, bounds, tets, columnScratch, image)
                                    : RenderRayTile(scene, bounds, tets, rayScratch, image);
      }
      else
      {
        const ExplicitTileTets tets(lists, tile);
        events += scene.ClipColumns ? RenderColumnTile(scene, bounds, tets, columnScratch, image)
                                    : RenderRayTile(scene, bounds, tets, rayScratch, image);
      }
    },
    report);
  image.Events = events;
  if (settings.Progress)
  {
    settings.Progress(1.0);
  }
  return image;
}

Image RenderReference(const TetMeshView& mesh, const Camera& camera,
  const TransferFunction& transferFunction, const ReferenceRenderSettings& settings)
{
  return RenderReferenceExact(mesh, camera, transferFunction, settings).ToImage();
}

} // namespace darksheet
