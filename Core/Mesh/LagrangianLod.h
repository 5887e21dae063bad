// DarkSheet core: view-dependent level of detail of a Lagrangian mesh (no GL, no VTK; the
// GL engine draws it).
//
// Level l of an n0 x n1 x n2 particle grid is the mesh of every 2^l-th particle along each
// Lagrangian axis (the same Freudenthal split and periodic unwrapping with spacing
// 2^l box / n, tet mass 8^l times): nothing is resampled, and a coarse cell carries exactly
// the mass of the 8^l fine cells it replaces.
//
// The grid is cut into an octree of Lagrangian blocks: roots of RootCells^3 cells, each
// node halved per axis down to leaves of 2^3 cells. A node can be drawn at the levels l
// whose stride 2^l divides its cell counts (so coarse cells never straddle nodes). Per
// node and level the tree keeps the largest AABB side of one of its coarse cells (their
// corners unwrapped as tet.geom places them) and the AABB of all its cells (culling).
// Per frame SelectLod walks the tree from the roots and draws each node at the coarsest
// level whose largest cell projects to at most the pixel error at the node's nearest
// depth, descending where the children can do coarser than their parent: a stretched cell
// (a filament, a halo's streams) only keeps its own small node at full resolution, not
// the whole region around it.
//
// (A geometric-error rule, the distance of the fine particles from the coarse tets'
// piecewise-linear map, was tried and dropped: it coarsens folds whose streams lie within
// a few pixels, and the transfer function, non-linear in the density, shows the averaged
// caustics: 20-23 dB against full resolution where this rule keeps 24-28 dB at 8 px.)
#pragma once

#include <glm/vec3.hpp>

#include <array>
#include <cstddef>
#include <vector>

namespace darksheet
{

constexpr int MaxLodLevels = 4;

struct LodNode
{
  int Origin[3] = { 0, 0, 0 };     ///< first particle per axis
  int Cells[3] = { 0, 0, 0 };      ///< full-resolution cells per axis
  int MaxLevel = 0;                ///< coarsest level the node can be drawn at
  glm::dvec3 Lo{ 0.0 }, Hi{ 0.0 }; ///< AABB of its cells' unwrapped corners, all levels
  /// CellExtent[l], l <= MaxLevel: the largest AABB side of one of the node's cells at
  /// level l (world units).
  std::array<double, MaxLodLevels + 1> CellExtent{};
  /// The smallest CellExtent[1] of the leaves below (or of the node, a leaf): when even
  /// that projects above the pixel error, the whole node is drawn at full resolution.
  double LeastLeafExtent = 0.0;
  int FirstChild = -1; ///< index of the first of ChildCount consecutive children; -1: leaf
  int ChildCount = 0;
};

struct LodTree
{
  std::vector<LodNode> Nodes; ///< roots first
  std::size_t RootCount = 0;
  int MaxLevel = 0; ///< CoarsestLodLevel of the grid
};

/// How an octree node of `cells` cells splits: halves[a] = 2 where axis a has at least 4
/// cells and an even count, else 1. False when no axis halves (a leaf, of 2^3 cells or odd
/// counts). The grid's tree and the box trees (BoxLod.h) split by this one rule.
bool LodNodeHalves(const int cells[3], int halves[3]);

/// The coarsest level usable for these dims: the largest l <= maxLevels with every dim a
/// multiple of 2^l (the coarse grid is periodic like the fine one) and >= 2 coarse cells.
int CoarsestLodLevel(const int dims[3], int maxLevels);

/// The tree over the grid (positions: xyz floats in Lagrangian order, index
/// (i*ny + j)*nz + k), roots of rootCells^3 cells (a power of two). Runs on std::threads.
LodTree BuildLodTree(const float* positions, const int dims[3], const double box[3], int rootCells);

/// How world sizes project to pixels: a length s at depth w (along Forward from Eye) spans
/// s * PixelsPerUnit / w pixels (perspective) or s * PixelsPerUnit (parallel).
struct LodProjection
{
  glm::dvec3 Eye{ 0.0 }, Forward{ 0.0, 0.0, -1.0 };
  bool Parallel = false;
  double PixelsPerUnit = 1.0;
};

struct LodDrawItem
{
  int Node = 0;
  int Level = 0;
};

/// Nodes to draw and their levels, covering the grid exactly once, in a fixed order that
/// depends on the camera only (not on tiles: callers cull the items per tile). A node that
/// reaches the eye plane (perspective) is drawn at full resolution.
std::vector<LodDrawItem> SelectLod(
  const LodTree& tree, const LodProjection& projection, double pixelError);

} // namespace darksheet
