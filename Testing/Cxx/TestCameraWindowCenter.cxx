// The core camera's rays are VTK's: for on-axis and off-axis (WindowCenter) cameras, the
// perspective and parallel projections, vertical and horizontal view angles, each pixel
// centre's ray from vtkPhaseSpaceCoreBridge::ConvertCamera + CameraFrame::RayThrough passes
// through the points that vtkCamera's composite projection matrix maps to that pixel centre
// (the matrix VTK draws opaque geometry with). And an off-axis camera unfolded into a region
// of a larger on-axis image (UnfoldWindowCenter, how both engines draw magnified-screenshot
// tiles) keeps every pixel's ray.
#include "vtkCamera.h"
#include "vtkMatrix4x4.h"
#include "vtkNew.h"
#include "vtkPhaseSpaceCoreBridge.h"

#include "Core/Render/Camera.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>

namespace
{

struct Case
{
  bool Parallel;
  bool Horizontal;
  double WindowCenter[2];
  int Width, Height;
};

/// The world point VTK's composite projection maps to NDC (x, y, z).
glm::dvec3 Unproject(vtkMatrix4x4* inverse, double x, double y, double z)
{
  const double in[4] = { x, y, z, 1.0 };
  double out[4];
  inverse->MultiplyPoint(in, out);
  return glm::dvec3(out[0], out[1], out[2]) / out[3];
}

/// Distance of point p from the ray.
double Off(const darksheet::Ray& ray, const glm::dvec3& p)
{
  const glm::dvec3 d = p - ray.Origin;
  return glm::length(d - glm::dot(d, ray.Direction) * ray.Direction);
}

} // namespace

TEST(CameraWindowCenter, RaysAreThoseOfVTKsCompositeProjection)
{
  const Case cases[] = {
    { false, false, { 0.0, 0.0 }, 40, 30 },
    { false, false, { -1.0, 1.0 }, 40, 30 },
    { false, true, { 1.0, -1.0 }, 31, 27 },
    { false, false, { 0.37, -2.5 }, 33, 20 },
    { true, false, { -1.0, -1.0 }, 40, 30 },
    { true, false, { 3.0, 0.25 }, 25, 36 },
  };
  for (const Case& c : cases)
  {
    vtkNew<vtkCamera> camera;
    camera->SetPosition(3.0, -2.0, 7.0);
    camera->SetFocalPoint(0.5, 0.25, -0.5);
    camera->SetViewUp(0.1, 1.0, 0.2);
    camera->SetViewAngle(35.0);
    camera->SetUseHorizontalViewAngle(c.Horizontal);
    camera->SetParallelProjection(c.Parallel);
    camera->SetParallelScale(2.5);
    camera->SetWindowCenter(c.WindowCenter[0], c.WindowCenter[1]);
    camera->SetClippingRange(0.5, 40.0);
    const double aspect = static_cast<double>(c.Width) / c.Height;
    vtkNew<vtkMatrix4x4> inverse;
    inverse->DeepCopy(camera->GetCompositeProjectionTransformMatrix(aspect, -1.0, 1.0));
    inverse->Invert();

    const darksheet::Camera core = vtkPhaseSpaceCoreBridge::ConvertCamera(camera, aspect);
    const darksheet::CameraFrame frame = darksheet::CameraFrame::Make(core, c.Width, c.Height);
    const darksheet::UnfoldedCamera unfolded =
      darksheet::UnfoldWindowCenter(core, c.Width, c.Height);
    const darksheet::CameraFrame onAxis =
      darksheet::CameraFrame::Make(unfolded.View, unfolded.Width, unfolded.Height);
    EXPECT_EQ(unfolded.View.WindowCenter, glm::dvec2(0.0));
    const bool exact = std::abs(c.WindowCenter[0] - 0.37) > 0.01;
    EXPECT_EQ(unfolded.Exact, exact);
    EXPECT_GE(unfolded.RegionX, 0);
    EXPECT_GE(unfolded.RegionY, 0);
    EXPECT_LE(unfolded.RegionX + c.Width, unfolded.Width);
    EXPECT_LE(unfolded.RegionY + c.Height, unfolded.Height);
    for (int py = 0; py < c.Height; py += 3)
    {
      for (int px = 0; px < c.Width; px += 3)
      {
        const darksheet::Ray ray = frame.RayThrough(px + 0.5, py + 0.5);
        const double x = 2.0 * (px + 0.5) / c.Width - 1.0;
        const double y = 2.0 * (py + 0.5) / c.Height - 1.0;
        const glm::dvec3 nearPoint = Unproject(inverse, x, y, -1.0);
        const glm::dvec3 farPoint = Unproject(inverse, x, y, 0.9);
        EXPECT_LT(Off(ray, nearPoint), 1e-9 * 40.0) << px << " " << py;
        EXPECT_LT(Off(ray, farPoint), 1e-9 * 40.0) << px << " " << py;
        // Rays run away from the camera.
        EXPECT_GT(glm::dot(farPoint - nearPoint, ray.Direction), 0.0);
        if (exact)
        {
          const darksheet::Ray same =
            onAxis.RayThrough(unfolded.RegionX + px + 0.5, unfolded.RegionY + py + 0.5);
          EXPECT_LT(glm::length(same.Origin - ray.Origin), 1e-9 * 10.0);
          EXPECT_LT(glm::length(same.Direction - ray.Direction), 1e-12);
        }
      }
    }
  }
}

TEST(CameraWindowCenter, MagnifiedTilesUnfoldToTheBigImage)
{
  // vtkWindowToImageFilter at scale 3: tile (i, j) has WindowCenter (2i + 1 - 3, 2j + 1 - 3)
  // and a third of the view angle's tangent; unfolded, each is its rectangle of the 3W x 3H
  // image of the original camera.
  darksheet::Camera camera;
  camera.ViewAngleDegrees = 40.0;
  const int w = 21, h = 16, scale = 3;
  darksheet::Camera tile = camera;
  tile.ViewAngleDegrees = 2.0 *
    std::atan(std::tan(0.5 * 40.0 * 3.14159265358979323846 / 180.0) / scale) * 180.0 /
    3.14159265358979323846;
  for (int j = 0; j < scale; ++j)
  {
    for (int i = 0; i < scale; ++i)
    {
      tile.WindowCenter = glm::dvec2(2 * i + 1 - scale, 2 * j + 1 - scale);
      const darksheet::UnfoldedCamera unfolded = darksheet::UnfoldWindowCenter(tile, w, h);
      EXPECT_TRUE(unfolded.Exact);
      // The on-axis image is centred where the big image is (in tile pixels from the
      // tile's corner: scale * w / 2 - i * w) and contains the tile.
      EXPECT_EQ(unfolded.Width - 2 * unfolded.RegionX, scale * w - 2 * i * w);
      EXPECT_EQ(unfolded.Height - 2 * unfolded.RegionY, scale * h - 2 * j * h);
      EXPECT_LE(unfolded.RegionX + w, unfolded.Width);
      EXPECT_LE(unfolded.RegionY + h, unfolded.Height);
      const darksheet::CameraFrame onAxis =
        darksheet::CameraFrame::Make(unfolded.View, unfolded.Width, unfolded.Height);
      const darksheet::CameraFrame big = darksheet::CameraFrame::Make(camera, scale * w, scale * h);
      const darksheet::CameraFrame part = darksheet::CameraFrame::Make(tile, w, h);
      for (int py = 0; py < h; py += 5)
      {
        for (int px = 0; px < w; px += 5)
        {
          const darksheet::Ray a = big.RayThrough(i * w + px + 0.5, j * h + py + 0.5);
          const darksheet::Ray b = part.RayThrough(px + 0.5, py + 0.5);
          const darksheet::Ray c =
            onAxis.RayThrough(unfolded.RegionX + px + 0.5, unfolded.RegionY + py + 0.5);
          EXPECT_LT(glm::length(a.Direction - b.Direction), 1e-12);
          EXPECT_LT(glm::length(a.Direction - c.Direction), 1e-12);
        }
      }
    }
  }
}
