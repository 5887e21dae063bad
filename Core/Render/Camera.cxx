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
  if (!std::isfinite(camera.WindowCenter.x) || !std::isfinite(camera.WindowCenter.y))
  {
    throw Error("RenderReference: camera WindowCenter must be finite");
  }
  frame.WindowCenter = camera.WindowCenter;
  return frame;
}

Ray CameraFrame::RayThrough(double x, double y) const
{
  // vtkCamera's off-axis frustum: normalized image coordinate u maps to u + WindowCenter.
  const double a = (2.0 * x / this->Width - 1.0 + this->WindowCenter.x) * this->HalfWidth;
  const double b = (2.0 * y / this->Height - 1.0 + this->WindowCenter.y) * this->HalfHeight;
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

namespace
{

/// One axis of UnfoldWindowCenter: the off-axis image of n pixels has the on-axis image's
/// centre at c2 / 2 pixels from its low edge, c2 = n (1 - windowCenter); the on-axis image
/// of `unfolded` pixels centred there that contains it starts `origin` pixels before it.
bool UnfoldAxis(int n, double windowCenter, int& unfolded, int& origin)
{
  const double c2 = n * (1.0 - windowCenter);
  const double limit = double(1 << 24);
  if (!(std::abs(c2) < limit))
  {
    throw Error("RenderReference: camera WindowCenter " + DescribeNumber(windowCenter) +
      " puts the image centre too far outside the image");
  }
  const double rounded = std::round(c2);
  const int centre2 = static_cast<int>(rounded);
  const int low = std::min(0, centre2 - n); // the on-axis image's low edge, <= 0
  origin = -low;
  unfolded = centre2 - 2 * low;
  return std::abs(c2 - rounded) <= 1e-9 * std::max(1.0, std::abs(c2));
}

} // namespace

UnfoldedCamera UnfoldWindowCenter(const Camera& camera, int width, int height)
{
  UnfoldedCamera out;
  out.View = camera;
  out.Width = width;
  out.Height = height;
  if (camera.WindowCenter == glm::dvec2(0.0))
  {
    return out;
  }
  if (!std::isfinite(camera.WindowCenter.x) || !std::isfinite(camera.WindowCenter.y))
  {
    throw Error("RenderReference: camera WindowCenter must be finite");
  }
  const bool exactX = UnfoldAxis(width, camera.WindowCenter.x, out.Width, out.RegionX);
  const bool exactY = UnfoldAxis(height, camera.WindowCenter.y, out.Height, out.RegionY);
  out.Exact = exactX && exactY;
  out.View.WindowCenter = glm::dvec2(0.0);
  // Same pixel size: the half height grows with the image height.
  const double grow = static_cast<double>(out.Height) / height;
  if (camera.Parallel)
  {
    out.View.ParallelScale = camera.ParallelScale * grow;
  }
  else
  {
    const double pi = 3.14159265358979323846;
    const double half = std::tan(0.5 * camera.ViewAngleDegrees * pi / 180.0) * grow;
    out.View.ViewAngleDegrees = 2.0 * std::atan(half) * 180.0 / pi;
  }
  return out;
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
