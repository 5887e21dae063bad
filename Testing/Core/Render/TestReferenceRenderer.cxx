// Unit tests of the exact CPU reference renderer: analytic single-tet cases, multi-stream
// summation, mass conservation, perspective rays, compositing order, threading, and the
// settings the VTK mapper uses (region, ray ends, executor, cancellation).
#include "Core/Common/Error.h"
#include "Core/Render/Camera.h"
#include "Core/Render/Compositing.h"
#include "Core/Render/ConvexClip.h"
#include "Core/Render/ReferenceRenderer.h"
#include "Core/Render/TransferFunction.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

using namespace darksheet;

namespace
{

/// Owns a tet mesh and hands out a view of it.
struct TestMesh
{
  std::vector<float> Points;
  std::vector<std::uint32_t> Connectivity;
  std::vector<float> Density;

  void AddTet(const glm::dvec3 corners[4], double density)
  {
    for (int k = 0; k < 4; ++k)
    {
      this->Connectivity.push_back(static_cast<std::uint32_t>(this->Points.size() / 3));
      for (int axis = 0; axis < 3; ++axis)
      {
        this->Points.push_back(static_cast<float>(corners[k][axis]));
      }
    }
    this->Density.push_back(static_cast<float>(density));
  }

  /// Corner k of tet t, as the renderer sees it (float-rounded).
  glm::dvec3 Corner(std::size_t tet, int k) const
  {
    const std::size_t p = this->Connectivity[4 * tet + k];
    return { this->Points[3 * p], this->Points[3 * p + 1], this->Points[3 * p + 2] };
  }

  double Volume(std::size_t tet) const
  {
    const glm::dvec3 a = this->Corner(tet, 0);
    return std::abs(glm::dot(this->Corner(tet, 1) - a,
             glm::cross(this->Corner(tet, 2) - a, this->Corner(tet, 3) - a))) /
      6.0;
  }

  TetMeshView View() const
  {
    TetMeshView view;
    view.Points = this->Points.data();
    view.NumberOfPoints = this->Points.size() / 3;
    view.Connectivity32 = this->Connectivity.data();
    view.Density = this->Density.data();
    view.NumberOfTets = this->Density.size();
    return view;
  }
};

/// The corner tet x, y, z >= 0, x + y + z <= size, shifted by `offset`.
void AddCornerTet(TestMesh& mesh, double size, const glm::dvec3& offset, double density)
{
  const glm::dvec3 corners[4] = { offset, offset + glm::dvec3(size, 0, 0),
    offset + glm::dvec3(0, size, 0), offset + glm::dvec3(0, 0, size) };
  mesh.AddTet(corners, density);
}

TestMesh RandomMesh(int tetCount, unsigned seed, double tetSize = 0.08)
{
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> centre(0.1, 0.9);
  std::uniform_real_distribution<double> offset(-tetSize, tetSize);
  std::uniform_real_distribution<double> density(0.5, 2.0);
  TestMesh mesh;
  for (int t = 0; t < tetCount; ++t)
  {
    const glm::dvec3 c(centre(random), centre(random), centre(random));
    glm::dvec3 corners[4];
    for (glm::dvec3& corner : corners)
    {
      corner = c + glm::dvec3(offset(random), offset(random), offset(random));
    }
    mesh.AddTet(corners, density(random));
  }
  return mesh;
}

/// A transfer function with one colour and one opacity everywhere.
TransferFunction ConstantTransferFunction(const glm::vec3& color, float opacity, double unit)
{
  TransferFunction tf;
  tf.RangeMin = 0.0;
  tf.RangeMax = 10.0;
  tf.Scale = ScalarScale::Linear;
  tf.Colors = { color, color };
  tf.Opacities = { opacity, opacity };
  tf.ScalarOpacityUnitDistance = unit;
  return tf;
}

/// A parallel camera looking down -z with its single pixel centred on (x, y).
Camera DownCamera(double x, double y, double halfHeight)
{
  Camera camera;
  camera.Position = { x, y, 5.0 };
  camera.FocalPoint = { x, y, 0.0 };
  camera.ViewUp = { 0.0, 1.0, 0.0 };
  camera.Parallel = true;
  camera.ParallelScale = halfHeight;
  return camera;
}

ReferenceRenderSettings Settings(int width, int height, RenderMode mode, int threads = 2)
{
  ReferenceRenderSettings settings;
  settings.Width = width;
  settings.Height = height;
  settings.Mode = mode;
  settings.NumberOfThreads = threads;
  return settings;
}

double Sum(const std::vector<double>& values)
{
  double sum = 0.0;
  for (double value : values)
  {
    sum += value;
  }
  return sum;
}

/// Möller-Trumbore: parameter of the hit of the ray with triangle (a, b, c), or NaN.
double RayTriangle(const glm::dvec3& origin, const glm::dvec3& direction, const glm::dvec3& a,
  const glm::dvec3& b, const glm::dvec3& c)
{
  const glm::dvec3 e1 = b - a, e2 = c - a;
  const glm::dvec3 p = glm::cross(direction, e2);
  const double det = glm::dot(e1, p);
  if (std::abs(det) < 1e-300)
  {
    return std::nan("");
  }
  const glm::dvec3 s = origin - a;
  const double u = glm::dot(s, p) / det;
  const glm::dvec3 q = glm::cross(s, e1);
  const double v = glm::dot(direction, q) / det;
  if (u < 0.0 || v < 0.0 || u + v > 1.0)
  {
    return std::nan("");
  }
  return glm::dot(e2, q) / det;
}

/// Independent chord length of a ray (t >= 0) through a tet, from its face hits.
double IndependentChord(const glm::dvec3& origin, const glm::dvec3& direction,
  const glm::dvec3 corners[4], bool originInside)
{
  std::vector<double> hits;
  for (int face = 0; face < 4; ++face)
  {
    const double t = RayTriangle(
      origin, direction, corners[(face + 1) % 4], corners[(face + 2) % 4], corners[(face + 3) % 4]);
    if (!std::isnan(t) && t >= 0.0)
    {
      hits.push_back(t);
    }
  }
  if (originInside)
  {
    return hits.empty() ? 0.0 : *std::max_element(hits.begin(), hits.end());
  }
  if (hits.size() < 2)
  {
    return 0.0;
  }
  return *std::max_element(hits.begin(), hits.end()) - *std::min_element(hits.begin(), hits.end());
}

} // namespace

TEST(ReferenceRenderer, RayTetChordIsExact)
{
  const glm::dvec3 corners[4] = { { 0, 0, 0 }, { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } };
  Ray ray;
  ray.Origin = { 0.2, 0.3, 5.0 };
  ray.Direction = { 0.0, 0.0, -1.0 };
  double tIn = 0.0, tOut = 0.0;
  ASSERT_TRUE(IntersectRayTetrahedron(ray, corners, tIn, tOut));
  EXPECT_NEAR(tIn, 5.0 - 0.5, 1e-14);
  EXPECT_NEAR(tOut, 5.0, 1e-14);
  // Any corner order gives the same chord.
  const glm::dvec3 swapped[4] = { corners[0], corners[2], corners[1], corners[3] };
  ASSERT_TRUE(IntersectRayTetrahedron(ray, swapped, tIn, tOut));
  EXPECT_NEAR(tOut - tIn, 0.5, 1e-14);
  // A miss, a ray starting inside (t >= 0 only) and a flat tet.
  ray.Origin = { 0.8, 0.3, 5.0 };
  EXPECT_FALSE(IntersectRayTetrahedron(ray, corners, tIn, tOut));
  ray.Origin = { 0.2, 0.3, 0.1 };
  ASSERT_TRUE(IntersectRayTetrahedron(ray, corners, tIn, tOut));
  EXPECT_EQ(tIn, 0.0);
  EXPECT_NEAR(tOut, 0.1, 1e-15);
  const glm::dvec3 flat[4] = { { 0, 0, 0 }, { 1, 0, 0 }, { 0, 1, 0 }, { 1, 1, 0 } };
  EXPECT_FALSE(IntersectRayTetrahedron(ray, flat, tIn, tOut));
}

TEST(ReferenceRenderer, PixelRaysFollowVtkCamera)
{
  Camera camera;
  camera.Position = { 0, 0, 10 };
  camera.FocalPoint = { 0, 0, 0 };
  camera.ViewUp = { 0, 1, 0.3 }; // not orthogonal: must be orthogonalised
  camera.ViewAngleDegrees = 90.0;
  // Width 4, height 2: pixel (3, 1) centre is at ndc (0.75, 0.5), tan(45) = 1, aspect 2.
  const Ray ray = GeneratePixelRay(camera, 4, 2, 3, 1);
  EXPECT_NEAR(glm::length(ray.Direction), 1.0, 1e-15);
  const glm::dvec3 expected = glm::normalize(glm::dvec3(1.5, 0.5, -1.0));
  EXPECT_NEAR(glm::distance(ray.Direction, expected), 0.0, 1e-15);
  EXPECT_EQ(ray.Origin, camera.Position);

  camera.Parallel = true;
  camera.ParallelScale = 2.0; // half height 2, half width 4
  const Ray parallel = GeneratePixelRay(camera, 4, 2, 0, 0);
  EXPECT_NEAR(glm::distance(parallel.Origin, glm::dvec3(-3.0, -1.0, 10.0)), 0.0, 1e-14);
  EXPECT_NEAR(glm::distance(parallel.Direction, glm::dvec3(0, 0, -1)), 0.0, 1e-15);
}

TEST(ReferenceRenderer, SingleTetAnalytic)
{
  TestMesh mesh;
  const double rho = 3.0;
  AddCornerTet(mesh, 1.0, glm::dvec3(0.0), rho);
  const double chord = 0.5; // 1 - x - y at (0.2, 0.3)
  const Camera camera = DownCamera(0.2, 0.3, 0.01);
  const float opacity = 0.4f;
  const double unit = 0.7;
  const glm::vec3 color(1.0f, 0.5f, 0.25f);
  const TransferFunction tf = ConstantTransferFunction(color, opacity, unit);

  const ReferenceImage ea =
    RenderReferenceExact(mesh.View(), camera, tf, Settings(1, 1, RenderMode::EmissionAbsorption));
  const double alpha = 1.0 - std::pow(1.0 - static_cast<double>(opacity), chord / unit);
  EXPECT_NEAR(ea.RGBA[0].w, alpha, 1e-14);
  EXPECT_NEAR(ea.RGBA[0].x, alpha * color.x, 1e-14);
  EXPECT_NEAR(ea.RGBA[0].y, alpha * color.y, 1e-14);
  EXPECT_NEAR(ea.RGBA[0].z, alpha * color.z, 1e-14);
  EXPECT_NEAR(ea.ColumnDensity[0], rho * chord, 1e-13);

  // The pixel's column average of rho (1 - x - y) is its centre value (linear integrand).
  const ReferenceImage column =
    RenderReferenceExact(mesh.View(), camera, tf, Settings(1, 1, RenderMode::ColumnDensity));
  EXPECT_NEAR(column.ColumnDensity[0], rho * chord, 1e-12);
  EXPECT_EQ(column.RGBA[0], glm::dvec4(0.0));

  Camera perspective = camera;
  perspective.Parallel = false;
  perspective.ViewAngleDegrees = 1.0;
  const ReferenceImage ray =
    RenderReferenceExact(mesh.View(), perspective, tf, Settings(1, 1, RenderMode::ColumnDensity));
  EXPECT_NEAR(ray.ColumnDensity[0], rho * chord, 1e-13);

  // The float Image carries the same values.
  const Image image =
    RenderReference(mesh.View(), camera, tf, Settings(1, 1, RenderMode::EmissionAbsorption));
  EXPECT_NEAR(image.RGBA[0].w, alpha, 1e-6);
  EXPECT_NEAR(image.ColumnDensity[0], rho * chord, 1e-6);
}

TEST(ReferenceRenderer, TransferFunctionLookupInterpolatesAndClamps)
{
  TransferFunction tf;
  tf.RangeMin = 0.0;
  tf.RangeMax = 2.0;
  tf.Scale = ScalarScale::Log10;
  tf.Colors = { { 0, 0, 0 }, { 1, 0, 0 }, { 1, 1, 1 } };
  tf.Opacities = { 0.0f, 1.0f };
  glm::dvec3 color;
  double opacity = 0.0;
  LookupTransferFunction(tf, std::pow(10.0, 0.5), color, opacity); // s = 0.5
  EXPECT_NEAR(color.x, 0.5, 1e-14);
  EXPECT_NEAR(opacity, 0.25, 1e-14);
  LookupTransferFunction(tf, 1e-3, color, opacity); // below range: first entry
  EXPECT_EQ(color, glm::dvec3(0.0));
  EXPECT_EQ(opacity, 0.0);
  LookupTransferFunction(tf, 1e5, color, opacity); // above range: last entry
  EXPECT_EQ(color, glm::dvec3(1.0));
  EXPECT_EQ(opacity, 1.0);
}

TEST(ReferenceRenderer, OverlapUsesSummedDensity)
{
  // Two copies of a tet, one shifted down by 0.25. Each alone has rho = 1, where the opacity
  // is zero; only the overlap (rho = 2) is visible. Compositing the tets one by one would
  // give a fully transparent pixel.
  TestMesh mesh;
  AddCornerTet(mesh, 1.0, glm::dvec3(0.0), 1.0);
  AddCornerTet(mesh, 1.0, glm::dvec3(0.0, 0.0, -0.25), 1.0);
  TransferFunction tf;
  tf.RangeMin = 0.0;
  tf.RangeMax = 2.0;
  tf.Scale = ScalarScale::Linear;
  tf.Colors = { { 1, 0, 0 }, { 1, 0, 0 }, { 0, 1, 0 } };
  tf.Opacities = { 0.0f, 0.0f, 0.5f };
  tf.ScalarOpacityUnitDistance = 0.1;
  const ReferenceImage image = RenderReferenceExact(
    mesh.View(), DownCamera(0.125, 0.25, 0.01), tf, Settings(1, 1, RenderMode::EmissionAbsorption));
  // At (0.125, 0.25) (float-exact values): tet A spans z in [0, 0.625], tet B in
  // [-0.25, 0.375]: the overlap is 0.375 long.
  const double alpha = 1.0 - std::pow(0.5, 0.375 / 0.1);
  EXPECT_NEAR(image.RGBA[0].w, alpha, 1e-13);
  EXPECT_NEAR(image.RGBA[0].y, alpha, 1e-13); // green: the colour of rho = 2
  EXPECT_NEAR(image.RGBA[0].x, 0.0, 1e-15);
  EXPECT_NEAR(image.ColumnDensity[0], 1.25, 1e-13);

  // The same through CompositeEvents directly, events in any order.
  std::vector<DensityEvent> events = { { 0.625, -1.0 }, { -0.25, 1.0 }, { 0.375, -1.0 },
    { 0.0, 1.0 } };
  const glm::dvec4 rgba = CompositeEvents(events, tf);
  EXPECT_NEAR(rgba.w, alpha, 1e-13);
}

TEST(ReferenceRenderer, EmptyGapsStayEmpty)
{
  // 0.1 + 0.2 - 0.2 - 0.1 leaves a 3e-17 residue in a plain running sum; with an opacity
  // table that is opaque at tiny densities, that residue would paint the gap [1, 2].
  TransferFunction tf = ConstantTransferFunction({ 1, 1, 1 }, 0.0f, 1.0);
  tf.RangeMax = 0.1;
  tf.Opacities = { 1.0f, 0.0f }; // transparent for rho >= 0.1
  std::vector<DensityEvent> events = { { 0.0, 0.1 }, { 1.0, -0.1 }, { 0.0, 0.2 }, { 1.0, -0.2 },
    { 2.0, 0.15 }, { 3.0, -0.15 } };
  const glm::dvec4 rgba = CompositeEvents(events, tf);
  EXPECT_EQ(rgba.w, 0.0);
}

TEST(ReferenceRenderer, RayInSharedFaceCountsOnce)
{
  // The 6 Kuhn tets of the unit cube; the ray at (0.5, 0.5) lies exactly in their shared
  // faces x = y: the cube is 1 thick there, neither 2 (both neighbours) nor 0 (neither).
  static const int kuhn[6][3] = { { 0, 1, 2 }, { 0, 2, 1 }, { 1, 0, 2 }, { 1, 2, 0 }, { 2, 0, 1 },
    { 2, 1, 0 } };
  TestMesh mesh;
  for (const auto& order : kuhn)
  {
    glm::dvec3 corners[4];
    corners[0] = glm::dvec3(0.0);
    for (int k = 0; k < 3; ++k)
    {
      corners[k + 1] = corners[k];
      corners[k + 1][order[k]] = 1.0;
    }
    mesh.AddTet(corners, 1.0);
  }
  const TransferFunction tf = ConstantTransferFunction({ 1, 1, 1 }, 0.5f, 1.0);
  const ReferenceImage image = RenderReferenceExact(
    mesh.View(), DownCamera(0.5, 0.5, 0.5), tf, Settings(1, 1, RenderMode::EmissionAbsorption));
  EXPECT_NEAR(image.ColumnDensity[0], 1.0, 1e-14);
  EXPECT_NEAR(image.RGBA[0].w, 0.5, 1e-14);
  // The ray along the cube's edge x = y = 0 lies in boundary faces only; the tie-break
  // (a shift towards -x) puts it outside, consistently.
  const ReferenceImage edge = RenderReferenceExact(
    mesh.View(), DownCamera(0.0, 0.0, 0.5), tf, Settings(1, 1, RenderMode::EmissionAbsorption));
  EXPECT_EQ(edge.ColumnDensity[0], 0.0);
  // And the one along x = 1, y = 0.5 (a boundary face with outward normal +x) inside.
  const ReferenceImage side = RenderReferenceExact(
    mesh.View(), DownCamera(1.0, 0.5, 0.5), tf, Settings(1, 1, RenderMode::EmissionAbsorption));
  EXPECT_NEAR(side.ColumnDensity[0], 1.0, 1e-14);
}

TEST(ReferenceRenderer, FrontToBackOrder)
{
  // Two opaque tets at different depths, colour keyed on density: the nearer one wins.
  TestMesh mesh;
  AddCornerTet(mesh, 1.0, glm::dvec3(0.0, 0.0, 2.0), 1.0);  // near a camera at +z: red
  AddCornerTet(mesh, 1.0, glm::dvec3(0.0, 0.0, 0.0), 10.0); // further: blue
  TransferFunction tf;
  tf.RangeMin = 0.0;
  tf.RangeMax = 10.0;
  tf.Scale = ScalarScale::Linear;
  tf.Colors.assign(11, glm::vec3(0, 1, 0));
  tf.Colors[1] = { 1, 0, 0 };
  tf.Colors[10] = { 0, 0, 1 };
  tf.Opacities.assign(11, 1.0f);
  const auto settings = Settings(1, 1, RenderMode::EmissionAbsorption);
  Camera camera = DownCamera(0.2, 0.2, 0.01);
  ReferenceImage image = RenderReferenceExact(mesh.View(), camera, tf, settings);
  EXPECT_EQ(image.RGBA[0], glm::dvec4(1, 0, 0, 1));
  // Seen from below, the other one is in front.
  camera.Position.z = -5.0;
  image = RenderReferenceExact(mesh.View(), camera, tf, settings);
  EXPECT_EQ(image.RGBA[0], glm::dvec4(0, 0, 1, 1));
  // And the camera plane clips: from between them only the blue one is ahead.
  camera.Position.z = 1.5;
  image = RenderReferenceExact(mesh.View(), camera, tf, settings);
  EXPECT_EQ(image.RGBA[0], glm::dvec4(0, 0, 1, 1));
}

namespace
{

/// A parallel camera looking along a skew direction at the unit box's centre.
Camera SkewCamera(double parallelScale, const glm::dvec3& focus)
{
  Camera camera;
  const glm::dvec3 direction = glm::normalize(glm::dvec3(0.6, -0.45, -0.66));
  camera.FocalPoint = focus;
  camera.Position = focus - 4.0 * direction;
  camera.ViewUp = { 0.2, 1.0, 0.1 };
  camera.Parallel = true;
  camera.ParallelScale = parallelScale;
  return camera;
}

} // namespace

TEST(ReferenceRenderer, ColumnDensityConservesMass)
{
  const TestMesh mesh = RandomMesh(2000, 11);
  double mass = 0.0;
  for (std::size_t t = 0; t < mesh.Density.size(); ++t)
  {
    mass += mesh.Density[t] * mesh.Volume(t);
  }
  const int width = 37, height = 23;
  const Camera camera = SkewCamera(1.0, glm::dvec3(0.5));
  const ReferenceImage image = RenderReferenceExact(
    mesh.View(), camera, TransferFunction(), Settings(width, height, RenderMode::ColumnDensity));
  const double pixel = 2.0 * camera.ParallelScale / height;
  EXPECT_NEAR(Sum(image.ColumnDensity) * pixel * pixel, mass, 1e-9 * mass);
}

TEST(ReferenceRenderer, ColumnDensityPartialViewMatchesClippedMass)
{
  const TestMesh mesh = RandomMesh(2000, 12);
  const int width = 29, height = 41;
  const Camera camera = SkewCamera(0.23, glm::dvec3(0.45, 0.6, 0.5));
  const ReferenceImage image = RenderReferenceExact(
    mesh.View(), camera, TransferFunction(), Settings(width, height, RenderMode::ColumnDensity));
  const double pixel = 2.0 * camera.ParallelScale / height;

  // Independently: clip each tet, in world coordinates, by the four planes of the view.
  const glm::dvec3 forward = glm::normalize(camera.FocalPoint - camera.Position);
  const glm::dvec3 right = glm::normalize(glm::cross(forward, camera.ViewUp));
  const glm::dvec3 up = glm::cross(right, forward);
  const double halfHeight = camera.ParallelScale;
  const double halfWidth = halfHeight * width / height;
  const Plane planes[4] = { { right, glm::dot(right, camera.Position) + halfWidth },
    { -right, -glm::dot(right, camera.Position) + halfWidth },
    { up, glm::dot(up, camera.Position) + halfHeight },
    { -up, -glm::dot(up, camera.Position) + halfHeight } };
  double expected = 0.0;
  double total = 0.0;
  ConvexPolyhedron a, b;
  for (std::size_t t = 0; t < mesh.Density.size(); ++t)
  {
    a = ConvexPolyhedron::Tetrahedron(
      mesh.Corner(t, 0), mesh.Corner(t, 1), mesh.Corner(t, 2), mesh.Corner(t, 3));
    for (const Plane& plane : planes)
    {
      ClipConvexPolyhedron(a, plane, b);
      std::swap(a, b);
    }
    expected += mesh.Density[t] * a.Volume();
    total += mesh.Density[t] * mesh.Volume(t);
  }
  ASSERT_GT(expected, 0.05 * total); // the view really cuts through the mesh
  ASSERT_LT(expected, 0.5 * total);
  EXPECT_NEAR(Sum(image.ColumnDensity) * pixel * pixel, expected, 1e-9 * expected);
}

TEST(ReferenceRenderer, ColumnDensityPerPixelMatchesClippedColumns)
{
  // Every pixel against an independent 3D clip of every tet by that pixel's column and the
  // camera plane, which here cuts through the mesh (so some tets straddle it).
  const TestMesh mesh = RandomMesh(60, 21, 0.2);
  const int width = 13, height = 9;
  Camera camera = SkewCamera(0.35, glm::dvec3(0.5));
  const glm::dvec3 forward = glm::normalize(camera.FocalPoint - camera.Position);
  camera.Position = glm::dvec3(0.5) - 0.05 * forward;
  const ReferenceImage image = RenderReferenceExact(
    mesh.View(), camera, TransferFunction(), Settings(width, height, RenderMode::ColumnDensity));

  const glm::dvec3 right = glm::normalize(glm::cross(forward, camera.ViewUp));
  const glm::dvec3 up = glm::cross(right, forward);
  const double pixel = 2.0 * camera.ParallelScale / height;
  const double left = -0.5 * width * pixel, bottom = -camera.ParallelScale;
  const double eyeRight = glm::dot(right, camera.Position);
  const double eyeUp = glm::dot(up, camera.Position);
  double largest = 0.0;
  int straddling = 0;
  for (std::size_t t = 0; t < mesh.Density.size(); ++t)
  {
    bool behind = false, ahead = false;
    for (int k = 0; k < 4; ++k)
    {
      const double w = glm::dot(forward, mesh.Corner(t, k) - camera.Position);
      behind = behind || w < 0.0;
      ahead = ahead || w > 0.0;
    }
    straddling += behind && ahead;
  }
  ASSERT_GT(straddling, 3);
  ConvexPolyhedron a, b;
  for (int py = 0; py < height; ++py)
  {
    for (int px = 0; px < width; ++px)
    {
      const double u0 = eyeRight + left + px * pixel, v0 = eyeUp + bottom + py * pixel;
      const Plane planes[5] = { { right, u0 + pixel }, { -right, -u0 }, { up, v0 + pixel },
        { -up, -v0 }, { -forward, -glm::dot(forward, camera.Position) } };
      double mass = 0.0;
      for (std::size_t t = 0; t < mesh.Density.size(); ++t)
      {
        a = ConvexPolyhedron::Tetrahedron(
          mesh.Corner(t, 0), mesh.Corner(t, 1), mesh.Corner(t, 2), mesh.Corner(t, 3));
        for (const Plane& plane : planes)
        {
          ClipConvexPolyhedron(a, plane, b);
          std::swap(a, b);
        }
        mass += mesh.Density[t] * a.Volume();
      }
      const double expected = mass / (pixel * pixel);
      largest = std::max(largest, expected);
      EXPECT_NEAR(image.ColumnDensity[py * width + px], expected, 1e-11 * (1.0 + expected))
        << "pixel " << px << ", " << py;
    }
  }
  EXPECT_GT(largest, 0.1); // the view really holds mass
}

TEST(ReferenceRenderer, PerspectiveMatchesIndependentRays)
{
  TestMesh mesh;
  const glm::dvec3 corners[4] = { { -0.4, -0.3, 0.1 }, { 0.5, -0.2, -0.3 }, { 0.1, 0.6, 0.2 },
    { 0.0, 0.05, 0.7 } };
  const double rho = 2.5;
  mesh.AddTet(corners, rho);
  Camera camera;
  camera.Position = { 0.3, 0.2, 4.0 };
  camera.FocalPoint = { 0.05, 0.0, 0.1 };
  camera.ViewUp = { 0.1, 1.0, 0.0 };
  camera.ViewAngleDegrees = 22.0;
  const int width = 24, height = 18;
  const ReferenceImage image = RenderReferenceExact(
    mesh.View(), camera, TransferFunction(), Settings(width, height, RenderMode::ColumnDensity));

  const glm::dvec3 forward = glm::normalize(camera.FocalPoint - camera.Position);
  const glm::dvec3 right = glm::normalize(glm::cross(forward, camera.ViewUp));
  const glm::dvec3 up = glm::cross(right, forward);
  const double tanHalf = std::tan(11.0 * 3.14159265358979323846 / 180.0);
  glm::dvec3 stored[4];
  for (int k = 0; k < 4; ++k)
  {
    stored[k] = mesh.Corner(0, k);
  }
  int covered = 0;
  for (int py = 0; py < height; ++py)
  {
    for (int px = 0; px < width; ++px)
    {
      const double a = (2.0 * (px + 0.5) / width - 1.0) * tanHalf * width / height;
      const double b = (2.0 * (py + 0.5) / height - 1.0) * tanHalf;
      const glm::dvec3 direction = glm::normalize(forward + a * right + b * up);
      const double chord = IndependentChord(camera.Position, direction, stored, false);
      covered += chord > 0.0;
      EXPECT_NEAR(image.ColumnDensity[py * width + px], rho * chord, 1e-11)
        << "pixel " << px << ", " << py;
    }
  }
  EXPECT_GT(covered, 20);
}

TEST(ReferenceRenderer, PerspectiveEyeInsideTet)
{
  // The tet straddles the eye plane; its projection is unbounded, rays start at t = 0.
  TestMesh mesh;
  const glm::dvec3 corners[4] = { { -3, -3, -3 }, { 4, -2, -3 }, { 0, 4, -2 }, { 0, 0, 5 } };
  mesh.AddTet(corners, 1.0);
  Camera camera;
  camera.Position = { 0.1, 0.2, 0.3 };
  camera.FocalPoint = { 0.5, -0.1, -2.0 };
  camera.ViewAngleDegrees = 60.0;
  const int width = 8, height = 6;
  const ReferenceImage image = RenderReferenceExact(
    mesh.View(), camera, TransferFunction(), Settings(width, height, RenderMode::ColumnDensity));
  glm::dvec3 stored[4];
  for (int k = 0; k < 4; ++k)
  {
    stored[k] = mesh.Corner(0, k);
  }
  for (int py = 0; py < height; ++py)
  {
    for (int px = 0; px < width; ++px)
    {
      const Ray ray = GeneratePixelRay(camera, width, height, px, py);
      const double chord = IndependentChord(ray.Origin, ray.Direction, stored, true);
      ASSERT_GT(chord, 0.0);
      EXPECT_NEAR(image.ColumnDensity[py * width + px], chord, 1e-12);
    }
  }
}

TEST(ReferenceRenderer, SymmetricSceneGivesSymmetricImage)
{
  // Mirror-symmetric in x, camera on the mirror plane: the image is mirror-symmetric.
  TestMesh mesh;
  const glm::dvec3 first[4] = { { -1, 0, 0 }, { 1, 0, 0 }, { 0, 1, 0.3 }, { 0, -0.5, -0.7 } };
  const glm::dvec3 second[4] = { { -0.5, 0.2, 0.2 }, { 0.5, 0.2, 0.2 }, { 0, 0.6, 0.9 },
    { 0, -0.3, -0.1 } };
  mesh.AddTet(first, 1.0);
  mesh.AddTet(second, 4.0);
  Camera camera;
  camera.Position = { 0.0, 0.1, 5.0 };
  camera.FocalPoint = { 0.0, 0.1, 0.0 };
  camera.ViewAngleDegrees = 30.0;
  TransferFunction tf;
  tf.RangeMin = 0.0;
  tf.RangeMax = 1.0;
  tf.Colors = { { 0, 0, 1 }, { 1, 1, 0 } };
  tf.Opacities = { 0.1f, 0.9f };
  tf.ScalarOpacityUnitDistance = 0.5;
  const int width = 32, height = 20;
  for (bool parallel : { false, true })
  {
    camera.Parallel = parallel;
    camera.ParallelScale = 1.3;
    const ReferenceImage image = RenderReferenceExact(
      mesh.View(), camera, tf, Settings(width, height, RenderMode::EmissionAbsorption));
    double maxAlpha = 0.0;
    for (int py = 0; py < height; ++py)
    {
      for (int px = 0; px < width / 2; ++px)
      {
        const int left = py * width + px;
        const int right = py * width + (width - 1 - px);
        maxAlpha = std::max(maxAlpha, image.RGBA[left].w);
        for (int c = 0; c < 4; ++c)
        {
          EXPECT_NEAR(image.RGBA[left][c], image.RGBA[right][c], 1e-12);
        }
        EXPECT_NEAR(image.ColumnDensity[left], image.ColumnDensity[right], 1e-12);
      }
    }
    EXPECT_GT(maxAlpha, 0.2); // the scene is really in view
  }
}

TEST(ReferenceRenderer, ThreadCountDoesNotChangeBits)
{
  const TestMesh mesh = RandomMesh(3000, 5, 0.15);
  TransferFunction tf;
  tf.RangeMin = -0.5;
  tf.RangeMax = 1.0;
  tf.Colors = { { 0, 0, 1 }, { 1, 0, 0 }, { 1, 1, 1 } };
  tf.Opacities = { 0.0f, 0.3f, 0.8f };
  tf.ScalarOpacityUnitDistance = 0.1;
  for (bool parallel : { true, false })
  {
    Camera camera = SkewCamera(0.8, glm::dvec3(0.5));
    camera.Parallel = parallel;
    camera.ViewAngleDegrees = 25.0;
    for (RenderMode mode : { RenderMode::EmissionAbsorption, RenderMode::ColumnDensity })
    {
      const ReferenceImage one =
        RenderReferenceExact(mesh.View(), camera, tf, Settings(70, 45, mode, 1));
      const ReferenceImage many =
        RenderReferenceExact(mesh.View(), camera, tf, Settings(70, 45, mode, 5));
      ASSERT_EQ(one.ColumnDensity.size(), many.ColumnDensity.size());
      EXPECT_EQ(0,
        std::memcmp(one.ColumnDensity.data(), many.ColumnDensity.data(),
          one.ColumnDensity.size() * sizeof(double)));
      EXPECT_EQ(
        0, std::memcmp(one.RGBA.data(), many.RGBA.data(), one.RGBA.size() * sizeof(glm::dvec4)));
      EXPECT_GT(Sum(one.ColumnDensity), 0.0);
    }
  }
}

TEST(ReferenceRenderer, ProgressIsMonotonicAndEndsAtOne)
{
  const TestMesh mesh = RandomMesh(500, 3);
  auto settings = Settings(100, 60, RenderMode::ColumnDensity, 3);
  std::vector<double> reported;
  settings.Progress = [&](double fraction) { reported.push_back(fraction); };
  RenderReferenceExact(mesh.View(), SkewCamera(0.8, glm::dvec3(0.5)), TransferFunction(), settings);
  ASSERT_GE(reported.size(), 2u);
  EXPECT_EQ(reported.back(), 1.0);
  for (std::size_t i = 1; i < reported.size(); ++i)
  {
    EXPECT_LE(reported[i - 1], reported[i]);
  }
}

TEST(ReferenceRenderer, BadSettingsThrow)
{
  TestMesh mesh;
  AddCornerTet(mesh, 1.0, glm::dvec3(0.0), 1.0);
  const TransferFunction tf = ConstantTransferFunction({ 1, 1, 1 }, 0.5f, 1.0);
  const Camera camera = DownCamera(0.2, 0.2, 1.0);
  const auto ea = Settings(4, 4, RenderMode::EmissionAbsorption);
  EXPECT_THROW(RenderReference(mesh.View(), camera, tf, Settings(0, 4, ea.Mode)), Error);
  EXPECT_THROW(RenderReference(mesh.View(), camera, tf, Settings(4, -1, ea.Mode)), Error);

  Camera degenerate = camera;
  degenerate.FocalPoint = degenerate.Position;
  EXPECT_THROW(RenderReference(mesh.View(), degenerate, tf, ea), Error);
  degenerate = camera;
  degenerate.ViewUp = { 0, 0, 2 }; // parallel to the view direction
  EXPECT_THROW(RenderReference(mesh.View(), degenerate, tf, ea), Error);
  degenerate = camera;
  degenerate.ParallelScale = 0.0;
  EXPECT_THROW(RenderReference(mesh.View(), degenerate, tf, ea), Error);
  degenerate = camera;
  degenerate.Parallel = false;
  degenerate.ViewAngleDegrees = 180.0;
  EXPECT_THROW(RenderReference(mesh.View(), degenerate, tf, ea), Error);

  TransferFunction shortTf = tf;
  shortTf.Opacities = { 0.5f };
  EXPECT_THROW(RenderReference(mesh.View(), camera, shortTf, ea), Error);
  TransferFunction badRange = tf;
  badRange.RangeMax = badRange.RangeMin;
  EXPECT_THROW(RenderReference(mesh.View(), camera, badRange, ea), Error);

  TestMesh broken = mesh;
  broken.Connectivity[2] = 99;
  EXPECT_THROW(RenderReference(broken.View(), camera, tf, ea), Error);
  EXPECT_THROW(RenderReference(mesh.View(), camera, tf, Settings(4, 4, ea.Mode, -2)), Error);
}

// ---- Settings the VTK mapper uses: region, ray ends, executor, cancellation. ----

namespace
{

/// A transfer function whose opacity and colour vary with the density (so compositing
/// order and interval lengths all show in the result).
TransferFunction VaryingTransferFunction()
{
  TransferFunction tf;
  tf.RangeMin = -0.5;
  tf.RangeMax = 1.0;
  tf.Colors = { { 0, 0, 1 }, { 1, 0, 0 }, { 1, 1, 1 } };
  tf.Opacities = { 0.0f, 0.3f, 0.8f };
  tf.ScalarOpacityUnitDistance = 0.1;
  return tf;
}

/// The four views the renderer handles differently: ray casting (emission-absorption,
/// parallel or perspective; perspective column density) and parallel column clipping.
struct ViewKind
{
  RenderMode Mode;
  bool Parallel;
};
const ViewKind AllViews[] = { { RenderMode::EmissionAbsorption, true },
  { RenderMode::EmissionAbsorption, false }, { RenderMode::ColumnDensity, true },
  { RenderMode::ColumnDensity, false } };

Camera ViewCamera(const ViewKind& view)
{
  Camera camera = SkewCamera(0.8, glm::dvec3(0.5));
  camera.Parallel = view.Parallel;
  camera.ViewAngleDegrees = 25.0;
  return camera;
}

std::string Describe(const ViewKind& view)
{
  return std::string(view.Mode == RenderMode::EmissionAbsorption ? "EA" : "column") +
    (view.Parallel ? " parallel" : " perspective");
}

/// Pixel (px, py) of `whole` equals pixel (px - x0, py - y0) of `part`, bit for bit.
void ExpectSamePixels(
  const ReferenceImage& whole, const ReferenceImage& part, int x0, int y0, const std::string& what)
{
  for (int py = 0; py < part.Height; ++py)
  {
    for (int px = 0; px < part.Width; ++px)
    {
      const std::size_t w = static_cast<std::size_t>(py + y0) * whole.Width + (px + x0);
      const std::size_t p = static_cast<std::size_t>(py) * part.Width + px;
      ASSERT_EQ(0, std::memcmp(&whole.RGBA[w], &part.RGBA[p], sizeof(glm::dvec4)))
        << what << ": pixel " << px + x0 << ", " << py + y0;
      ASSERT_EQ(0, std::memcmp(&whole.ColumnDensity[w], &part.ColumnDensity[p], sizeof(double)))
        << what << ": pixel " << px + x0 << ", " << py + y0;
    }
  }
}

bool SameBits(const ReferenceImage& a, const ReferenceImage& b)
{
  return a.Width == b.Width && a.Height == b.Height &&
    std::memcmp(a.RGBA.data(), b.RGBA.data(), a.RGBA.size() * sizeof(glm::dvec4)) == 0 &&
    std::memcmp(
      a.ColumnDensity.data(), b.ColumnDensity.data(), a.ColumnDensity.size() * sizeof(double)) == 0;
}

} // namespace

TEST(ReferenceRenderer, RegionIsBitIdenticalToTheWholeImage)
{
  // Regions that start and end inside tiles, span several tiles, or are one pixel; tets
  // larger than a pixel straddle the region's edges.
  const TestMesh mesh = RandomMesh(3000, 7, 0.15);
  const TransferFunction tf = VaryingTransferFunction();
  const int width = 83, height = 61;
  struct Region
  {
    int X, Y, Width, Height;
  };
  const Region regions[] = { { 13, 7, 41, 37 }, { 0, 0, 83, 61 }, { 40, 30, 1, 1 },
    { 33, 0, 50, 61 }, { 0, 47, 17, 14 } };
  for (const ViewKind& view : AllViews)
  {
    const Camera camera = ViewCamera(view);
    const ReferenceImage whole =
      RenderReferenceExact(mesh.View(), camera, tf, Settings(width, height, view.Mode));
    EXPECT_GT(Sum(whole.ColumnDensity), 0.0);
    for (const Region& region : regions)
    {
      auto settings = Settings(width, height, view.Mode);
      settings.RegionX = region.X;
      settings.RegionY = region.Y;
      settings.RegionWidth = region.Width;
      settings.RegionHeight = region.Height;
      const ReferenceImage part = RenderReferenceExact(mesh.View(), camera, tf, settings);
      ASSERT_EQ(part.Width, region.Width);
      ASSERT_EQ(part.Height, region.Height);
      ASSERT_EQ(part.ColumnDensity.size(), static_cast<std::size_t>(region.Width) * region.Height);
      ExpectSamePixels(whole, part, region.X, region.Y, Describe(view));
    }
  }
}

TEST(ReferenceRenderer, RayEndBeyondEveryTetGivesTheUnboundedImage)
{
  const TestMesh mesh = RandomMesh(2000, 8, 0.15);
  const TransferFunction tf = VaryingTransferFunction();
  const int width = 47, height = 33;
  for (const ViewKind& view : AllViews)
  {
    const Camera camera = ViewCamera(view);
    const ReferenceImage unbounded =
      RenderReferenceExact(mesh.View(), camera, tf, Settings(width, height, view.Mode));
    for (float end : { 1e30f, std::numeric_limits<float>::infinity() })
    {
      auto settings = Settings(width, height, view.Mode);
      settings.RayEnd.assign(static_cast<std::size_t>(width) * height, end);
      EXPECT_TRUE(SameBits(unbounded, RenderReferenceExact(mesh.View(), camera, tf, settings)))
        << Describe(view) << ", end " << end;
    }
  }
}

TEST(ReferenceRenderer, RayEndCutsTheRays)
{
  // Per pixel a different end: every ray's integral and events against an independent
  // chord clip, with ends before, inside and behind the mesh.
  const TestMesh mesh = RandomMesh(400, 9, 0.25);
  const TransferFunction tf = VaryingTransferFunction();
  const int width = 21, height = 17;
  for (bool parallel : { true, false })
  {
    const Camera camera = ViewCamera({ RenderMode::EmissionAbsorption, parallel });
    auto settings = Settings(width, height, RenderMode::EmissionAbsorption);
    std::mt19937_64 random(3);
    std::uniform_real_distribution<float> depth(3.6f, 4.4f); // through the mesh, ~4 away
    settings.RayEnd.resize(static_cast<std::size_t>(width) * height);
    for (float& end : settings.RayEnd)
    {
      end = depth(random);
    }
    settings.RayEnd[0] = 0.0f;
    std::vector<double> lastEvent(settings.RayEnd.size(), -1.0);
    settings.PixelEvents = [&](int px, int py, const std::vector<DensityEvent>& events)
    {
      for (const DensityEvent& event : events)
      {
        lastEvent[py * width + px] = std::max(lastEvent[py * width + px], event.T);
      }
    };
    const ReferenceImage image = RenderReferenceExact(mesh.View(), camera, tf, settings);
    int cut = 0;
    for (int py = 0; py < height; ++py)
    {
      for (int px = 0; px < width; ++px)
      {
        const std::size_t pixel = static_cast<std::size_t>(py) * width + px;
        const double end = settings.RayEnd[pixel];
        const Ray ray = GeneratePixelRay(camera, width, height, px, py);
        double expected = 0.0;
        for (std::size_t t = 0; t < mesh.Density.size(); ++t)
        {
          glm::dvec3 corners[4];
          for (int k = 0; k < 4; ++k)
          {
            corners[k] = mesh.Corner(t, k);
          }
          double tIn = 0.0, tOut = 0.0;
          if (IntersectRayTetrahedron(ray, corners, tIn, tOut))
          {
            cut += tIn < end && tOut > end;
            expected += mesh.Density[t] * std::max(0.0, std::min(tOut, end) - tIn);
          }
        }
        EXPECT_NEAR(image.ColumnDensity[pixel], expected, 1e-9 * (1.0 + expected))
          << "pixel " << px << ", " << py << (parallel ? " parallel" : " perspective");
        EXPECT_LE(lastEvent[pixel], end);
      }
    }
    EXPECT_GT(cut, 40); // many chords really cross their ray's end
    EXPECT_EQ(image.RGBA[0], glm::dvec4(0.0));
    EXPECT_EQ(image.ColumnDensity[0], 0.0);
  }
}

TEST(ReferenceRenderer, RayEndCutsTheColumns)
{
  // Parallel column density: each pixel's mass in front of its end plane, against an
  // independent 3D clip of every tet by the pixel's column, the camera plane and that plane.
  const TestMesh mesh = RandomMesh(60, 21, 0.2);
  const int width = 13, height = 9;
  const Camera camera = SkewCamera(0.35, glm::dvec3(0.5));
  const glm::dvec3 forward = glm::normalize(camera.FocalPoint - camera.Position);
  auto settings = Settings(width, height, RenderMode::ColumnDensity);
  std::mt19937_64 random(4);
  std::uniform_real_distribution<float> depth(3.7f, 4.3f); // through the mesh
  settings.RayEnd.resize(static_cast<std::size_t>(width) * height);
  for (float& end : settings.RayEnd)
  {
    end = depth(random);
  }
  settings.RayEnd[5] = -1.0f;
  const ReferenceImage image =
    RenderReferenceExact(mesh.View(), camera, TransferFunction(), settings);
  const ReferenceImage unbounded = RenderReferenceExact(
    mesh.View(), camera, TransferFunction(), Settings(width, height, RenderMode::ColumnDensity));

  const glm::dvec3 right = glm::normalize(glm::cross(forward, camera.ViewUp));
  const glm::dvec3 up = glm::cross(right, forward);
  const double pixel = 2.0 * camera.ParallelScale / height;
  const double left = -0.5 * width * pixel, bottom = -camera.ParallelScale;
  const double eyeRight = glm::dot(right, camera.Position);
  const double eyeUp = glm::dot(up, camera.Position);
  const double eyeDepth = glm::dot(forward, camera.Position);
  int reduced = 0;
  ConvexPolyhedron a, b;
  for (int py = 0; py < height; ++py)
  {
    for (int px = 0; px < width; ++px)
    {
      const std::size_t index = static_cast<std::size_t>(py) * width + px;
      const double u0 = eyeRight + left + px * pixel, v0 = eyeUp + bottom + py * pixel;
      const Plane planes[6] = { { right, u0 + pixel }, { -right, -u0 }, { up, v0 + pixel },
        { -up, -v0 }, { -forward, -eyeDepth }, { forward, eyeDepth + settings.RayEnd[index] } };
      double mass = 0.0;
      for (std::size_t t = 0; t < mesh.Density.size(); ++t)
      {
        a = ConvexPolyhedron::Tetrahedron(
          mesh.Corner(t, 0), mesh.Corner(t, 1), mesh.Corner(t, 2), mesh.Corner(t, 3));
        for (const Plane& plane : planes)
        {
          ClipConvexPolyhedron(a, plane, b);
          std::swap(a, b);
        }
        mass += mesh.Density[t] * a.Volume();
      }
      const double expected = mass / (pixel * pixel);
      EXPECT_NEAR(image.ColumnDensity[index], expected, 1e-11 * (1.0 + expected))
        << "pixel " << px << ", " << py;
      reduced += image.ColumnDensity[index] < unbounded.ColumnDensity[index] - 1e-6;
    }
  }
  EXPECT_EQ(image.ColumnDensity[5], 0.0);
  EXPECT_GT(reduced, width * height / 3); // the ends really cut through the mesh
}

TEST(ReferenceRenderer, CustomExecutorGivesTheSameBits)
{
  const TestMesh mesh = RandomMesh(3000, 5, 0.15);
  const TransferFunction tf = VaryingTransferFunction();
  for (const ViewKind& view : AllViews)
  {
    const Camera camera = ViewCamera(view);
    const ReferenceImage own =
      RenderReferenceExact(mesh.View(), camera, tf, Settings(70, 45, view.Mode, 3));
    // Items in reverse order, interleaved over three threads.
    auto settings = Settings(70, 45, view.Mode, 1);
    int calls = 0;
    std::vector<double> progress;
    settings.Progress = [&](double fraction) { progress.push_back(fraction); };
    settings.ParallelFor = [&](int count, const std::function<void(int)>& work)
    {
      ++calls;
      std::vector<std::thread> threads;
      for (int lane = 0; lane < 3; ++lane)
      {
        threads.emplace_back(
          [&, lane]()
          {
            for (int i = count - 1 - lane; i >= 0; i -= 3)
            {
              work(i);
            }
          });
      }
      for (std::thread& thread : threads)
      {
        thread.join();
      }
    };
    EXPECT_TRUE(SameBits(own, RenderReferenceExact(mesh.View(), camera, tf, settings)))
      << Describe(view);
    EXPECT_GE(calls, 1);
    ASSERT_FALSE(progress.empty());
    EXPECT_EQ(progress.back(), 1.0);

    // And all on the calling thread (a sequential executor), with progress from it.
    progress.clear();
    settings.ParallelFor = [](int count, const std::function<void(int)>& work)
    {
      for (int i = 0; i < count; ++i)
      {
        work(i);
      }
    };
    EXPECT_TRUE(SameBits(own, RenderReferenceExact(mesh.View(), camera, tf, settings)))
      << Describe(view);
    EXPECT_GT(progress.size(), 3u);
    for (std::size_t i = 1; i < progress.size(); ++i)
    {
      EXPECT_LE(progress[i - 1], progress[i]);
    }
  }
}

TEST(ReferenceRenderer, CancelThrowsCancelled)
{
  const TestMesh mesh = RandomMesh(3000, 5, 0.15);
  const TransferFunction tf = VaryingTransferFunction();
  for (bool customExecutor : { false, true })
  {
    for (const ViewKind& view : AllViews)
    {
      auto settings = Settings(70, 45, view.Mode, 2);
      std::atomic<int> polls{ 0 };
      std::atomic<int> pixels{ 0 };
      settings.Cancel = [&]() { return ++polls > 5; }; // a few items, then stop
      if (customExecutor)
      {
        settings.ParallelFor = [](int count, const std::function<void(int)>& work)
        {
          for (int i = 0; i < count; ++i)
          {
            work(i);
          }
        };
      }
      if (view.Mode == RenderMode::EmissionAbsorption)
      {
        settings.PixelEvents = [&](int, int, const std::vector<DensityEvent>&) { ++pixels; };
      }
      try
      {
        RenderReferenceExact(mesh.View(), ViewCamera(view), tf, settings);
        ADD_FAILURE() << "not cancelled: " << Describe(view);
      }
      catch (const Cancelled& cancelled)
      {
        EXPECT_NE(std::string(cancelled.what()).find("cancel"), std::string::npos);
      }
      // Stopped early: far fewer polls than work items, and not every pixel rendered.
      EXPECT_LT(polls.load(), 20) << Describe(view);
      EXPECT_LT(pixels.load(), 70 * 45);
    }
  }
  static_assert(std::is_base_of<Error, Cancelled>::value, "Cancelled is a darksheet::Error");
}

TEST(ReferenceRenderer, BadRegionOrRayEndThrows)
{
  TestMesh mesh;
  AddCornerTet(mesh, 1.0, glm::dvec3(0.0), 1.0);
  const TransferFunction tf = ConstantTransferFunction({ 1, 1, 1 }, 0.5f, 1.0);
  const Camera camera = DownCamera(0.2, 0.2, 1.0);
  auto expectMessage = [&](const ReferenceRenderSettings& settings, const std::string& words)
  {
    try
    {
      RenderReferenceExact(mesh.View(), camera, tf, settings);
      ADD_FAILURE() << "no error, expected one about " << words;
    }
    catch (const Error& error)
    {
      EXPECT_NE(std::string(error.what()).find(words), std::string::npos) << error.what();
    }
  };
  struct Region
  {
    int X, Y, Width, Height;
  };
  for (const Region& region : { Region{ 1, 0, 8, 4 }, Region{ 0, 1, 8, 4 }, Region{ -1, 0, 2, 2 },
         Region{ 0, -1, 2, 2 }, Region{ 8, 0, 1, 1 }, Region{ 0, 0, -1, 2 } })
  {
    auto settings = Settings(8, 4, RenderMode::EmissionAbsorption);
    settings.RegionX = region.X;
    settings.RegionY = region.Y;
    settings.RegionWidth = region.Width;
    settings.RegionHeight = region.Height;
    expectMessage(settings, "region");
  }
  auto settings = Settings(8, 4, RenderMode::ColumnDensity);
  settings.RayEnd.assign(31, 1.0f);
  expectMessage(settings, "RayEnd has 31 values, expected one per pixel of the 8 x 4 image");
  settings.RegionX = 2;
  settings.RegionY = 1;
  settings.RegionWidth = 3;
  settings.RegionHeight = 2;
  settings.RayEnd.assign(8 * 4, 1.0f);
  expectMessage(settings, "RayEnd has 32 values, expected one per pixel of the 3 x 2 region");
  settings.RayEnd.assign(6, 1.0f);
  settings.RayEnd[4] = std::nanf("");
  expectMessage(settings, "RayEnd[4] is NaN");
  settings.RayEnd[4] = 1.0f;
  EXPECT_NO_THROW(RenderReferenceExact(mesh.View(), camera, tf, settings));
}

// ---- The fast paths keep the exact results. ----

/// A log10 transfer function with four colours over [rangeMin, rangeMax].
TransferFunction FourColourTransferFunction(
  double rangeMin, double rangeMax, std::vector<float> opacities, double unitDistance)
{
  TransferFunction tf;
  tf.Scale = ScalarScale::Log10;
  tf.RangeMin = rangeMin;
  tf.RangeMax = rangeMax;
  tf.Colors = { { 0, 0, 1 }, { 0, 1, 0 }, { 1, 0, 0 }, { 1, 1, 1 } };
  tf.Opacities = std::move(opacities);
  tf.ScalarOpacityUnitDistance = unitDistance;
  return tf;
}

TEST(ReferenceRenderer, TransferFunctionMemoGivesTheLookupsBits)
{
  const TransferFunction tf = FourColourTransferFunction(-3.0, 4.0, { 0.0f, 0.05f, 0.4f, 1.0f }, 0.3);
  // Densities over seven decades, drawn from a pool so that they recur (hits) among many
  // that evict each other (more than the memo holds).
  std::mt19937_64 random(17);
  std::uniform_real_distribution<double> decade(-3.5, 4.5);
  std::vector<double> pool(5000);
  for (double& rho : pool)
  {
    rho = std::pow(10.0, decade(random));
  }
  std::uniform_int_distribution<std::size_t> pick(0, pool.size() - 1);
  TransferFunctionMemo memo;
  memo.Reset(tf);
  for (int i = 0; i < 50000; ++i)
  {
    const double rho = pool[i % 3 == 0 ? pick(random) % 40 : pick(random)];
    glm::dvec3 expectedColor, color;
    double expectedOpacity = 0.0, opacity = 0.0;
    LookupTransferFunction(tf, rho, expectedColor, expectedOpacity);
    memo.Lookup(rho, color, opacity);
    ASSERT_EQ(0, std::memcmp(&color, &expectedColor, sizeof color)) << rho;
    ASSERT_EQ(0, std::memcmp(&opacity, &expectedOpacity, sizeof opacity)) << rho;
  }
  // Whole pixels: overlapping chords in random order, through both entry points.
  std::uniform_real_distribution<double> t(0.0, 5.0);
  for (int pixel = 0; pixel < 200; ++pixel)
  {
    std::vector<DensityEvent> events;
    for (int chord = 0; chord < 1 + pixel % 40; ++chord)
    {
      const double rho = pool[pick(random) % 60];
      const double a = t(random), b = t(random);
      events.push_back({ std::min(a, b), rho });
      events.push_back({ std::max(a, b), -rho });
    }
    std::vector<DensityEvent> copy = events;
    const glm::dvec4 expected = CompositeEvents(events, tf);
    const glm::dvec4 rgba = CompositeEvents(copy, memo);
    ASSERT_EQ(0, std::memcmp(&rgba, &expected, sizeof rgba)) << "pixel " << pixel;
  }
}

TEST(ReferenceRenderer, TransparentDensityBoundIsWhereOpacityIsZero)
{
  // Below the bound the lookup's opacity is exactly 0; the bound is close to where the
  // opacity table's leading zeros end (so the skip it allows is worth having).
  struct Case
  {
    ScalarScale Scale;
    std::vector<float> Opacities;
    double FirstVisibleScalar; // the opacity is > 0 a little above this scalar
  };
  const std::vector<Case> cases = {
    { ScalarScale::Log10, { 0.0f, 0.2f, 0.5f, 1.0f }, -3.0 },              // entry 0 only
    { ScalarScale::Log10, { 0.0f, 0.0f, 0.0f, 0.3f, 1.0f }, -3.0 + 3.5 }, // 3 zeros
    { ScalarScale::Linear, { 0.0f, 0.0f, 0.4f }, -3.0 + 3.5 },
  };
  for (const Case& test : cases)
  {
    TransferFunction tf;
    tf.Scale = test.Scale;
    tf.RangeMin = -3.0;
    tf.RangeMax = 4.0;
    tf.Colors = { { 0, 0, 1 }, { 1, 1, 1 } };
    tf.Opacities = test.Opacities;
    const double bound = TransparentDensityBound(tf);
    ASSERT_GT(bound, 0.0);
    const double visible =
      test.Scale == ScalarScale::Log10 ? std::pow(10.0, test.FirstVisibleScalar) : test.FirstVisibleScalar;
    EXPECT_LT(bound, visible);
    EXPECT_GT(bound, visible * (visible > 0 ? 0.999 : 1.001) - 1e-6);
    for (double rho = std::nextafter(bound, 0.0); rho > bound * 1e-6; rho *= 0.9)
    {
      glm::dvec3 color;
      double opacity = -1.0;
      LookupTransferFunction(tf, rho, color, opacity);
      ASSERT_EQ(opacity, 0.0) << rho;
    }
    glm::dvec3 color;
    double opacity = 0.0;
    LookupTransferFunction(tf, visible * 1.01 + 1e-3, color, opacity);
    EXPECT_GT(opacity, 0.0);
  }
  // No leading zero, no bound.
  TransferFunction opaque = VaryingTransferFunction();
  opaque.Opacities[0] = 0.1f;
  EXPECT_EQ(TransparentDensityBound(opaque), 0.0);
}

TEST(ReferenceRenderer, CompositeEventsSkipsOnlyTransparentIntervals)
{
  // Separate chords (so each interval's density is one chord's, no sum), half of them
  // below the transparent bound: CompositeEvents equals compositing every interval with
  // CompositeInterval, which skips nothing, bit for bit.
  const TransferFunction tf =
    FourColourTransferFunction(-1.0, 3.0, { 0.0f, 0.0f, 0.3f, 0.8f, 0.9f }, 0.5);
  const double bound = TransparentDensityBound(tf);
  ASSERT_GT(bound, 0.0);
  std::mt19937_64 random(5);
  std::uniform_real_distribution<double> decade(-2.0, 3.0);
  for (int pixel = 0; pixel < 100; ++pixel)
  {
    std::vector<DensityEvent> events;
    glm::dvec3 color(0.0);
    double alpha = 0.0;
    int skippable = 0;
    for (int chord = 0; chord < 1 + pixel % 50; ++chord)
    {
      const double rho = std::pow(10.0, decade(random));
      skippable += rho < bound;
      events.push_back({ 2.0 * chord, rho });
      events.push_back({ 2.0 * chord + 1.0, -rho });
      if (!IsOpaque(alpha))
      {
        CompositeInterval(1.0, rho, tf, color, alpha);
      }
    }
    const glm::dvec4 rgba = CompositeEvents(events, tf);
    const glm::dvec4 expected(color, alpha);
    ASSERT_EQ(0, std::memcmp(&rgba, &expected, sizeof rgba)) << "pixel " << pixel;
    if (pixel == 99)
    {
      EXPECT_GT(skippable, 5); // the case is exercised
    }
  }
}

TEST(ReferenceRenderer, RaysFindEveryChordOfThinAndSmallTets)
{
  // Slivers (one corner almost in the opposite face), needles and sub-pixel tets: the
  // renderer tests only the pixels of each tet's projected outline, so against a test of
  // every ray with every tet it must find every chord that is not a rounding-level graze.
  std::mt19937_64 random(23);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  TestMesh mesh;
  for (int t = 0; t < 600; ++t)
  {
    const glm::dvec3 centre(
      0.2 + 0.6 * unit(random), 0.2 + 0.6 * unit(random), 0.2 + 0.6 * unit(random));
    const double size = t % 3 == 0 ? 0.004 : 0.15; // a third below a pixel
    glm::dvec3 corners[4];
    for (glm::dvec3& corner : corners)
    {
      corner =
        centre + size * glm::dvec3(unit(random) - 0.5, unit(random) - 0.5, unit(random) - 0.5);
    }
    if (t % 3 == 1)
    {
      // Sliver: corner 3 pulled to within 1e-4 of the plane of the others.
      const glm::dvec3 normal =
        glm::normalize(glm::cross(corners[1] - corners[0], corners[2] - corners[0]));
      corners[3] -= (glm::dot(corners[3] - corners[0], normal) - 1e-4 * size) * normal;
    }
    mesh.AddTet(corners, 0.5 + unit(random));
  }
  const int width = 61, height = 47;
  for (bool parallel : { true, false })
  {
    const Camera camera = ViewCamera({ RenderMode::EmissionAbsorption, parallel });
    auto settings = Settings(width, height, RenderMode::EmissionAbsorption);
    std::vector<int> chords(static_cast<std::size_t>(width) * height, 0);
    settings.PixelEvents = [&](int px, int py, const std::vector<DensityEvent>& events)
    { chords[py * width + px] = static_cast<int>(events.size() / 2); };
    const ReferenceImage image =
      RenderReferenceExact(mesh.View(), camera, VaryingTransferFunction(), settings);
    int total = 0;
    for (int py = 0; py < height; ++py)
    {
      for (int px = 0; px < width; ++px)
      {
        const Ray ray = GeneratePixelRay(camera, width, height, px, py);
        int clear = 0, any = 0;
        double expected = 0.0;
        for (std::size_t t = 0; t < mesh.Density.size(); ++t)
        {
          glm::dvec3 corners[4];
          for (int k = 0; k < 4; ++k)
          {
            corners[k] = mesh.Corner(t, k);
          }
          double tIn = 0.0, tOut = 0.0;
          if (IntersectRayTetrahedron(ray, corners, tIn, tOut))
          {
            ++any;
            clear += tOut - tIn > 1e-9;
            expected += mesh.Density[t] * (tOut - tIn);
          }
        }
        const int found = chords[py * width + px];
        EXPECT_GE(found, clear) << "pixel " << px << ", " << py;
        EXPECT_LE(found, any) << "pixel " << px << ", " << py;
        EXPECT_NEAR(image.ColumnDensity[py * width + px], expected, 1e-9 * (1.0 + expected));
        total += found;
      }
    }
    EXPECT_GT(total, 500);                                           // the scene really is in view
    EXPECT_EQ(image.Events, 2u * static_cast<std::uint64_t>(total)); // the benchmark's count
  }
}

TEST(ReferenceRenderer, CompositeEventsSortsByDepthThenDelta)
{
  // Long lists (radix sorted) and short ones (insertion sorted), with ties in T (shared
  // faces), equal events, negative depths and both zeros: CompositeEvents leaves them in
  // (T, Delta) order (PixelEvents sees that order) and loses or invents none.
  const TransferFunction tf = VaryingTransferFunction();
  std::mt19937_64 random(31);
  std::uniform_real_distribution<double> depth(-1.0, 1e4);
  std::uniform_int_distribution<int> coin(0, 9);
  for (std::size_t size : { 0u, 1u, 2u, 7u, 24u, 25u, 64u, 300u, 2000u })
  {
    std::vector<DensityEvent> events;
    for (std::size_t i = 0; i < size; ++i)
    {
      const int kind = coin(random);
      double t = kind == 0 ? 0.0 : (kind == 1 ? -0.0 : depth(random));
      if (kind == 2 && !events.empty())
      {
        t = events[random() % events.size()].T; // a tie
      }
      if (kind == 3 && !events.empty())
      {
        // Nearly a tie: within the radix key's resolution, on either side.
        const double near = events[random() % events.size()].T;
        t = near + (coin(random) < 5 ? 1.0 : -1.0) * 1e-9 * (1.0 + std::abs(near));
      }
      const double delta = (coin(random) < 5 ? 1.0 : -1.0) * (0.5 + coin(random));
      events.push_back({ t, delta });
    }
    std::vector<DensityEvent> sorted = events;
    CompositeEvents(sorted, tf);
    const auto before = [](const DensityEvent& a, const DensityEvent& b)
    { return a.T < b.T || (a.T == b.T && a.Delta < b.Delta); };
    EXPECT_TRUE(std::is_sorted(sorted.begin(), sorted.end(), before)) << size;
    EXPECT_TRUE(std::is_permutation(sorted.begin(), sorted.end(), events.begin(),
      [](const DensityEvent& a, const DensityEvent& b)
      { return a.T == b.T && a.Delta == b.Delta; }))
      << size;
  }
}

TEST(ReferenceRenderer, OffAxisCameraFollowsItsRays)
{
  // WindowCenter (a tile of a magnified screenshot): each pixel against an independent clip
  // of its own off-axis ray (Camera.h's RayThrough), parallel and perspective; and the same
  // bits as the matching region of the on-axis image.
  const TestMesh mesh = RandomMesh(300, 41, 0.2);
  const int width = 24, height = 18;
  for (bool parallel : { true, false })
  {
    Camera camera = ViewCamera({ RenderMode::ColumnDensity, parallel });
    camera.WindowCenter = glm::dvec2(0.5, -0.5); // centre on pixel edges
    auto settings = Settings(width, height, RenderMode::ColumnDensity);
    const ReferenceImage image =
      RenderReferenceExact(mesh.View(), camera, TransferFunction(), settings);
    ASSERT_EQ(image.Width, width);
    ASSERT_EQ(image.Height, height);
    const CameraFrame frame = CameraFrame::Make(camera, width, height);
    double largest = 0.0;
    for (int py = 0; py < height; ++py)
    {
      for (int px = 0; px < width; ++px)
      {
        const Ray ray = frame.RayThrough(px + 0.5, py + 0.5);
        double expected = 0.0;
        for (std::size_t t = 0; t < mesh.Density.size(); ++t)
        {
          glm::dvec3 corners[4];
          for (int k = 0; k < 4; ++k)
          {
            corners[k] = mesh.Corner(t, k);
          }
          double tIn = 0.0, tOut = 0.0;
          if (IntersectRayTetrahedron(ray, corners, tIn, tOut))
          {
            expected += mesh.Density[t] * (tOut - tIn);
          }
        }
        if (!parallel)
        {
          EXPECT_NEAR(image.ColumnDensity[py * width + px], expected, 1e-9 * (1.0 + expected))
            << "pixel " << px << ", " << py;
        }
        largest = std::max(largest, expected);
      }
    }
    EXPECT_GT(largest, 0.1);
    const UnfoldedCamera unfolded = UnfoldWindowCenter(camera, width, height);
    ASSERT_TRUE(unfolded.Exact);
    const ReferenceImage big = RenderReferenceExact(mesh.View(), unfolded.View, TransferFunction(),
      Settings(unfolded.Width, unfolded.Height, RenderMode::ColumnDensity));
    ExpectSamePixels(big, image, unfolded.RegionX, unfolded.RegionY, "off-axis");
  }
  Camera inexact = ViewCamera({ RenderMode::ColumnDensity, false });
  inexact.WindowCenter = glm::dvec2(0.123, 0.0);
  EXPECT_THROW(RenderReferenceExact(mesh.View(), inexact, TransferFunction(),
                 Settings(width, height, RenderMode::ColumnDensity)),
    Error);
}
