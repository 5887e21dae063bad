// The kd bricks of a distributed render (Core/Mesh/BrickCuts.h): for any rank count they
// tile the domain without overlap, balance the weight to within the granularity of the
// points, are the same for the same input, and BricksMeeting finds every brick a closed
// box meets, faces and the union's outside included.
#include "Core/Common/Error.h"
#include "Core/Mesh/BrickCuts.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

using namespace darksheet;

namespace
{

constexpr double Inf = std::numeric_limits<double>::infinity();

double Volume(const Bounds6& b)
{
  return (b[1] - b[0]) * (b[3] - b[2]) * (b[5] - b[4]);
}

bool Inside(const std::array<double, 3>& p, const Bounds6& b)
{
  return p[0] >= b[0] && p[0] < b[1] && p[1] >= b[2] && p[1] < b[3] && p[2] >= b[4] && p[2] < b[5];
}

/// Clustered points (a cosmic web stand-in): most weight in a few blobs.
std::vector<WeightedPoint> ClusteredPoints(std::size_t count, unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> blob(0.0, 0.05);
  const std::array<double, 3> centres[3] = { { 0.2, 0.7, 0.4 }, { 0.8, 0.3, 0.5 },
    { 0.5, 0.5, 0.9 } };
  std::vector<WeightedPoint> points(count);
  for (std::size_t p = 0; p < count; ++p)
  {
    const bool clustered = p % 4 != 0;
    for (int a = 0; a < 3; ++a)
    {
      const double v = clustered ? centres[p % 3][a] + blob(rng) : uniform(rng);
      points[p].Position[a] = std::min(0.999, std::max(0.0, v)) * (a + 1.0);
    }
    points[p].Weight = 1.0 + std::floor(4.0 * uniform(rng));
  }
  return points;
}

} // namespace

TEST(BrickCuts, BricksTileTheDomainAndBalanceTheWeight)
{
  const Bounds6 domain{ 0.0, 1.0, 0.0, 2.0, 0.0, 3.0 };
  const std::vector<WeightedPoint> points = ClusteredPoints(5000, 3);
  double total = 0.0, heaviest = 0.0;
  for (const WeightedPoint& p : points)
  {
    total += p.Weight;
    heaviest = std::max(heaviest, p.Weight);
  }
  for (int ranks = 1; ranks <= 7; ++ranks)
  {
    const std::vector<Bounds6> bricks = KdBricks(points, ranks, domain);
    ASSERT_EQ(bricks.size(), static_cast<std::size_t>(ranks));
    double volume = 0.0;
    for (int r = 0; r < ranks; ++r)
    {
      volume += Volume(bricks[r]);
      for (int a = 0; a < 3; ++a)
      {
        EXPECT_GE(bricks[r][2 * a], domain[2 * a]);
        EXPECT_LE(bricks[r][2 * a + 1], domain[2 * a + 1]);
        EXPECT_LE(bricks[r][2 * a], bricks[r][2 * a + 1]);
      }
      for (int q = 0; q < r; ++q)
      {
        double overlap = 1.0;
        for (int a = 0; a < 3; ++a)
        {
          overlap *= std::max(0.0,
            std::min(bricks[r][2 * a + 1], bricks[q][2 * a + 1]) -
              std::max(bricks[r][2 * a], bricks[q][2 * a]));
        }
        EXPECT_EQ(overlap, 0.0) << ranks << " ranks: bricks " << q << " and " << r << " overlap";
      }
    }
    EXPECT_NEAR(volume, Volume(domain), 1e-12 * Volume(domain)) << ranks << " ranks";

    // Each point lies in exactly one brick (half-open bricks; the domain's top faces
    // closed), and each brick's weight is its share within one point per level of cuts.
    std::vector<double> weight(ranks, 0.0);
    for (const WeightedPoint& p : points)
    {
      int owners = 0;
      for (int r = 0; r < ranks; ++r)
      {
        if (Inside(p.Position, bricks[r]))
        {
          ++owners;
          weight[r] += p.Weight;
        }
      }
      EXPECT_EQ(owners, 1) << ranks << " ranks";
    }
    const double levels = std::ceil(std::log2(ranks));
    for (int r = 0; r < ranks; ++r)
    {
      EXPECT_NEAR(weight[r], total / ranks, levels * heaviest) << ranks << " ranks, brick " << r;
    }
    EXPECT_EQ(KdBricks(points, ranks, domain), bricks) << "deterministic";
  }
}

TEST(BrickCuts, TheFirstCutOfThreeRanksGivesTheLowerChildOneThird)
{
  // Equal weights on a line along the longest axis (y): the first cut parts 1/3 from 2/3.
  std::vector<WeightedPoint> points;
  for (int p = 0; p < 9; ++p)
  {
    WeightedPoint w;
    w.Position = { 0.5, p + 0.5, 0.5 };
    w.Weight = 1.0;
    points.push_back(w);
  }
  const std::vector<Bounds6> bricks = KdBricks(points, 3, { 0.0, 1.0, 0.0, 9.0, 0.0, 1.0 });
  ASSERT_EQ(bricks.size(), 3u);
  EXPECT_EQ(bricks[0][3], 3.0) << "midway between the 3rd and the 4th point";
  EXPECT_EQ(bricks[1][2], 3.0);
  EXPECT_EQ(bricks[1][3], 6.0);
  EXPECT_EQ(bricks[2][2], 6.0);
}

TEST(BrickCuts, NoPointsOrOneCoordinateStillTile)
{
  const Bounds6 domain{ -1.0, 1.0, -1.0, 1.0, -1.0, 1.0 };
  for (int ranks = 1; ranks <= 7; ++ranks)
  {
    std::vector<WeightedPoint> same(10);
    for (WeightedPoint& p : same)
    {
      p.Position = { 0.25, 0.25, 0.25 };
      p.Weight = 2.0;
    }
    for (const auto& points : { std::vector<WeightedPoint>{}, same })
    {
      const std::vector<Bounds6> bricks = KdBricks(points, ranks, domain);
      double volume = 0.0;
      for (const Bounds6& b : bricks)
      {
        volume += Volume(b);
      }
      EXPECT_NEAR(volume, 8.0, 1e-12) << ranks << " ranks";
    }
  }
}

TEST(BrickCuts, BadInputThrows)
{
  const Bounds6 domain{ 0.0, 1.0, 0.0, 1.0, 0.0, 1.0 };
  EXPECT_THROW(KdBricks({}, 0, domain), Error);
  EXPECT_THROW(KdBricks({}, 2, { 0.0, 1.0, 0.0, 0.0, 0.0, 1.0 }), Error);
  EXPECT_THROW(KdBricks({}, 2, { 0.0, Inf, 0.0, 1.0, 0.0, 1.0 }), Error);
  WeightedPoint bad;
  bad.Weight = -1.0;
  EXPECT_THROW(KdBricks({ bad }, 2, domain), Error);
  bad.Weight = 1.0;
  bad.Position[1] = std::nan("");
  EXPECT_THROW(KdBricks({ bad }, 2, domain), Error);
}

TEST(BrickCuts, BricksMeetingCountsFacesAndTheOutside)
{
  // Bricks of the cuts x = 1 and (on the upper side) y = 1, in [0, 2]^3.
  const std::vector<Bounds6> bricks{ { 0.0, 1.0, 0.0, 2.0, 0.0, 2.0 },
    { 1.0, 2.0, 0.0, 1.0, 0.0, 2.0 }, { 1.0, 2.0, 1.0, 2.0, 0.0, 2.0 } };
  using List = std::vector<int>;
  EXPECT_EQ(BricksMeeting({ 0.2, 0.5, 0.2, 0.5, 0.2, 0.5 }, bricks), (List{ 0 }));
  EXPECT_EQ(BricksMeeting({ 0.2, 1.0, 0.2, 0.5, 0.2, 0.5 }, bricks), (List{ 0, 1 }))
    << "touching the face x = 1";
  EXPECT_EQ(BricksMeeting({ 1.0, 1.5, 1.0, 1.5, 0.2, 0.5 }, bricks), (List{ 0, 1, 2 }))
    << "touching the edge x = 1, y = 1";
  EXPECT_EQ(BricksMeeting({ 1.2, 1.5, 1.2, 1.5, 0.2, 0.5 }, bricks), (List{ 2 }));
  EXPECT_EQ(BricksMeeting({ 1.2, 1.5, 1.0000001, 1.5, 0.2, 0.5 }, bricks), (List{ 2 }));
  EXPECT_EQ(BricksMeeting({ 2.5, 3.0, 0.2, 0.5, 0.2, 0.5 }, bricks), (List{ 1 }))
    << "beyond the union's face x = 2: the outer faces are unbounded";
  EXPECT_EQ(BricksMeeting({ -3.0, -2.0, -3.0, 5.0, 4.0, 5.0 }, bricks), (List{ 0 }));
  EXPECT_EQ(BricksMeeting({ -1.0, 3.0, -1.0, 3.0, -1.0, 3.0 }, bricks), (List{ 0, 1, 2 }));
  EXPECT_TRUE(BricksMeeting({ 0.2, 0.5, 0.2, 0.5, 0.2, 0.5 }, {}).empty());
}
