// Test helpers shared by the CPU (TestRayBrick) and GPU (TestGLBrick) brick tests: bricks
// of two cuts, and the front-to-back "over" of bricked images in each pixel's ray order,
// which is what IceT's ordered compositing does with the ranks' images.
#pragma once

#include "Core/Render/Camera.h"
#include "Core/Render/RayBrick.h"

#include <algorithm>
#include <limits>
#include <utility>
#include <vector>

namespace bricktest
{

/// The four bricks of the cuts x = cx and y = cy; the union's outer faces unbounded.
inline std::vector<darksheet::RayBrick> FourBricks(double cx, double cy)
{
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<darksheet::RayBrick> bricks;
  for (int i = 0; i < 2; ++i)
  {
    for (int j = 0; j < 2; ++j)
    {
      darksheet::RayBrick brick;
      brick.Enabled = true;
      brick.Min = { i == 0 ? -inf : cx, j == 0 ? -inf : cy, -inf };
      brick.Max = { i == 0 ? cx : inf, j == 0 ? cy : inf, inf };
      bricks.push_back(brick);
    }
  }
  return bricks;
}

/// Calls visit(pixel, order) for every pixel of a width x height image of `camera`, with
/// the bricks' indices in the order the pixel's ray enters them.
template <typename Visit>
void ForEachPixelInBrickOrder(const std::vector<darksheet::RayBrick>& bricks,
  const darksheet::Camera& camera, int width, int height, Visit&& visit)
{
  const darksheet::CameraFrame frame = darksheet::CameraFrame::Make(camera, width, height);
  std::vector<std::pair<double, std::size_t>> order;
  std::vector<std::size_t> indices;
  for (int py = 0; py < height; ++py)
  {
    for (int px = 0; px < width; ++px)
    {
      const darksheet::Ray ray = frame.RayThrough(px + 0.5, py + 0.5);
      order.clear();
      for (std::size_t b = 0; b < bricks.size(); ++b)
      {
        double t0, t1;
        darksheet::BrickInterval(bricks[b], ray, t0, t1);
        order.emplace_back(t0, b);
      }
      std::sort(order.begin(), order.end());
      indices.clear();
      for (const auto& entry : order)
      {
        indices.push_back(entry.second);
      }
      visit(static_cast<std::size_t>(py) * width + px, indices);
    }
  }
}

/// `images[0]` with its RGBA replaced by the front-to-back "over" of all images' RGBA
/// (premultiplied) in each pixel's brick order; `Image` is darksheet::Image or
/// darksheet::ReferenceImage.
template <typename Image>
Image CompositeBricks(const std::vector<Image>& images,
  const std::vector<darksheet::RayBrick>& bricks, const darksheet::Camera& camera, int width,
  int height)
{
  Image result = images[0];
  ForEachPixelInBrickOrder(bricks, camera, width, height,
    [&](std::size_t pixel, const std::vector<std::size_t>& order)
    {
      auto over = images[0].RGBA[pixel];
      over *= 0;
      for (std::size_t b : order)
      {
        over += (1 - over.w) * images[b].RGBA[pixel];
      }
      result.RGBA[pixel] = over;
    });
  return result;
}

} // namespace bricktest
