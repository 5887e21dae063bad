#include "Core/Render/RayBrick.h"

#include "Core/Common/Error.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace darksheet
{

void BrickInterval(const RayBrick& brick, const Ray& ray, double& t0, double& t1)
{
  t0 = -std::numeric_limits<double>::infinity();
  t1 = std::numeric_limits<double>::infinity();
  if (!brick.Enabled)
  {
    return;
  }
  for (int a = 0; a < 3; ++a)
  {
    const double o = ray.Origin[a];
    const double d = ray.Direction[a];
    if (d == 0.0)
    {
      if (o < brick.Min[a] || o > brick.Max[a])
      {
        t0 = std::numeric_limits<double>::infinity();
        t1 = -std::numeric_limits<double>::infinity();
        return;
      }
      continue;
    }
    // (c - o) / d for both faces, as the neighbouring brick computes it for its own.
    const double low = (brick.Min[a] - o) / d;
    const double high = (brick.Max[a] - o) / d;
    t0 = std::max(t0, std::min(low, high));
    t1 = std::min(t1, std::max(low, high));
  }
}

void ValidateBrick(const RayBrick& brick, const char* who)
{
  if (!brick.Enabled)
  {
    return;
  }
  for (int a = 0; a < 3; ++a)
  {
    if (std::isnan(brick.Min[a]) || std::isnan(brick.Max[a]) || brick.Min[a] > brick.Max[a])
    {
      throw Error(std::string(who) + ": the brick's axis " + std::to_string(a) + " runs from " +
        std::to_string(brick.Min[a]) + " to " + std::to_string(brick.Max[a]) +
        " (needs min <= max, no NaN)");
    }
  }
}

} // namespace darksheet
