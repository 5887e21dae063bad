// DarkSheet core: the exact CPU reference renderer, the oracle GPU images are judged against.
//
// Input: a tetrahedral mesh whose tets carry a constant density rho = m / |V| each and
// overlap arbitrarily (multi-stream regions); the density at a point is the SUM over all
// tets covering it. Nothing is sampled: every quantity below is computed exactly up to
// floating-point rounding (double precision throughout).
//
// Camera (vtkCamera's meaning). The view direction is FocalPoint - Position, ViewUp is
// orthogonalised against it, right = direction x up. Pixel (px, py), py = 0 the bottom row,
// is sampled by the ray through its centre (px + 0.5, py + 0.5); pixels are square.
//  - Perspective: ViewAngleDegrees is the full vertical angle, aspect = Width / Height.
//    Rays start at Position, their direction is normalised and the ray parameter t is the
//    world distance from the eye; only t >= 0 counts.
//  - Parallel: ParallelScale is half the image height in world units. Rays start on the
//    plane through Position perpendicular to the view direction, t >= 0 only, so geometry
//    behind that plane is clipped (as VTK's near plane would clip it).
//
// Per ray: every tet is clipped against the ray (the four face planes, whatever the winding
// of its corners; zero-volume tets and tets with rho <= 0 are ignored), giving events
// (t_in, +rho) and (t_out, -rho). Sorted, their running sum is the exact piecewise-constant
// multi-stream density on each interval; intervals with density <= 0 are empty space.
//
// EmissionAbsorption: per non-empty interval of length l and density rho, the scalar
// s = rho or log10(rho) (TransferFunction::Scale) is looked up in the colour and opacity
// tables (linear interpolation between equally spaced entries over [RangeMin, RangeMax],
// clamped outside), alpha = 1 - (1 - o)^(l / ScalarOpacityUnitDistance) (alpha = 1 when
// o >= 1), composited front to back: C += (1 - A) c alpha, A += (1 - A) alpha. Compositing
// stops once A > 1 - 1e-6, where everything behind can change a channel by less than 1e-6.
// RGBA is premultiplied. ColumnDensity is also filled: the integral of rho along the ray.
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
#pragma once

#include "Core/Mesh/TetMeshView.h"
#include "Core/Render/RenderTypes.h"

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include <functional>
#include <vector>

namespace darksheet
{

struct DensityEvent;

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
  std::function<void(int px, int py, const std::vector<DensityEvent>& events)> PixelEvents;
};

/// The renderer's double-precision result (Image holds floats). Same layout as Image.
struct ReferenceImage
{
  int Width = 0;
  int Height = 0;
  std::vector<glm::dvec4> RGBA;       ///< premultiplied; zero in ColumnDensity mode
  std::vector<double> ColumnDensity;  ///< mass / length^2
  Image ToImage() const;
};

/// Renders `mesh` exactly (see the file comment). Throws darksheet::Error for bad settings,
/// a degenerate camera, an invalid transfer function (only checked in EmissionAbsorption
/// mode) or a mesh index out of range.
ReferenceImage RenderReferenceExact(const TetMeshView& mesh, const Camera& camera,
  const TransferFunction& transferFunction, const ReferenceRenderSettings& settings);

/// RenderReferenceExact rounded to an Image.
Image RenderReference(const TetMeshView& mesh, const Camera& camera,
  const TransferFunction& transferFunction, const ReferenceRenderSettings& settings);

// ---- Building blocks, public so that unit tests can check them one by one. ----

/// A world-space ray; Direction is unit length for perspective cameras and the view
/// direction for parallel ones, so t is always a world distance.
struct Ray
{
  glm::dvec3 Origin{ 0.0 };
  glm::dvec3 Direction{ 0.0, 0.0, 1.0 };
};

/// The orthonormal camera frame and the image-plane extent; throws darksheet::Error for a
/// degenerate camera (eye at the focal point, ViewUp parallel to the view direction or zero,
/// ViewAngle outside (0, 180), ParallelScale <= 0, non-finite values) or image size <= 0.
struct CameraFrame
{
  glm::dvec3 Eye{ 0.0 };
  glm::dvec3 Forward{ 0.0, 0.0, -1.0 };
  glm::dvec3 Right{ 1.0, 0.0, 0.0 };
  glm::dvec3 Up{ 0.0, 1.0, 0.0 };
  bool Parallel = false;
  int Width = 1;
  int Height = 1;
  /// Perspective: tan(ViewAngle / 2) * (aspect, 1); parallel: half extent in world units.
  double HalfWidth = 1.0;
  double HalfHeight = 1.0;

  static CameraFrame Make(const Camera& camera, int width, int height);
  /// The ray through image point (x, y) in pixel units (pixel centres at +0.5).
  Ray RayThrough(double x, double y) const;
};

/// The ray through the centre of pixel (px, py).
Ray GeneratePixelRay(const Camera& camera, int width, int height, int px, int py);

/// Clips the ray to the tetrahedron (corners in any order) and to t >= 0. Returns false
/// when it misses, only grazes it (tOut <= tIn) or the tet has (near) zero volume.
bool IntersectRayTetrahedron(const Ray& ray, const glm::dvec3 corners[4], double& tIn,
  double& tOut);

/// One end of a ray/tet chord: the density changes by Delta at parameter T.
struct DensityEvent
{
  double T;
  double Delta;
};

/// Checks the transfer function (>= 2 colours and opacities, RangeMax > RangeMin, unit
/// distance > 0, finite values); throws darksheet::Error otherwise.
void ValidateTransferFunction(const TransferFunction& transferFunction);

/// Colour and opacity for a (summed) density rho > 0, per the file comment.
void LookupTransferFunction(
  const TransferFunction& transferFunction, double density, glm::dvec3& color, double& opacity);

/// One front-to-back step (file comment): an interval of `length` at density `rho` over the
/// premultiplied (color, alpha) so far. Nothing for length <= 0 or rho <= 0.
void CompositeInterval(double length, double rho, const TransferFunction& transferFunction,
  glm::dvec3& color, double& alpha);

/// True once alpha is past the early-termination threshold (file comment).
bool IsOpaque(double alpha);

/// The ray parameters [nearest, farthest] at which a box [lo, hi] lies from the camera
/// (perspective: distance from the eye, 0 inside the box; parallel: depth from the camera
/// plane), farthest > nearest. The GPU engine's depth bins for the slice placement span it.
void BoxDepthRange(const CameraFrame& frame, const glm::dvec3& lo, const glm::dvec3& hi,
  double& nearest, double& farthest);

/// How closely two images' colours agree as 8-bit RGB (each channel clamped to [0, 1] and
/// rounded to 1/255, as a PNG holds them, premultiplied over black).
struct ColorAgreement
{
  double PSNR = 99.0;                ///< dB over all pixels and channels; 99 when identical
  double FractionWithin1Of255 = 1.0; ///< pixels whose worst channel differs by <= 1/255
};

/// `a` against `b`; throws darksheet::Error when their sizes differ.
ColorAgreement CompareColors(const Image& a, const Image& b);

/// Sorts `events` in place and composites them front to back (file comment); returns the
/// premultiplied RGBA. The transfer function must be valid.
glm::dvec4 CompositeEvents(
  std::vector<DensityEvent>& events, const TransferFunction& transferFunction);

} // namespace darksheet
