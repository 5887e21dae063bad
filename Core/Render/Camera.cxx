// DarkSheet core: the camera frame, its rays and a box's depth range (see Camera.h).
#include "Core/Render/Camera.h"

#include "Core/Common/Error.h"

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

namespace darksheet
{
namespace
{

bool IsFinite(const glm::dvec3& v)
{
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

} // namespace

CameraFrame CameraFrame::Make(const Camera& camera, int width, int height)
{
  if (width <= 0 || height <= 0)
  {
    throw Error("RenderReference: image size must be positive, got " + std::to_string(width) +
      " x " + std::to_string(height));
  }
  if (!IsFinite(camera.Position) || !IsFinite(camera.FocalPoint) || !IsFinite(camera.ViewUp))
  {
    throw Error("RenderReference: camera position, focal point and view up must be finite");
  }
  const glm::dvec3 view = camera.FocalPoint - camera.Position;
  const double distance = glm::length(view);
  if (!(distance > 0.0))
  {
    throw Error("RenderReference: degenerate camera, the position equals the focal point");
  }
  CameraFrame frame;
  frame.Eye = camera.Position;
  frame.Forward = view / distance;
  const glm::dvec3 right = glm::cross(frame.Forward, camera.ViewUp);
  const double upLength = glm::length(camera.ViewUp);
  if (!(glm::length(right) > 1e-12 * upLength) || !(upLength > 0.0))
  {
    throw Error("RenderReference: degenerate camera, ViewUp is zero or parallel to the view "
                "direction");
  }
  frame.Right = glm::normalize(right);
  frame.Up = glm::cross(frame.Right, frame.Forward);
  frame.Parallel = camera.Parallel;
  frame.Width = width;
  frame.Height = height;
  const double aspect = static_cast<double>(width) / height;
  if (camera.Parallel)
  {
    if (!(camera.ParallelScale > 0.0) || !std::isfinite(camera.ParallelScale))
    {
      throw Error("RenderReference: ParallelScale must be positive and finite, got " +
        DescribeNumber(camera.ParallelScale));
    }
    frame.HalfHeight = camera.ParallelScale;
  }
  else
  {
    if (!(camera.ViewAngleDegrees > 0.0 && camera.ViewAngleDegrees < 180.0))
    {
      throw Error("RenderReference: ViewAngle must be in (0, 180) degrees, got " +
        DescribeNumber(camera.ViewAngleDegrees));
    }
    frame.HalfHeight = std::tan(0.5 * camera.ViewAngleDegrees * 3.14159265358979323846 / 180.0);
  }
  frame.HalfWidth = frame.HalfHeight * aspect;
  return frame;
}

Ray CameraFrame::RayThrough(double x, double y) const
{
  const double a = (2.0 * x / this->Width - 1.0) * this->HalfWidth;
  const double b = (2.0 * y / this->Height - 1.0) * this->HalfHeight;
  Ray ray;
  if (this->Parallel)
  {
    ray.Origin = this->Eye + a * this->Right + b * this->Up;
    ray.Direction = this->Forward;
  }
  else
  {
    ray.Origin = this->Eye;
    ray.Direction = glm::normalize(this->Forward + a * this->Right + b * this->Up);
  }
  return ray;
}

Ray GeneratePixelRay(const Camera& camera, int width, int height, int px, int py)
{
  return CameraFrame::Make(camera, width, height).RayThrough(px + 0.5, py + 0.5);
}

void BoxDepthRange(const CameraFrame& frame, const glm::dvec3& lo, const glm::dvec3& hi,
  double& nearest, double& farthest)
{
  nearest = 1e300;
  farthest = 0.0;
  for (int c = 0; c < 8; ++c)
  {
    const glm::dvec3 corner((c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z);
    const glm::dvec3 r = corner - frame.Eye;
    const double t = frame.Parallel ? glm::dot(r, frame.Forward) : glm::length(r);
    farthest = std::max(farthest, t);
    nearest = std::min(nearest, t);
  }
  if (!frame.Parallel)
  {
    // The nearest point of the box, not of its corners (0 with the eye inside).
    nearest = glm::length(glm::clamp(frame.Eye, lo, hi) - frame.Eye);
  }
  nearest = std::max(nearest, 0.0);
  if (!(farthest > nearest))
  {
    farthest = nearest + 1.0;
  }
}

} // namespace darksheet
