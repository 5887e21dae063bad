// DarkSheet core: the exact CPU reference renderer, the oracle GPU images are judged against.
//
// Input: a tetrahedral mesh whose tets carry a constant density rho = m / |V| each and
// overlap arbitrarily (multi-stream regions); the density at a point is the SUM over all
// tets covering it. Nothing is sampled: every quantity below is computed exactly up to
// floating-point rounding (double precision throughout).
//
// Camera: vtkCamera's meaning, one ray through each pixel centre (Camera.h). An off-axis
// camera (WindowCenter) is rendered as its region of the on-axis image UnfoldWindowCenter
// gives; a WindowCenter that does not put the image centre on a half pixel throws.
//
// Per ray: every tet is clipped against the ray (the four face planes, whatever the winding
// of its corners; zero-volume tets and tets with rho <= 0 are ignored), giving events
// (t_in, +rho) and (t_out, -rho). Sorted, their running sum is the exact piecewise-constant
// multi-stream density on each interval; intervals with density <= 0 are empty space.
//
// EmissionAbsorption: the pixel's events composited front to back as Compositing.h states
// (transfer-function lookup of rho or log10 rho per non-empty interval, VTK's opacity per
// unit distance, early termination once A > 1 - 1e-6); RGBA is premultiplied. ColumnDensity
// is also filled: the integral of rho along the ray.
//
// ColumnDensity:
//  - Parallel camera: each pixel holds (the exact mass of all tets inside the pixel's square
//    column, in front of the camera plane) / (pixel area), the mass being rho * volume(tet ∩
//    column). The volume comes from the divergence theorem: the sum over the tet's faces of
//    sign(n_depth) * ∫ depth dA over the face's projection cut by the pixel square, a 2D
//    polygon clip; tets straddling the camera plane are first cut by it in 3D
//    (ConvexClip.h). A tet's pieces partition it, so the image sum times the pixel area
//    equals the mass in view to rounding. Pixels a tet only grazes may receive a value of
//    the order of rounding (relative to that tet's mass) of either sign; they are not
//    clamped, which would break that conservation.
//  - Perspective camera: the integral of rho along the ray through the pixel centre. A
//    perspective pixel's footprint is a pyramid whose cross-section grows with distance, so
//    the mass inside it divided by anything is not a column density; the centre-ray
//    integral is what a GPU ray marcher approximates.
//
// Threads: the image is cut into fixed tiles; tets are binned by their projected bounding
// boxes; each tile is rendered by one thread from its own tet list, in tet order. Results
// are therefore bit-identical for any number of threads.
//
// Box mode (TetMeshView::Boxes, a LagrangianBoxSet): the tets are implicit; each one's
// corners and density are made when needed, the explicit mesh's bit for bit, so the image
// is that of an explicit mesh holding the set's tets in the set's order (tet order decides
// only the order of per-pixel sums: colours come out the same as for the serial mesh, column
// densities to rounding). Nothing is held per point, and tets are binned per Lagrangian cell,
// so a frame holds a few bytes per particle besides the image.
#pragma once

#include "Core/Mesh/TetMeshView.h"
#include "Core/Render/Camera.h"
#include "Core/Render/Compositing.h"
#include "Core/Render/RayBrick.h"
#include "Core/Render/RenderTypes.h"
#include "Core/Render/TransferFunction.h"

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include <cstdint>
#include <functional>
#include <vector>

namespace darksheet
{

struct ReferenceRenderSettings
{
  int Width = 256;
  int Height = 256;
  RenderMode Mode = RenderMode::EmissionAbsorption;
  int NumberOfThreads = 0; ///< 0: std::thread::hardware_concurrency()
  /// Called with the fraction done in [0, 1], non-decreasing, always from the thread that
  /// called RenderReference (never from a worker), ending with 1.
  std::function<void(double)> Progress;
  /// EmissionAbsorption only: called once per pixel with its events, sorted as
  /// CompositeEvents sorts them, from the worker threads (each pixel once, so a callback
  /// writing only that pixel's slot needs no lock). For models of the GPU's approximation
  /// (OverflowGridModel.h), measured against the exact image of the same pass.
  /// px, py are pixel coordinates in the whole Width x Height image (also with a region).
  std::function<void(int px, int py, const std::vector<DensityEvent>& events)> PixelEvents;

  /// Only the pixels [RegionX, RegionX + RegionWidth) x [RegionY, RegionY + RegionHeight)
  /// of the Width x Height image are rendered, each with its ray in the whole image, so a
  /// region is bit-identical to the same pixels of the whole image. The ReferenceImage is
  /// then RegionWidth x RegionHeight (rows bottom to top). RegionWidth or RegionHeight 0
  /// (default): the whole image. A region outside the image throws darksheet::Error.
  int RegionX = 0;
  int RegionY = 0;
  int RegionWidth = 0;
  int RegionHeight = 0;

  /// Optional opaque geometry: per pixel of the region (or of the image when no region),
  /// rows bottom to top, the ray parameter t (Camera.h's units: world distance from the eye
  /// for perspective, depth from the camera plane for parallel) where the ray stops; the
  /// ray's events beyond it are dropped (an interval crossing it is cut there). Parallel
  /// ColumnDensity: the mass of the pixel's column in front of the plane at that depth.
  /// +infinity: unbounded; <= 0: nothing. Empty (default): unbounded rays. A size that does
  /// not match, or a NaN, throws darksheet::Error.
  std::vector<float> RayEnd;

  /// Optional brick of a distributed render (RayBrick.h): ray modes integrate only the part
  /// of each ray inside it (chords are cut at its faces, together with RayEnd). Not for
  /// parallel ColumnDensity (mass maps are summed across ranks, not composited): that
  /// throws darksheet::Error, as does an invalid brick.
  RayBrick Brick;

  /// Optional executor for the work items (tiles) of a frame: must call work(i) exactly once
  /// for every i in [0, count), on any threads, and return when all are done (the VTK
  /// mapper passes vtkSMPTools::For). Empty (default): the renderer's own std::threads
  /// (NumberOfThreads). Results are bit-identical whichever executor runs them. Progress is
  /// then reported only while the calling thread runs work items (and at the start/end).
  std::function<void(int count, const std::function<void(int)>& work)> ParallelFor;

  /// Optional cancellation, polled between work items: when it returns true the renderer
  /// stops early and throws darksheet::Cancelled (Core/Common/Error.h). It is called from
  /// the worker threads too, so it must be safe to call concurrently (e.g. read an atomic).
  std::function<bool()> Cancel;
};

/// The renderer's double-precision result (Image holds floats). Same layout as Image.
struct ReferenceImage
{
  int Width = 0;
  int Height = 0;
  std::vector<glm::dvec4> RGBA;      ///< premultiplied; zero in ColumnDensity mode
  std::vector<double> ColumnDensity; ///< mass / length^2
  /// The work done, for benchmarks: ray modes count the ray/tet chord ends found (two
  /// events per chord, before RayEnd cuts them), parallel ColumnDensity the tet-tile pairs
  /// clipped.
  std::uint64_t Events = 0;
  Image ToImage() const;
};

/// Renders `mesh` exactly (see the file comment). Throws darksheet::Error for bad settings
/// (sizes, region, RayEnd), a degenerate camera, an invalid transfer function (only checked
/// in EmissionAbsorption mode) or a mesh index out of range, and darksheet::Cancelled when
/// settings.Cancel asked to stop.
ReferenceImage RenderReferenceExact(const TetMeshView& mesh, const Camera& camera,
  const TransferFunction& transferFunction, const ReferenceRenderSettings& settings);

/// RenderReferenceExact rounded to an Image.
Image RenderReference(const TetMeshView& mesh, const Camera& camera,
  const TransferFunction& transferFunction, const ReferenceRenderSettings& settings);

// ---- Building blocks, public so that unit tests can check them one by one. ----

/// Clips the ray to the tetrahedron (corners in any order) and to t >= 0. Returns false
/// when it misses, only grazes it (tOut <= tIn) or the tet has (near) zero volume.
bool IntersectRayTetrahedron(
  const Ray& ray, const glm::dvec3 corners[4], double& tIn, double& tOut);

} // namespace darksheet
