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
#pragma once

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
  double ParallelScale = 1.0; ///< half the image height in world units (parallel)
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

  static CameraFrame Make(const Camera& camera, int width, int height);
  /// The ray through image point (x, y) in pixel units (pixel centres at +0.5).
  Ray RayThrough(double x, double y) const;
};

/// The ray through the centre of pixel (px, py).
Ray GeneratePixelRay(const Camera& camera, int width, int height, int px, int py);

/// The ray parameters [nearest, farthest] at which a box [lo, hi] lies from the camera
/// (perspective: distance from the eye, 0 inside the box; parallel: depth from the camera
/// plane), farthest > nearest. The GPU engine's depth bins for the slice placement span it.
void BoxDepthRange(const CameraFrame& frame, const glm::dvec3& lo, const glm::dvec3& hi,
  double& nearest, double& farthest);

} // namespace darksheet
