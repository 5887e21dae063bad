// DarkSheet core: a small, robust clipper for convex polyhedra.
//
// Exact masses of tets cut by planes: a tet is a convex polyhedron, each plane cuts it into
// two convex pieces, and the mass of a piece is rho times its volume. The reference
// renderer uses it to cut tets by the camera plane, and the tests use it as an
// independent oracle for the mass inside pixel columns. It provides a convex polyhedron
// stored as polygonal faces over a shared vertex list, a plane split that returns both
// halves (computed from the same signed distances and the same edge crossings, so the
// halves partition the input to rounding), and the volume.
//
// Face orientation is never relied upon: volumes are computed by fanning every face from a
// point inside the polyhedron (the vertex mean) and summing absolute tetrahedron volumes,
// which is exact for convex input whatever the winding of the input tet's vertices.
#pragma once

#include <glm/vec3.hpp>

#include <vector>

namespace darksheet
{

/// The half-space Normal·x <= Offset (the normal points out of the kept side). The normal
/// need not be unit length.
struct Plane
{
  glm::dvec3 Normal{ 0.0, 0.0, 1.0 };
  double Offset = 0.0;
};

/// A convex polyhedron: a vertex list and polygonal faces indexing it. Face k's vertex
/// indices are FaceVertices[FaceOffsets[k] .. FaceOffsets[k+1]), in cyclic order around the
/// face (either winding). An empty polyhedron has no faces.
class ConvexPolyhedron
{
public:
  std::vector<glm::dvec3> Vertices;
  std::vector<int> FaceVertices;
  std::vector<int> FaceOffsets{ 0 };

  /// The tetrahedron with these corners, in any order (a flat one has zero volume).
  static ConvexPolyhedron Tetrahedron(
    const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& d);
  /// The axis-aligned box [lo, hi].
  static ConvexPolyhedron Box(const glm::dvec3& lo, const glm::dvec3& hi);

  /// Sets this to the tetrahedron, reusing this object's storage (no allocation once warm).
  void AssignTetrahedron(
    const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& d);
  /// Empties this polyhedron, keeping its storage.
  void Clear();

  int NumberOfFaces() const { return static_cast<int>(this->FaceOffsets.size()) - 1; }
  bool IsEmpty() const { return this->NumberOfFaces() <= 0; }
  /// The enclosed volume (>= 0).
  double Volume() const;
  /// Axis-aligned bounds of the vertices; returns false (bounds untouched) when empty.
  bool Bounds(glm::dvec3& lo, glm::dvec3& hi) const;
};

/// Splits `input` by `plane` into the part with Normal·x <= Offset (`below`) and the part
/// with Normal·x >= Offset (`above`). Either output may come back empty. The outputs must be
/// distinct objects from the input; their storage is reused.
void SplitConvexPolyhedron(const ConvexPolyhedron& input, const Plane& plane,
  ConvexPolyhedron& below, ConvexPolyhedron& above);

/// Keeps the part of `input` with Normal·x <= Offset in `output` (distinct from `input`).
void ClipConvexPolyhedron(
  const ConvexPolyhedron& input, const Plane& plane, ConvexPolyhedron& output);

} // namespace darksheet
