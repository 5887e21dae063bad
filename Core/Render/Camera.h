// DarkSheet core: the camera, its orthonormal frame and the rays through its pixels, shared
// by the exact reference renderer, the GPU engine and the headless renderer.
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
//  - WindowCenter (vtkCamera's): the image window shifted by WindowCenter in normalized
//    [-1, 1] image coordinates, an off-axis frustum. vtkWindowToImageFilter renders each
//    tile of a magnified screenshot with it (and the view angle / parallel scale shrunk).
//    RayThrough honours it; renderers that project geometry to pixels assuming an on-axis
//    frame render such a camera as a region of a larger on-axis image (UnfoldWindowCenter).
#pragma once

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace darksheet
{

/// A camera with vtkCamera's meaning of each field.
struct Camera
{
  glm::dvec3 Position{ 0.0, 0.0, 1.0 };
  glm::dvec3 FocalPoint{ 0.0, 0.0, 0.0 };
  glm::dvec3 ViewUp{ 0.0, 1.0, 0.0 };
  double ViewAngleDegrees = 30.0; ///< full vertical view angle (perspective)
  bool Parallel = false;
  double ParallelScale = 1.0;          ///< half the image height in world units (parallel)
  glm::dvec2 WindowCenter{ 0.0, 0.0 }; ///< off-axis shift, normalized image coordinates
};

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
  glm::dvec2 WindowCenter{ 0.0, 0.0 }; ///< Camera::WindowCenter

  static CameraFrame Make(const Camera& camera, int width, int height);
  /// The ray through image point (x, y) in pixel units (pixel centres at +0.5).
  Ray RayThrough(double x, double y) const;
};

/// An off-axis camera's image as a rectangle of whole pixels of a larger on-axis image:
/// View is the camera with WindowCenter 0 and its view angle (parallel scale) grown so that
/// pixels keep their size, Width x Height the on-axis image, [RegionX, RegionX + width) x
/// [RegionY, RegionY + height) the pixels of the off-axis image. Each pixel's ray is then
/// the off-axis camera's ray through it. Exact when width * (1 - WindowCenter.x) and
/// height * (1 - WindowCenter.y) are integers (every tile of vtkWindowToImageFilter's
/// magnification: WindowCenter = 2 i + 1 - scale); otherwise the image centre is rounded to
/// the nearest half pixel and Exact is false. A camera without WindowCenter comes back as
/// it is (region = whole image). Throws darksheet::Error for a non-finite WindowCenter or
/// an on-axis image over 2^24 pixels on a side.
struct UnfoldedCamera
{
  Camera View;
  int Width = 1;
  int Height = 1;
  int RegionX = 0;
  int RegionY = 0;
  bool Exact = true;
};
UnfoldedCamera UnfoldWindowCenter(const Camera& camera, int width, int height);

/// The ray through the centre of pixel (px, py).
Ray GeneratePixelRay(const Camera& camera, int width, int height, int px, int py);

/// The ray parameters [nearest, farthest] at which a box [lo, hi] lies from the camera
/// (perspective: distance from the eye, 0 inside the box; parallel: depth from the camera
/// plane), farthest > nearest. The GPU engine's depth bins for the slice placement span it.
void BoxDepthRange(const CameraFrame& frame, const glm::dvec3& lo, const glm::dvec3& hi,
  double& nearest, double& farthest);

} // namespace darksheet
