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
//
// The tree is held on every rank for every frame, so its nodes are compact (48 B, and 20 B
// more for an inner node; one node per about 7 cells, leaves of 2^3 cells being 7/8 of them:
// about 7 B per cell): float bounds rounded outward and float extents rounded up (a node
// never looks farther or smaller than it is, so a level chosen from them is never coarser
// than the exact numbers allow), 16-bit block coordinates, what only inner nodes need kept
// apart (LodInnerNode), and each root's subtree stored contiguously after the roots, so that
// the root of a node (a box tree's box, BoxLod.h) is found from per-root ranges, not kept
// per node. Rounding is monotonic, so a parent's float bounds from its children's are the
// rounded exact bounds: every builder of the same block gets the same floats.
#pragma once

#include <glm/vec3.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace darksheet
{

constexpr int MaxLodLevels = 4;

/// One node of the octree, 48 B. What only inner nodes need (their children, the extents
/// of levels 2 and up, the least leaf extent) is in their LodInnerNode: leaves, 7/8 of the
/// nodes, are drawn at levels 0 and 1 only (a node allowing level 2 has counts that are
/// multiples of 4, so it halves). Read the extents through LodTree.
struct LodNode
{
  glm::vec3 Lo{ 0.0f },
    Hi{ 0.0f }; ///< AABB of its cells' unwrapped corners, all levels, rounded outward
  /// The largest AABB side of one of its cells at level 1 (world units), rounded up; 0 where
  /// MaxLevel is 0. (Level 0 needs none: it is the level drawn when no coarser one fits.)
  float LevelOneExtent = 0.0f;
  std::int32_t Inner = -1;               ///< its LodTree::Inners record; -1: a leaf
  std::uint16_t Origin[3] = { 0, 0, 0 }; ///< first particle per axis
  std::uint16_t Cells[3] = { 0, 0, 0 };  ///< full-resolution cells per axis
  std::uint8_t MaxLevel = 0;             ///< coarsest level the node can be drawn at
  std::uint8_t ChildCount = 0;           ///< 0: a leaf
};

/// What an inner node holds beyond its LodNode, 20 B.
struct LodInnerNode
{
  std::int32_t FirstChild = 0; ///< index of the first of its ChildCount consecutive children
  /// The smallest level-1 extent of the leaves below: when even that projects above the
  /// pixel error, the whole node is drawn at the level it allows, not split.
  float LeastLeafExtent = 0.0f;
  /// CoarserExtent[l - 2], 2 <= l <= MaxLevel: as LevelOneExtent, for level l.
  std::array<float, MaxLodLevels - 1> CoarserExtent{};
};

struct LodTree
{
  /// The roots, then root 0's subtree (breadth first), root 1's, ...
  std::vector<LodNode> Nodes;
  std::vector<LodInnerNode> Inners; ///< indexed by LodNode::Inner
  std::size_t RootCount = 0;
  int MaxLevel = 0; ///< CoarsestLodLevel of the grid
  /// SubtreeEnd[r]: one past the last node below root r (its nodes below start at
  /// SubtreeEnd[r - 1], or RootCount for r = 0).
  std::vector<std::uint32_t> SubtreeEnd;

  /// Index of node `node`'s first child; -1: a leaf.
  int FirstChild(std::size_t node) const
  {
    const int inner = this->Nodes[node].Inner;
    return inner < 0 ? -1 : this->Inners[static_cast<std::size_t>(inner)].FirstChild;
  }
  /// The largest AABB side of one of node `node`'s cells at level `level` (world units,
  /// rounded up), 1 <= level <= its MaxLevel.
  double CellExtent(std::size_t node, int level) const;
  /// The smallest level-1 extent of the leaves below node `node` (a leaf: its own, infinite
  /// where it allows level 0 only).
  double LeastLeafExtent(std::size_t node) const;
  /// The root whose subtree holds node `node` (a root: itself).
  std::size_t RootOf(std::size_t node) const;
  /// The host memory the tree holds (its vectors' capacities).
  std::size_t HostBytes() const;
};

/// A block of the grid's cells (Origin: first cell per axis, Cells: cells per axis).
struct LodBlock
{
  std::array<int, 3> Origin{}, Cells{};
};

/// How an octree node of `cells` cells splits: halves[a] = 2 where axis a has at least 4
/// cells and an even count, else 1. False when no axis halves (a leaf, of 2^3 cells or odd
/// counts). The grid's tree and the box trees (BoxLod.h) split by this one rule.
bool LodNodeHalves(const int cells[3], int halves[3]);

/// The coarsest level a node of `cells` cells can be drawn at in a grid whose coarsest
/// level is `gridLevel`: the largest l <= gridLevel with 2^l dividing every count.
int LodNodeMaxLevel(const int cells[3], int gridLevel);

/// The unmeasured tree over `roots` (in that order; MaxLevel = gridLevel): each root split by
/// LodNodeHalves down to its leaves, nodes' Origin, Cells, MaxLevel, ChildCount and inner
/// records (FirstChild) set, the vectors exactly sized. Throws darksheet::Error naming `what` when
/// a block's coordinates (origin + cells) pass 65535 or the nodes pass 2^31.
LodTree LodTreeOfBlocks(const std::vector<LodBlock>& roots, int gridLevel, const char* what);

/// Stores node `node`'s measures (exact: the AABB of its cells' corners at every level it
/// allows, extent[l] for 1 <= l <= MaxLevel) rounded as the tree keeps them.
void SetLodNodeMeasures(LodTree& tree, std::size_t node, const glm::dvec3& lo, const glm::dvec3& hi,
  const std::array<double, MaxLodLevels + 1>& extent);

/// Sets every inner node's LeastLeafExtent from its leaves (after SetLodNodeMeasures).
void SetLodLeastLeafExtents(LodTree& tree);

/// The largest float <= x and the smallest float >= x: the rounding of a node's Lo, and of
/// its Hi and extents.
float LodFloatAtMost(double x);
float LodFloatAtLeast(double x);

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

/// The grid at full resolution as level-0 nodes, covering it exactly once in a fixed order
/// (the roots', each descended depth first): every node with more than
/// max(MinFullResolutionItemCells, cells / maxItems) cells is replaced by its children
/// (which may be up to 8 times smaller than that), so there are at most about 8 maxItems.
/// A full-resolution frame's draw list, culled per tile, so that a tile sets up only the
/// tets of the nodes whose bounds may touch it.
std::vector<LodDrawItem> FullResolutionItems(const LodTree& tree, std::size_t maxItems);

/// The smallest node FullResolutionItems splits: 2^3 cells, so the leaves where the item
/// budget allows (up to 128^3 with layout::FullResolutionDrawItems). Measured on llvmpipe
/// against 8^3 and 4^3 (Documentation/benchmarks.md, tenth and thirteenth rounds): at 64^3
/// and 512^2, 4 tiles, the leaves set up 2.01 M tets instead of 2.64 M, and the frame takes
/// 0.1-0.17 s less.
constexpr std::size_t MinFullResolutionItemCells = 8;

} // namespace darksheet
