// DarkSheet core: convex polyhedron clipping (see ConvexClip.h).
#include "Core/Render/ConvexClip.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <utility>

namespace darksheet
{
namespace
{

/// Per-thread scratch, so that clipping millions of tets allocates nothing once warm.
struct ClipScratch
{
  std::vector<double> Distance; ///< signed distance of each input vertex
  std::vector<int> Remap;       ///< input vertex -> output vertex, -1 when dropped
  struct Crossing
  {
    int A, B, Output;
  };
  std::vector<Crossing> Crossings; ///< edges cut by the plane -> output vertex
  std::vector<int> Cap;            ///< output vertices lying on the plane
  std::vector<std::pair<double, int>> CapOrder;
};

ClipScratch& Scratch()
{
  thread_local ClipScratch scratch;
  return scratch;
}

/// A monotonic stand-in for atan2 (the "diamond angle", in [0, 4)): ordering cap vertices
/// only needs their cyclic order, not true angles.
double PseudoAngle(double x, double y)
{
  const double sum = std::abs(x) + std::abs(y);
  if (sum == 0.0)
  {
    return 0.0;
  }
  if (y >= 0.0)
  {
    return x >= 0.0 ? y / sum : 1.0 - x / sum;
  }
  return x < 0.0 ? 2.0 - y / sum : 3.0 + x / sum;
}

/// Output vertex for the crossing of edge (a, b). The point is always interpolated from the
/// lower-indexed end, so both halves of a split (and both faces sharing the edge) get the
/// bitwise same point.
int CrossingVertex(const ConvexPolyhedron& input, int a, int b, ConvexPolyhedron& output)
{
  ClipScratch& scratch = Scratch();
  if (a > b)
  {
    std::swap(a, b);
  }
  for (const ClipScratch::Crossing& crossing : scratch.Crossings)
  {
    if (crossing.A == a && crossing.B == b)
    {
      return crossing.Output;
    }
  }
  const double da = scratch.Distance[a];
  const double db = scratch.Distance[b];
  const double fraction = da / (da - db);
  const glm::dvec3& pa = input.Vertices[a];
  const glm::dvec3& pb = input.Vertices[b];
  const int index = static_cast<int>(output.Vertices.size());
  output.Vertices.push_back(pa + (pb - pa) * fraction);
  scratch.Crossings.push_back({ a, b, index });
  scratch.Cap.push_back(index);
  return index;
}

/// Orders the cap vertices cyclically and appends them as a face. The cap is the (convex)
/// section of the polyhedron by the plane, so sorting its vertices by angle around their
/// mean, in a projection onto the coordinate plane most parallel to it, gives its boundary.
void AppendCap(const glm::dvec3& normal, ConvexPolyhedron& output)
{
  ClipScratch& scratch = Scratch();
  if (scratch.Cap.size() < 3)
  {
    return;
  }
  const glm::dvec3 magnitude = glm::abs(normal);
  int dropped = 2;
  if (magnitude.x >= magnitude.y && magnitude.x >= magnitude.z)
  {
    dropped = 0;
  }
  else if (magnitude.y >= magnitude.z)
  {
    dropped = 1;
  }
  const int axisU = (dropped + 1) % 3;
  const int axisV = (dropped + 2) % 3;

  glm::dvec3 mean(0.0);
  for (int index : scratch.Cap)
  {
    mean += output.Vertices[index];
  }
  mean /= static_cast<double>(scratch.Cap.size());

  scratch.CapOrder.clear();
  for (int index : scratch.Cap)
  {
    const glm::dvec3 offset = output.Vertices[index] - mean;
    scratch.CapOrder.emplace_back(PseudoAngle(offset[axisU], offset[axisV]), index);
  }
  std::sort(scratch.CapOrder.begin(), scratch.CapOrder.end());
  for (const auto& entry : scratch.CapOrder)
  {
    output.FaceVertices.push_back(entry.second);
  }
  output.FaceOffsets.push_back(static_cast<int>(output.FaceVertices.size()));
}

/// Builds the part of `input` where side * distance <= 0, given the distances in scratch.
void BuildSide(
  const ConvexPolyhedron& input, const glm::dvec3& normal, double side, ConvexPolyhedron& output)
{
  ClipScratch& scratch = Scratch();
  output.Clear();
  scratch.Crossings.clear();
  scratch.Cap.clear();
  const int vertexCount = static_cast<int>(input.Vertices.size());
  scratch.Remap.assign(vertexCount, -1);
  for (int i = 0; i < vertexCount; ++i)
  {
    const double distance = side * scratch.Distance[i];
    if (distance <= 0.0)
    {
      scratch.Remap[i] = static_cast<int>(output.Vertices.size());
      output.Vertices.push_back(input.Vertices[i]);
      if (distance == 0.0)
      {
        scratch.Cap.push_back(scratch.Remap[i]);
      }
    }
  }

  // Sutherland-Hodgman on every face: keep inside vertices, insert edge crossings.
  for (int face = 0; face < input.NumberOfFaces(); ++face)
  {
    const int begin = input.FaceOffsets[face];
    const int end = input.FaceOffsets[face + 1];
    const std::size_t faceStart = output.FaceVertices.size();
    for (int k = begin; k < end; ++k)
    {
      const int current = input.FaceVertices[k];
      const int next = input.FaceVertices[k + 1 < end ? k + 1 : begin];
      const double dCurrent = side * scratch.Distance[current];
      const double dNext = side * scratch.Distance[next];
      if (dCurrent <= 0.0)
      {
        output.FaceVertices.push_back(scratch.Remap[current]);
      }
      if ((dCurrent < 0.0 && dNext > 0.0) || (dCurrent > 0.0 && dNext < 0.0))
      {
        output.FaceVertices.push_back(CrossingVertex(input, current, next, output));
      }
    }
    if (output.FaceVertices.size() - faceStart >= 3)
    {
      output.FaceOffsets.push_back(static_cast<int>(output.FaceVertices.size()));
    }
    else
    {
      output.FaceVertices.resize(faceStart); // a face only touching the plane
    }
  }
  AppendCap(normal, output);
  if (output.NumberOfFaces() < 4)
  {
    output.Clear(); // fewer than 4 faces cannot bound a volume: only a sliver touched
  }
}

/// Fills scratch.Distance; returns whether vertices lie strictly on each side.
void ComputeDistances(
  const ConvexPolyhedron& input, const Plane& plane, bool& anyBelow, bool& anyAbove)
{
  ClipScratch& scratch = Scratch();
  scratch.Distance.resize(input.Vertices.size());
  anyBelow = false;
  anyAbove = false;
  for (std::size_t i = 0; i < input.Vertices.size(); ++i)
  {
    const double distance = glm::dot(plane.Normal, input.Vertices[i]) - plane.Offset;
    scratch.Distance[i] = distance;
    anyBelow = anyBelow || distance < 0.0;
    anyAbove = anyAbove || distance > 0.0;
  }
}

double TetVolume6(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c)
{
  return std::abs(glm::dot(a, glm::cross(b, c)));
}

} // namespace

ConvexPolyhedron ConvexPolyhedron::Tetrahedron(
  const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& d)
{
  ConvexPolyhedron tet;
  tet.AssignTetrahedron(a, b, c, d);
  return tet;
}

void ConvexPolyhedron::AssignTetrahedron(
  const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& d)
{
  this->Vertices.assign({ a, b, c, d });
  // Each face is the triangle opposite one corner; winding does not matter (see header).
  this->FaceVertices.assign({ 1, 2, 3, 0, 3, 2, 0, 1, 3, 0, 2, 1 });
  this->FaceOffsets.assign({ 0, 3, 6, 9, 12 });
}

ConvexPolyhedron ConvexPolyhedron::Box(const glm::dvec3& lo, const glm::dvec3& hi)
{
  ConvexPolyhedron box;
  for (int corner = 0; corner < 8; ++corner)
  {
    box.Vertices.emplace_back(
      corner & 1 ? hi.x : lo.x, corner & 2 ? hi.y : lo.y, corner & 4 ? hi.z : lo.z);
  }
  box.FaceVertices = { 0, 2, 3, 1, 4, 5, 7, 6, 0, 1, 5, 4, 2, 6, 7, 3, 0, 4, 6, 2, 1, 3, 7, 5 };
  box.FaceOffsets = { 0, 4, 8, 12, 16, 20, 24 };
  return box;
}

void ConvexPolyhedron::Clear()
{
  this->Vertices.clear();
  this->FaceVertices.clear();
  this->FaceOffsets.assign(1, 0);
}

double ConvexPolyhedron::Volume() const
{
  if (this->IsEmpty())
  {
    return 0.0;
  }
  // Fan every face from the vertex mean (inside a convex body); absolute values make the
  // sum independent of face winding.
  glm::dvec3 mean(0.0);
  for (const glm::dvec3& vertex : this->Vertices)
  {
    mean += vertex;
  }
  mean /= static_cast<double>(this->Vertices.size());

  double volume6 = 0.0;
  for (int face = 0; face < this->NumberOfFaces(); ++face)
  {
    const int begin = this->FaceOffsets[face];
    const int end = this->FaceOffsets[face + 1];
    const glm::dvec3 first = this->Vertices[this->FaceVertices[begin]] - mean;
    for (int k = begin + 1; k + 1 < end; ++k)
    {
      volume6 += TetVolume6(first, this->Vertices[this->FaceVertices[k]] - mean,
        this->Vertices[this->FaceVertices[k + 1]] - mean);
    }
  }
  return volume6 / 6.0;
}

bool ConvexPolyhedron::Bounds(glm::dvec3& lo, glm::dvec3& hi) const
{
  if (this->IsEmpty())
  {
    return false;
  }
  lo = hi = this->Vertices.front();
  for (const glm::dvec3& vertex : this->Vertices)
  {
    lo = glm::min(lo, vertex);
    hi = glm::max(hi, vertex);
  }
  return true;
}

void SplitConvexPolyhedron(const ConvexPolyhedron& input, const Plane& plane,
  ConvexPolyhedron& below, ConvexPolyhedron& above)
{
  bool anyBelow = false;
  bool anyAbove = false;
  ComputeDistances(input, plane, anyBelow, anyAbove);
  if (!anyAbove)
  {
    below = input;
    above.Clear();
    return;
  }
  if (!anyBelow)
  {
    above = input;
    below.Clear();
    return;
  }
  BuildSide(input, plane.Normal, 1.0, below);
  BuildSide(input, plane.Normal, -1.0, above);
}

void ClipConvexPolyhedron(
  const ConvexPolyhedron& input, const Plane& plane, ConvexPolyhedron& output)
{
  bool anyBelow = false;
  bool anyAbove = false;
  ComputeDistances(input, plane, anyBelow, anyAbove);
  if (!anyAbove)
  {
    output = input;
    return;
  }
  if (!anyBelow)
  {
    output.Clear();
    return;
  }
  BuildSide(input, plane.Normal, 1.0, output);
}

} // namespace darksheet
