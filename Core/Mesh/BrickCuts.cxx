#include "Core/Mesh/BrickCuts.h"

#include "Core/Common/Error.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numeric>
#include <string>

namespace darksheet
{

namespace
{

/// A point clamped into the domain (points outside it would give cuts outside their
/// brick). Sorts are stable, so equal coordinates keep the input order: every rank cuts
/// the same.
struct Item
{
  std::array<double, 3> Position;
  double Weight;
};

/// The longest axis of a brick; the lowest of equally long ones.
int LongestAxis(const Bounds6& brick)
{
  int axis = 0;
  for (int a = 1; a < 3; ++a)
  {
    if (brick[2 * a + 1] - brick[2 * a] > brick[2 * axis + 1] - brick[2 * axis])
    {
      axis = a;
    }
  }
  return axis;
}

/// Where to cut `items` (sorted along `axis`) so that the lower part's weight is closest
/// to `target`: between two consecutive items of different coordinates (items at one
/// coordinate cannot be parted). Returns the number of items below the cut, or 0 when no
/// cut exists (fewer than two distinct coordinates, or no weight).
std::size_t QuantileCut(const std::vector<Item>& items, int axis, double target)
{
  std::size_t best = 0;
  double bestError = std::numeric_limits<double>::infinity();
  double below = 0.0;
  for (std::size_t k = 0; k + 1 < items.size(); ++k)
  {
    below += items[k].Weight;
    if (items[k].Position[axis] == items[k + 1].Position[axis])
    {
      continue;
    }
    const double error = std::abs(below - target);
    if (error < bestError)
    {
      bestError = error;
      best = k + 1;
    }
  }
  return best;
}

void Split(std::vector<Item> items, const Bounds6& brick, int firstRank, int ranks,
  std::vector<Bounds6>& bricks)
{
  if (ranks == 1)
  {
    bricks[firstRank] = brick;
    return;
  }
  const int lowerRanks = ranks / 2;
  const int axis = LongestAxis(brick);
  std::stable_sort(items.begin(), items.end(),
    [axis](const Item& a, const Item& b) { return a.Position[axis] < b.Position[axis]; });
  double weight = 0.0;
  for (const Item& item : items)
  {
    weight += item.Weight;
  }
  const double target = weight * lowerRanks / ranks;
  std::size_t below = weight > 0.0 ? QuantileCut(items, axis, target) : 0;
  double cut;
  if (below > 0)
  {
    cut = 0.5 * (items[below - 1].Position[axis] + items[below].Position[axis]);
  }
  else
  {
    // Nothing to weigh (or nothing that can be parted): cut the extent in proportion, so
    // that the bricks still tile it.
    const double lo = brick[2 * axis], hi = brick[2 * axis + 1];
    cut = lo + (hi - lo) * lowerRanks / ranks;
    below = static_cast<std::size_t>(
      std::partition_point(items.begin(), items.end(),
        [&](const Item& item) { return item.Position[axis] < cut; }) -
      items.begin());
  }
  Bounds6 lower = brick, upper = brick;
  lower[2 * axis + 1] = cut;
  upper[2 * axis] = cut;
  std::vector<Item> upperItems(items.begin() + below, items.end());
  items.resize(below);
  Split(std::move(items), lower, firstRank, lowerRanks, bricks);
  Split(std::move(upperItems), upper, firstRank + lowerRanks, ranks - lowerRanks, bricks);
}

} // namespace

std::vector<Bounds6> KdBricks(
  const std::vector<WeightedPoint>& points, int bricks, const Bounds6& domain)
{
  if (bricks < 1)
  {
    throw Error("kd bricks: need at least 1 brick, got " + std::to_string(bricks));
  }
  for (int a = 0; a < 3; ++a)
  {
    if (!std::isfinite(domain[2 * a]) || !std::isfinite(domain[2 * a + 1]) ||
      !(domain[2 * a] < domain[2 * a + 1]))
    {
      throw Error("kd bricks: the domain must be finite and not empty, axis " +
        std::to_string(a) + " is [" + DescribeNumber(domain[2 * a]) + ", " +
        DescribeNumber(domain[2 * a + 1]) + "]");
    }
  }
  std::vector<Item> items;
  items.reserve(points.size());
  for (std::size_t p = 0; p < points.size(); ++p)
  {
    const WeightedPoint& point = points[p];
    if (!(point.Weight >= 0.0) || !std::isfinite(point.Weight))
    {
      throw Error("kd bricks: point " + std::to_string(p) + " has weight " +
        DescribeNumber(point.Weight) + "; weights must be finite and >= 0");
    }
    Item item{ point.Position, point.Weight };
    for (int a = 0; a < 3; ++a)
    {
      if (std::isnan(item.Position[a]))
      {
        throw Error("kd bricks: point " + std::to_string(p) + " has a NaN coordinate");
      }
      item.Position[a] = std::min(std::max(item.Position[a], domain[2 * a]), domain[2 * a + 1]);
    }
    items.push_back(item);
  }
  std::vector<Bounds6> result(static_cast<std::size_t>(bricks));
  Split(std::move(items), domain, 0, bricks, result);
  return result;
}

std::vector<int> BricksMeeting(const Bounds6& bounds, const std::vector<Bounds6>& bricks)
{
  // The faces of the bricks' union stand for +-infinity (RayBrick.h): a box reaching past
  // the union still meets the bricks on that side.
  Bounds6 outer = bricks.empty() ? Bounds6{} : bricks[0];
  for (const Bounds6& brick : bricks)
  {
    for (int a = 0; a < 3; ++a)
    {
      outer[2 * a] = std::min(outer[2 * a], brick[2 * a]);
      outer[2 * a + 1] = std::max(outer[2 * a + 1], brick[2 * a + 1]);
    }
  }
  std::vector<int> meeting;
  for (std::size_t r = 0; r < bricks.size(); ++r)
  {
    bool meets = true;
    for (int a = 0; a < 3 && meets; ++a)
    {
      const bool openBelow = bricks[r][2 * a] == outer[2 * a];
      const bool openAbove = bricks[r][2 * a + 1] == outer[2 * a + 1];
      meets = (openAbove || bounds[2 * a] <= bricks[r][2 * a + 1]) &&
        (openBelow || bounds[2 * a + 1] >= bricks[r][2 * a]);
    }
    if (meets)
    {
      meeting.push_back(static_cast<int>(r));
    }
  }
  return meeting;
}

} // namespace darksheet
