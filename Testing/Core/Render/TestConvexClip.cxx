// Unit tests of the convex polyhedron clipper behind the exact column-density renderer.
#include "Core/Render/ConvexClip.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <random>

using darksheet::ConvexPolyhedron;
using darksheet::Plane;

namespace
{

double SignedTetVolume(
  const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& d)
{
  return glm::dot(b - a, glm::cross(c - a, d - a)) / 6.0;
}

Plane AxisPlane(int axis, double value)
{
  Plane plane;
  plane.Normal = glm::dvec3(0.0);
  plane.Normal[axis] = 1.0;
  plane.Offset = value;
  return plane;
}

glm::dvec3 RandomPoint(std::mt19937_64& random, double lo, double hi)
{
  std::uniform_real_distribution<double> uniform(lo, hi);
  return { uniform(random), uniform(random), uniform(random) };
}

} // namespace

TEST(ConvexClip, UnitCubeAndTetVolumes)
{
  EXPECT_NEAR(ConvexPolyhedron::Box({ 0, 0, 0 }, { 1, 1, 1 }).Volume(), 1.0, 1e-15);
  EXPECT_NEAR(ConvexPolyhedron::Box({ -1, 2, 0 }, { 1, 5, 0.5 }).Volume(), 3.0, 1e-14);
  const ConvexPolyhedron tet =
    ConvexPolyhedron::Tetrahedron({ 0, 0, 0 }, { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 });
  EXPECT_NEAR(tet.Volume(), 1.0 / 6.0, 1e-16);
  // Corner order (orientation) must not matter.
  const ConvexPolyhedron flipped =
    ConvexPolyhedron::Tetrahedron({ 0, 0, 0 }, { 0, 1, 0 }, { 1, 0, 0 }, { 0, 0, 1 });
  EXPECT_NEAR(flipped.Volume(), 1.0 / 6.0, 1e-16);
  // A flat tet has no volume.
  EXPECT_EQ(
    ConvexPolyhedron::Tetrahedron({ 0, 0, 0 }, { 1, 0, 0 }, { 0, 1, 0 }, { 1, 1, 0 }).Volume(),
    0.0);
}

TEST(ConvexClip, CornerTetCutByPlaneHasAnalyticVolume)
{
  // The corner tet x, y, z >= 0, x + y + z <= 1, cut by x + y + z <= s, is the same tet
  // scaled by s; cut by x <= a it loses the tip tet of edge 1 - a.
  const ConvexPolyhedron tet =
    ConvexPolyhedron::Tetrahedron({ 0, 0, 0 }, { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 });
  ConvexPolyhedron clipped;
  for (double s : { 0.1, 0.5, 0.9 })
  {
    Plane diagonal;
    diagonal.Normal = { 1, 1, 1 };
    diagonal.Offset = s;
    darksheet::ClipConvexPolyhedron(tet, diagonal, clipped);
    EXPECT_NEAR(clipped.Volume(), s * s * s / 6.0, 1e-16) << "s = " << s;

    darksheet::ClipConvexPolyhedron(tet, AxisPlane(0, s), clipped);
    const double tip = 1.0 - s;
    EXPECT_NEAR(clipped.Volume(), (1.0 - tip * tip * tip) / 6.0, 1e-16) << "s = " << s;
  }
  // Planes missing the tet keep it whole or remove it.
  darksheet::ClipConvexPolyhedron(tet, AxisPlane(0, 2.0), clipped);
  EXPECT_NEAR(clipped.Volume(), 1.0 / 6.0, 1e-16);
  darksheet::ClipConvexPolyhedron(tet, AxisPlane(0, -1.0), clipped);
  EXPECT_TRUE(clipped.IsEmpty());
  // A plane through a vertex and an edge (touching, not cutting) keeps the whole tet.
  darksheet::ClipConvexPolyhedron(tet, AxisPlane(0, 1.0), clipped);
  EXPECT_NEAR(clipped.Volume(), 1.0 / 6.0, 1e-16);
}

TEST(ConvexClip, PlaneThroughVertexSplitsAnalytically)
{
  // The plane x = y passes through the corners (0,0,0) and (0,0,1) and halves the tet.
  const ConvexPolyhedron tet =
    ConvexPolyhedron::Tetrahedron({ 0, 0, 0 }, { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 });
  Plane diagonal;
  diagonal.Normal = { 1, -1, 0 };
  diagonal.Offset = 0.0;
  ConvexPolyhedron below, above;
  darksheet::SplitConvexPolyhedron(tet, diagonal, below, above);
  EXPECT_NEAR(below.Volume(), 1.0 / 12.0, 1e-16);
  EXPECT_NEAR(above.Volume(), 1.0 / 12.0, 1e-16);
}

TEST(ConvexClip, HalvesSumToWhole)
{
  std::mt19937_64 random(7);
  ConvexPolyhedron below, above;
  for (int trial = 0; trial < 200; ++trial)
  {
    const glm::dvec3 a = RandomPoint(random, -1, 1), b = RandomPoint(random, -1, 1),
                     c = RandomPoint(random, -1, 1), d = RandomPoint(random, -1, 1);
    const ConvexPolyhedron tet = ConvexPolyhedron::Tetrahedron(a, b, c, d);
    const double whole = std::abs(SignedTetVolume(a, b, c, d));
    EXPECT_NEAR(tet.Volume(), whole, 1e-15);
    Plane plane;
    plane.Normal = RandomPoint(random, -1, 1);
    plane.Offset = std::uniform_real_distribution<double>(-0.3, 0.3)(random);
    darksheet::SplitConvexPolyhedron(tet, plane, below, above);
    EXPECT_NEAR(below.Volume() + above.Volume(), whole, 1e-14 * whole + 1e-17);

    // ClipConvexPolyhedron with the opposite plane gives the other half.
    Plane opposite;
    opposite.Normal = -plane.Normal;
    opposite.Offset = -plane.Offset;
    ConvexPolyhedron clipped;
    darksheet::ClipConvexPolyhedron(tet, opposite, clipped);
    EXPECT_NEAR(clipped.Volume(), above.Volume(), 1e-14 * whole + 1e-17);
  }
}

TEST(ConvexClip, BoxClippedBySlabs)
{
  // Repeated clipping: a cube cut by x <= 0.3 and y >= 0.25 leaves 0.3 * 0.75.
  const ConvexPolyhedron cube = ConvexPolyhedron::Box({ 0, 0, 0 }, { 1, 1, 1 });
  ConvexPolyhedron once, twice;
  darksheet::ClipConvexPolyhedron(cube, AxisPlane(0, 0.3), once);
  Plane lowerY;
  lowerY.Normal = { 0, -1, 0 };
  lowerY.Offset = -0.25;
  darksheet::ClipConvexPolyhedron(once, lowerY, twice);
  EXPECT_NEAR(twice.Volume(), 0.3 * 0.75, 1e-15);
  glm::dvec3 lo, hi;
  ASSERT_TRUE(twice.Bounds(lo, hi));
  EXPECT_NEAR(hi.x, 0.3, 1e-15);
  EXPECT_NEAR(lo.y, 0.25, 1e-15);
}

TEST(ConvexClip, PixelColumnsPartitionRandomTets)
{
  // Clipping each random tet by every column of a grid covering it (the four column planes
  // each time, independently) sums back to its volume.
  std::mt19937_64 random(42);
  std::uniform_real_distribution<double> cellSize(0.07, 0.5);
  ConvexPolyhedron a, b;
  for (int trial = 0; trial < 40; ++trial)
  {
    const glm::dvec3 p0 = RandomPoint(random, -1, 1), p1 = RandomPoint(random, -1, 1),
                     p2 = RandomPoint(random, -1, 1), p3 = RandomPoint(random, -1, 1);
    const ConvexPolyhedron tet = ConvexPolyhedron::Tetrahedron(p0, p1, p2, p3);
    const double whole = std::abs(SignedTetVolume(p0, p1, p2, p3));
    const double size = cellSize(random);
    // The grid starts below -1 and reaches past 1, so it covers every tet.
    const glm::dvec3 origin = RandomPoint(random, -0.05, 0.05) - glm::dvec3(1.1);
    const int cells = static_cast<int>(std::ceil(2.2 / size)) + 1;
    double sum = 0.0;
    for (int i = 0; i < cells; ++i)
    {
      for (int j = 0; j < cells; ++j)
      {
        const double x0 = origin.x + i * size, y0 = origin.y + j * size;
        Plane planes[4];
        planes[0] = AxisPlane(0, x0 + size);
        planes[1].Normal = { -1, 0, 0 };
        planes[1].Offset = -x0;
        planes[2] = AxisPlane(1, y0 + size);
        planes[3].Normal = { 0, -1, 0 };
        planes[3].Offset = -y0;
        a = tet;
        for (const Plane& plane : planes)
        {
          darksheet::ClipConvexPolyhedron(a, plane, b);
          std::swap(a, b);
        }
        sum += a.Volume();
      }
    }
    EXPECT_NEAR(sum, whole, 1e-12 * whole) << "trial " << trial;
  }
}
