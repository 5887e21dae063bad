// DarkSheet core: cutting space into one brick per rank for a distributed render.
//
// Why: ordered compositing needs bricks that tile space with a visibility order for every
// camera; the leaves of a kd tree have one. Each rank renders the part of every ray inside
// its brick (Core/Render/RayBrick.h) from every Lagrangian box that meets it.
//
// The tree splits a brick along its longest axis at the weighted quantile of the points
// inside it that gives the lower child floor(p / 2) of its p ranks' share of the weight
// (p need not be a power of two). Every rank computes the same bricks from the same
// all-gathered points, so nothing else needs to be agreed.
#pragma once

#include <array>
#include <vector>

namespace darksheet
{

using Bounds6 = std::array<double, 6>; ///< x0, x1, y0, y1, z0, z1

struct WeightedPoint
{
  std::array<double, 3> Position{ 0.0, 0.0, 0.0 };
  double Weight = 0.0; ///< e.g. the tets of a box, placed at its centre
};

/// `bricks` bricks tiling `domain`, brick r for rank r, deterministic for given input.
/// Points outside the domain count as on its boundary. A cut lies midway between the two
/// points it parts (points of one coordinate are never parted); a brick with nothing to
/// part is cut in proportion to its ranks. Throws darksheet::Error when bricks < 1, the
/// domain is empty or not finite, a weight is negative or not finite or a coordinate NaN.
std::vector<Bounds6> KdBricks(
  const std::vector<WeightedPoint>& points, int bricks, const Bounds6& domain);

/// The bricks (indices) that the closed box `bounds` meets (touching a face counts). The
/// faces of the bricks' union count as unbounded, as the renderer's outer brick faces are
/// (RayBrick.h): a box reaching out of the union meets the bricks along that side.
std::vector<int> BricksMeeting(const Bounds6& bounds, const std::vector<Bounds6>& bricks);

} // namespace darksheet
