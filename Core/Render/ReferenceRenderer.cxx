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

/// Returns false for a flat tet. Orientation comes from the opposite corner, so the corner
/// order (winding) of the input does not matter.
bool PrepareTet(const glm::dvec3 corners[4], PreparedTet& tet)
{
  if (IsFlat(corners, Determinant(corners)))
  {
    return false;
  }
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

/// Cyrus-Beck: the ray is inside where Normal·(o + t d) <= Offset for all four faces.
bool ClipRay(const PreparedTet& tet, const glm::dvec3& origin, const glm::dvec3& direction,
  double& tIn, double& tOut)
{
  const glm::dvec3 localOrigin = origin - tet.Origin;
  double enter = 0.0;
  double leave = std::numeric_limits<double>::infinity();
  for (int face = 0; face < 4; ++face)
  {
    const double slope = glm::dot(tet.Normals[face], direction);
    const double room = tet.Offsets[face] - glm::dot(tet.Normals[face], localOrigin);
    if (slope == 0.0)
    {
      // Parallel to the face: outside it, or exactly in its plane. The latter happens for
      // real with axis-aligned cameras on lattice meshes, where both tets sharing the face
      // would otherwise claim (or both drop) the whole chord; see OwnsTiedFace.
      if (room < 0.0 || (room == 0.0 && !OwnsTiedFace(tet.Normals[face])))
      {
        return false;
      }
      continue;
    }
    const double t = room / slope;
    if (slope > 0.0)
    {
      leave = std::min(leave, t);
    }
    else
    {
      enter = std::max(enter, t);
    }
    if (!(enter < leave))
    {
      return false;
    }
  }
  tIn = enter;
  tOut = leave;
  return true;
}

// ---------------------------------------------------------------------------------------
// The prepared scene: camera frame, view-space points, validated inputs.

struct Scene
{
  const TetMeshView* Mesh = nullptr;
  const TransferFunction* Transfer = nullptr;
  CameraFrame Frame;
  RenderMode Mode = RenderMode::EmissionAbsorption;
  bool ClipColumns = false; ///< parallel ColumnDensity: exact mass per pixel column
  int TileSize = RayTileSize;
  int TilesX = 0;
  int TilesY = 0;
  std::vector<glm::dvec3> ViewPoints;
  double PixelSize = 1.0; ///< world units per pixel (parallel)
  /// ReferenceRenderSettings::PixelEvents, or null.
  const std::function<void(int, int, const std::vector<DensityEvent>&)>* PixelEvents = nullptr;

  void Corners(std::size_t tet, glm::dvec3 corners[4]) const
  {
    for (int k = 0; k < 4; ++k)
    {
      corners[k] = this->ViewPoints[static_cast<std::size_t>(this->Mesh->Vertex(tet, k))];
    }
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

/// The pixels whose sample a tet can affect: pixel centres inside its projected bounds in
/// ray modes, pixel columns it overlaps when clipping columns. Empty for tets that are
/// invisible (behind the camera, off screen, rho <= 0 or flat). Unclamped indices are
/// returned through `unclamped` (used by the column clipper's fast path).
PixelRange Footprint(const Scene& scene, std::size_t tet, PixelRange* unclamped = nullptr)
{
  PixelRange none;
  const float density = scene.Mesh->Density[tet];
  if (!(density > 0.0f) || !std::isfinite(density))
  {
    return none;
  }
  glm::dvec3 corners[4];
  scene.Corners(tet, corners);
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
    for (int k = 1; k < 4; ++k)
    {
      const glm::dvec2 p = scene.ToPixel(corners[k]);
      lo = glm::min(lo, p);
      hi = glm::max(hi, p);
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
  range.X0 = std::max(range.X0, 0);
  range.Y0 = std::max(range.Y0, 0);
  range.X1 = std::min(range.X1, width - 1);
  range.Y1 = std::min(range.Y1, height - 1);
  return range;
}

void ValidateMesh(const TetMeshView& mesh)
{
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

/// Runs body(chunk) for chunk in [0, chunkCount) on up to threadCount threads and
/// rethrows the first exception. `onChunkDone(done)` runs on the calling thread, which
/// only waits and reports (so progress callbacks never come from a worker).
template <typename Body>
void RunChunks(std::size_t chunkCount, int threadCount, Body&& body,
  const std::function<void(std::size_t)>& onChunkDone = nullptr)
{
  std::atomic<std::size_t> next{ 0 };
  std::atomic<std::size_t> done{ 0 };
  std::mutex mutex;
  std::condition_variable wake;
  std::exception_ptr failure;

  auto worker = [&]()
  {
    for (std::size_t chunk = next++; chunk < chunkCount; chunk = next++)
    {
      try
      {
        body(chunk);
      }
      catch (...)
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (!failure)
        {
          failure = std::current_exception();
        }
        next = chunkCount; // abandon the rest
      }
      {
        std::lock_guard<std::mutex> lock(mutex);
        ++done;
      }
      wake.notify_one();
    }
  };

  const std::size_t workers =
    std::max<std::size_t>(1, std::min<std::size_t>(threadCount, chunkCount));
  std::vector<std::thread> threads;
  threads.reserve(workers);
  for (std::size_t i = 0; i < workers; ++i)
  {
    threads.emplace_back(worker);
  }
  if (onChunkDone)
  {
    std::size_t reported = 0;
    std::unique_lock<std::mutex> lock(mutex);
    while (reported < chunkCount && !failure)
    {
      wake.wait_for(lock, std::chrono::milliseconds(100));
      if (done != reported)
      {
        reported = done;
        lock.unlock();
        try
        {
          onChunkDone(reported); // a throwing callback must not leave threads unjoined
        }
        catch (...)
        {
          lock.lock();
          failure = std::current_exception();
          next = chunkCount;
          break;
        }
        lock.lock();
      }
    }
  }
  for (std::thread& thread : threads)
  {
    thread.join();
  }
  if (failure)
  {
    std::rethrow_exception(failure);
  }
}

void ProjectPoints(Scene& scene, int threadCount)
{
  const TetMeshView& mesh = *scene.Mesh;
  const CameraFrame& frame = scene.Frame;
  scene.ViewPoints.resize(mesh.NumberOfTets > 0 ? mesh.NumberOfPoints : 0);
  const std::size_t count = scene.ViewPoints.size();
  const std::size_t chunkSize = 1 << 16;
  const std::size_t chunks = (count + chunkSize - 1) / chunkSize;
  RunChunks(chunks, threadCount,
    [&](std::size_t chunk)
    {
      const std::size_t end = std::min(count, (chunk + 1) * chunkSize);
      for (std::size_t i = chunk * chunkSize; i < end; ++i)
      {
        const glm::dvec3 p(mesh.Points[3 * i], mesh.Points[3 * i + 1], mesh.Points[3 * i + 2]);
        const glm::dvec3 d = p - frame.Eye;
        glm::dvec3 view(
          glm::dot(d, frame.Right), glm::dot(d, frame.Up), glm::dot(d, frame.Forward));
        if (frame.Parallel)
        {
          view.x = (view.x + frame.HalfWidth) / scene.PixelSize;
          view.y = (view.y + frame.HalfHeight) / scene.PixelSize;
        }
        scene.ViewPoints[i] = view;
      }
    });
}

// ---------------------------------------------------------------------------------------
// Binning: a counting sort of visible tets into tiles, in tet order within each tile.

struct TileLists
{
  std::vector<std::size_t> Offsets; ///< tile -> start in Tets (size tiles + 1)
  std::vector<std::uint32_t> Tets;
};

template <typename Visit>
void ForEachTileOfTet(const Scene& scene, std::size_t tet, Visit&& visit)
{
  const PixelRange range = Footprint(scene, tet);
  if (range.IsEmpty())
  {
    return;
  }
  const int size = scene.TileSize;
  for (int ty = range.Y0 / size; ty <= range.Y1 / size; ++ty)
  {
    for (int tx = range.X0 / size; tx <= range.X1 / size; ++tx)
    {
      visit(static_cast<std::size_t>(ty) * scene.TilesX + tx);
    }
  }
}

TileLists BinTets(const Scene& scene, int threadCount)
{
  const std::size_t tetCount = scene.Mesh->NumberOfTets;
  const std::size_t tileCount = static_cast<std::size_t>(scene.TilesX) * scene.TilesY;
  // A fixed chunk size keeps the work split independent of the thread count (the lists
  // come out in tet order either way).
  const std::size_t chunkSize = 1 << 18;
  const std::size_t chunks = std::max<std::size_t>(1, (tetCount + chunkSize - 1) / chunkSize);
  std::vector<std::size_t> counts(chunks * tileCount, 0);
  RunChunks(chunks, threadCount,
    [&](std::size_t chunk)
    {
      std::size_t* chunkCounts = &counts[chunk * tileCount];
      const std::size_t end = std::min(tetCount, (chunk + 1) * chunkSize);
      for (std::size_t tet = chunk * chunkSize; tet < end; ++tet)
      {
        ForEachTileOfTet(scene, tet, [&](std::size_t tile) { ++chunkCounts[tile]; });
      }
    });

  // Turn counts into per-(chunk, tile) write positions: tiles in order, chunks in order.
  TileLists lists;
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
  lists.Tets.resize(position);

  RunChunks(chunks, threadCount,
    [&](std::size_t chunk)
    {
      std::size_t* cursor = &counts[chunk * tileCount];
      const std::size_t end = std::min(tetCount, (chunk + 1) * chunkSize);
      for (std::size_t tet = chunk * chunkSize; tet < end; ++tet)
      {
        ForEachTileOfTet(scene, tet,
          [&](std::size_t tile) { lists.Tets[cursor[tile]++] = static_cast<std::uint32_t>(tet); });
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

Tile TileBounds(const Scene& scene, std::size_t tile)
{
  const int size = scene.TileSize;
  const int tx = static_cast<int>(tile % scene.TilesX);
  const int ty = static_cast<int>(tile / scene.TilesX);
  return { tx * size, ty * size, std::min(scene.Frame.Width, (tx + 1) * size) - 1,
    std::min(scene.Frame.Height, (ty + 1) * size) - 1 };
}

/// Per-thread scratch for ray tiles.
struct RayScratch
{
  std::vector<std::vector<DensityEvent>> Events; ///< per tile pixel
  std::vector<double> Column;                    ///< per tile pixel
};

/// Ray modes: per pixel centre, the chords of every tet in the tile's list.
void RenderRayTile(const Scene& scene, const Tile& tile, const std::uint32_t* tets,
  std::size_t tetCount, RayScratch& scratch, ReferenceImage& image)
{
  const int tileWidth = tile.X1 - tile.X0 + 1;
  const int pixelCount = tileWidth * (tile.Y1 - tile.Y0 + 1);
  const bool composite = scene.Mode == RenderMode::EmissionAbsorption;
  scratch.Events.resize(std::max<std::size_t>(scratch.Events.size(), pixelCount));
  scratch.Column.assign(pixelCount, 0.0);
  for (int i = 0; i < pixelCount; ++i)
  {
    scratch.Events[i].clear();
  }

  for (std::size_t n = 0; n < tetCount; ++n)
  {
    const std::size_t tet = tets[n];
    glm::dvec3 corners[4];
    scene.Corners(tet, corners);
    PreparedTet prepared;
    if (!PrepareTet(corners, prepared))
    {
      continue;
    }
    const double density = scene.Mesh->Density[tet];
    const PixelRange range = Footprint(scene, tet);
    for (int py = std::max(range.Y0, tile.Y0); py <= std::min(range.Y1, tile.Y1); ++py)
    {
      for (int px = std::max(range.X0, tile.X0); px <= std::min(range.X1, tile.X1); ++px)
      {
        glm::dvec3 origin, direction;
        scene.ViewRay(px + 0.5, py + 0.5, origin, direction);
        double tIn = 0.0;
        double tOut = 0.0;
        if (!ClipRay(prepared, origin, direction, tIn, tOut))
        {
          continue;
        }
        const int local = (py - tile.Y0) * tileWidth + (px - tile.X0);
        scratch.Column[local] += density * (tOut - tIn);
        if (composite)
        {
          scratch.Events[local].push_back({ tIn, density });
          scratch.Events[local].push_back({ tOut, -density });
        }
      }
    }
  }

  for (int py = tile.Y0; py <= tile.Y1; ++py)
  {
    for (int px = tile.X0; px <= tile.X1; ++px)
    {
      const int local = (py - tile.Y0) * tileWidth + (px - tile.X0);
      const std::size_t pixel = static_cast<std::size_t>(py) * scene.Frame.Width + px;
      image.ColumnDensity[pixel] = scratch.Column[local];
      if (composite)
      {
        image.RGBA[pixel] = CompositeEvents(scratch.Events[local], *scene.Transfer);
        if (scene.PixelEvents)
        {
          (*scene.PixelEvents)(px, py, scratch.Events[local]);
        }
      }
    }
  }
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

/// Adds rho * sign * ∫ w dA of one outward-wound projected face to the tile's pixels.
void DepositFace(const Polygon& face, const PixelRange& shift, const Tile& tile, double density,
  int width, ReferenceImage& image)
{
  SlicePolygon(face, 0, shift.X0, tile.X0, tile.X1,
    [&](int column, const Polygon& strip)
    {
      SlicePolygon(strip, 1, shift.Y0, tile.Y0, tile.Y1,
        [&](int row, const Polygon& piece)
        {
          image.ColumnDensity[static_cast<std::size_t>(row) * width + column] +=
            density * SignedDepthIntegral(piece);
        });
    });
}

/// A tet's four faces wound so that their normals point out of the tet.
void DepositTet(const glm::dvec3 corners[4], const PixelRange& shift, const Tile& tile,
  double density, int width, ReferenceImage& image)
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
    DepositFace(polygon, shift, tile, density, width, image);
  }
}

/// The same for a clipped tet (a convex polyhedron whose faces have arbitrary winding):
/// each face is wound outward (Newell normal against the vertex mean) and fanned into
/// triangles, which keeps every projected piece within MaxPolygonVertices.
void DepositPolyhedron(const ConvexPolyhedron& body, const PixelRange& shift, const Tile& tile,
  double density, int width, ReferenceImage& image)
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
      DepositFace(triangle, shift, tile, density, width, image);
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
void RenderColumnTile(const Scene& scene, const Tile& tile, const std::uint32_t* tets,
  std::size_t tetCount, ColumnScratch& scratch, ReferenceImage& image)
{
  const int width = scene.Frame.Width;
  for (std::size_t n = 0; n < tetCount; ++n)
  {
    const std::size_t tet = tets[n];
    PixelRange cells;
    Footprint(scene, tet, &cells);
    const double density = scene.Mesh->Density[tet];
    glm::dvec3 corners[4];
    scene.Corners(tet, corners);
    // Shift by whole pixels so the cut lines sit at small integers (exact subtraction),
    // and measure depth from corner 0 so that top and bottom faces do not cancel digits.
    const double w0 = corners[0].z;
    const glm::dvec3 shift(cells.X0, cells.Y0, w0);
    double wMin = std::numeric_limits<double>::infinity();
    for (glm::dvec3& corner : corners)
    {
      wMin = std::min(wMin, corner.z);
      corner -= shift;
    }

    if (cells.X0 == cells.X1 && cells.Y0 == cells.Y1 && wMin >= 0.0)
    {
      // Inside one column (and so inside this tile, by binning): the whole mass.
      image.ColumnDensity[static_cast<std::size_t>(cells.Y0) * width + cells.X0] +=
        density * std::abs(Determinant(corners)) / 6.0;
    }
    else if (wMin >= 0.0)
    {
      DepositTet(corners, cells, tile, density, width, image);
    }
    else
    {
      // Straddles the camera plane: keep the part with w >= 0 (w' = w - w0 >= -w0).
      scratch.Tet.AssignTetrahedron(corners[0], corners[1], corners[2], corners[3]);
      Plane front;
      front.Normal = { 0.0, 0.0, -1.0 };
      front.Offset = w0;
      ClipConvexPolyhedron(scratch.Tet, front, scratch.Front);
      DepositPolyhedron(scratch.Front, cells, tile, density, width, image);
    }
  }
}

Scene PrepareScene(const TetMeshView& mesh, const Camera& camera,
  const TransferFunction& transferFunction, const ReferenceRenderSettings& settings)
{
  Scene scene;
  scene.Mesh = &mesh;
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
  scene.ClipColumns = settings.Mode == RenderMode::ColumnDensity && scene.Frame.Parallel;
  scene.TileSize = scene.ClipColumns ? ColumnTileSize : RayTileSize;
  scene.TilesX = (settings.Width + scene.TileSize - 1) / scene.TileSize;
  scene.TilesY = (settings.Height + scene.TileSize - 1) / scene.TileSize;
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

ReferenceImage RenderReferenceExact(const TetMeshView& mesh, const Camera& camera,
  const TransferFunction& transferFunction, const ReferenceRenderSettings& settings)
{
  Scene scene = PrepareScene(mesh, camera, transferFunction, settings);
  scene.PixelEvents = settings.PixelEvents ? &settings.PixelEvents : nullptr;
  const int threadCount = ResolveThreadCount(settings.NumberOfThreads);
  if (settings.Progress)
  {
    settings.Progress(0.0);
  }
  ProjectPoints(scene, threadCount);
  const TileLists lists = BinTets(scene, threadCount);

  ReferenceImage image;
  image.Width = settings.Width;
  image.Height = settings.Height;
  const std::size_t pixelCount = static_cast<std::size_t>(settings.Width) * settings.Height;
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
  RunChunks(
    tileCount, threadCount,
    [&](std::size_t tile)
    {
      thread_local RayScratch rayScratch;
      thread_local ColumnScratch columnScratch;
      const Tile bounds = TileBounds(scene, tile);
      const std::uint32_t* tets = lists.Tets.data() + lists.Offsets[tile];
      const std::size_t count = lists.Offsets[tile + 1] - lists.Offsets[tile];
      if (scene.ClipColumns)
      {
        RenderColumnTile(scene, bounds, tets, count, columnScratch, image);
      }
      else
      {
        RenderRayTile(scene, bounds, tets, count, rayScratch, image);
      }
    },
    report);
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
