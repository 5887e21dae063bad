#include "Core/Mesh/LagrangianLod.h"

#include "Core/Mesh/LagrangianGrid.h"

#include "Core/Common/Error.h"
#include "Core/Common/Parallel.h"

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace darksheet
{

// The sizes the memory budget (TestCompactLodTree, Documentation/distributed.md) counts on.
static_assert(sizeof(LodNode) == 48, "LodNode grew: the octree's bytes per cell with it");
static_assert(sizeof(LodInnerNode) == 20, "LodInnerNode grew");

namespace
{

/// The particle grid and the unwrapping rule (PeriodicShift) of tet.geom and the CPU mesh.
class ParticleGrid
{
public:
  ParticleGrid(const float* positions, const int dims[3], const double box[3])
    : Positions(positions)
  {
    for (int a = 0; a < 3; ++a)
    {
      this->Dims[a] = dims[a];
      this->Box[a] = box[a];
    }
  }

  /// Particle (i, j, k) + offset, periodic, unwrapped relative to `base` (the position of
  /// particle (i, j, k)): each axis moved by whole boxes to lie nearest base + offset * box
  /// / dims, rounded to float as the GPU and CPU meshes do.
  glm::dvec3 Unwrapped(const int ijk[3], const int offset[3], const glm::dvec3& base) const
  {
    const std::size_t p =
      (static_cast<std::size_t>((ijk[0] + offset[0]) % this->Dims[0]) * this->Dims[1] +
        (ijk[1] + offset[1]) % this->Dims[1]) *
        this->Dims[2] +
      (ijk[2] + offset[2]) % this->Dims[2];
    glm::dvec3 x(this->Positions[3 * p], this->Positions[3 * p + 1], this->Positions[3 * p + 2]);
    for (int a = 0; a < 3; ++a)
    {
      const double shift =
        PeriodicShift(base[a] + offset[a] * this->Box[a] / this->Dims[a], x[a], this->Box[a]);
      if (shift != 0.0)
      {
        x[a] = static_cast<float>(x[a] + shift * this->Box[a]);
      }
    }
    return x;
  }

  glm::dvec3 At(const int ijk[3]) const
  {
    const std::size_t p =
      (static_cast<std::size_t>(ijk[0]) * this->Dims[1] + ijk[1]) * this->Dims[2] + ijk[2];
    return glm::dvec3(
      this->Positions[3 * p], this->Positions[3 * p + 1], this->Positions[3 * p + 2]);
  }

private:
  const float* Positions;
  int Dims[3];
  double Box[3];
};

/// What one node's cells at one level measure: their AABB and the largest AABB side of
/// one cell (unwrapped corners, as tet.geom places them).
struct LevelMeasure
{
  glm::dvec3 Lo{ 1e300 }, Hi{ -1e300 };
  double CellExtent = 0.0;
};

LevelMeasure MeasureLevel(const ParticleGrid& grid, const LodNode& node, int level)
{
  const int stride = 1 << level;
  LevelMeasure m;
  for (int ci = 0; ci < node.Cells[0]; ci += stride)
  {
    for (int cj = 0; cj < node.Cells[1]; cj += stride)
    {
      for (int ck = 0; ck < node.Cells[2]; ck += stride)
      {
        const int ijk[3] = { node.Origin[0] + ci, node.Origin[1] + cj, node.Origin[2] + ck };
        const glm::dvec3 base = grid.At(ijk);
        glm::dvec3 cellLo = base, cellHi = base;
        for (int c = 1; c < 8; ++c)
        {
          const int d[3] = { (c & 1) * stride, ((c >> 1) & 1) * stride, ((c >> 2) & 1) * stride };
          const glm::dvec3 corner = grid.Unwrapped(ijk, d, base);
          cellLo = glm::min(cellLo, corner);
          cellHi = glm::max(cellHi, corner);
        }
        m.Lo = glm::min(m.Lo, cellLo);
        m.Hi = glm::max(m.Hi, cellHi);
        const glm::dvec3 side = cellHi - cellLo;
        m.CellExtent = std::max(m.CellExtent, std::max(side.x, std::max(side.y, side.z)));
      }
    }
  }
  return m;
}

/// Nodes and inner nodes in a subtree of a root of `cells` cells (LodNodeHalves: all
/// children of a node have the same counts), to size the tree before it is built.
void CountSubtree(const int cells[3], std::size_t& nodes, std::size_t& inners)
{
  int halves[3];
  if (!LodNodeHalves(cells, halves))
  {
    nodes = 1;
    inners = 0;
    return;
  }
  const int child[3] = { cells[0] / halves[0], cells[1] / halves[1], cells[2] / halves[2] };
  std::size_t childNodes = 0, childInners = 0;
  CountSubtree(child, childNodes, childInners);
  const std::size_t children = static_cast<std::size_t>(halves[0] * halves[1] * halves[2]);
  nodes = 1 + children * childNodes;
  inners = 1 + children * childInners;
}

LodNode MakeNode(const int origin[3], const int cells[3], int gridLevel)
{
  LodNode node;
  for (int a = 0; a < 3; ++a)
  {
    node.Origin[a] = static_cast<std::uint16_t>(origin[a]);
    node.Cells[a] = static_cast<std::uint16_t>(cells[a]);
  }
  node.MaxLevel = static_cast<std::uint8_t>(LodNodeMaxLevel(cells, gridLevel));
  return node;
}

/// Appends the children of nodes[index] (LodNodeHalves; no halvable axis: a leaf).
void Split(LodTree& tree, std::size_t index, int gridLevel)
{
  std::vector<LodNode>& nodes = tree.Nodes;
  const LodNode parent = nodes[index];
  const int parentCells[3] = { parent.Cells[0], parent.Cells[1], parent.Cells[2] };
  int halves[3];
  if (!LodNodeHalves(parentCells, halves))
  {
    return;
  }
  LodInnerNode inner;
  inner.FirstChild = static_cast<std::int32_t>(nodes.size());
  nodes[index].Inner = static_cast<std::int32_t>(tree.Inners.size());
  nodes[index].ChildCount = static_cast<std::uint8_t>(halves[0] * halves[1] * halves[2]);
  tree.Inners.push_back(inner);
  for (int x = 0; x < halves[0]; ++x)
  {
    for (int y = 0; y < halves[1]; ++y)
    {
      for (int z = 0; z < halves[2]; ++z)
      {
        const int part[3] = { x, y, z };
        int origin[3], cells[3];
        for (int a = 0; a < 3; ++a)
        {
          cells[a] = parentCells[a] / halves[a];
          origin[a] = parent.Origin[a] + part[a] * cells[a];
        }
        nodes.push_back(MakeNode(origin, cells, gridLevel));
      }
    }
  }
}

/// Measures node `index` and its subtree, children first: levels a child can take come
/// from the children (same coarse cells, their floats already rounded, and rounding is
/// monotonic), the others from the particles.
void Measure(const ParticleGrid& grid, LodTree& tree, std::size_t index)
{
  const double infinity = std::numeric_limits<double>::infinity();
  glm::dvec3 lo(infinity), hi(-infinity);
  std::array<double, MaxLodLevels + 1> extent{};
  const LodNode node = tree.Nodes[index];
  const int firstChild = tree.FirstChild(index);
  int fromChildren = -1; // levels <= this come from the children
  if (firstChild >= 0)
  {
    fromChildren = MaxLodLevels;
    for (int c = firstChild; c < firstChild + node.ChildCount; ++c)
    {
      Measure(grid, tree, static_cast<std::size_t>(c));
      const LodNode& child = tree.Nodes[c];
      fromChildren = std::min(fromChildren, static_cast<int>(child.MaxLevel));
      lo = glm::min(lo, glm::dvec3(child.Lo));
      hi = glm::max(hi, glm::dvec3(child.Hi));
    }
    for (int l = 1; l <= std::min(fromChildren, static_cast<int>(node.MaxLevel)); ++l)
    {
      for (int c = firstChild; c < firstChild + node.ChildCount; ++c)
      {
        extent[l] = std::max(extent[l], tree.CellExtent(static_cast<std::size_t>(c), l));
      }
    }
  }
  for (int l = fromChildren + 1; l <= node.MaxLevel; ++l)
  {
    const LevelMeasure m = MeasureLevel(grid, node, l);
    extent[l] = m.CellExtent;
    lo = glm::min(lo, m.Lo);
    hi = glm::max(hi, m.Hi);
  }
  SetLodNodeMeasures(tree, index, lo, hi, extent);
}

/// Nearest and farthest depth of the AABB's corners along the view direction.
void DepthRange(const LodNode& node, const LodProjection& p, double& nearest, double& farthest)
{
  nearest = 1e300;
  farthest = -1e300;
  for (int c = 0; c < 8; ++c)
  {
    const glm::dvec3 corner((c & 1) ? node.Hi.x : node.Lo.x, (c & 2) ? node.Hi.y : node.Lo.y,
      (c & 4) ? node.Hi.z : node.Lo.z);
    const double w = glm::dot(corner - p.Eye, p.Forward);
    nearest = std::min(nearest, w);
    farthest = std::max(farthest, w);
  }
}

void Select(const LodTree& tree, int index, const LodProjection& p, double pixelError,
  std::vector<LodDrawItem>& items)
{
  const LodNode& node = tree.Nodes[index];
  const int firstChild = tree.FirstChild(static_cast<std::size_t>(index));
  const bool leaf = firstChild < 0;
  double nearest = 0.0, farthest = 0.0;
  DepthRange(node, p, nearest, farthest);
  if (!p.Parallel && nearest <= 0.0)
  {
    // Reaches the eye plane: no bound on the projection; children may be in front.
    if (leaf)
    {
      items.push_back({ index, 0 });
      return;
    }
    for (int c = firstChild; c < firstChild + node.ChildCount; ++c)
    {
      Select(tree, c, p, pixelError, items);
    }
    return;
  }
  const double nearScale = p.Parallel ? p.PixelsPerUnit : p.PixelsPerUnit / nearest;
  const double farScale = p.Parallel ? p.PixelsPerUnit : p.PixelsPerUnit / farthest;
  int level = node.MaxLevel;
  while (
    level > 0 && tree.CellExtent(static_cast<std::size_t>(index), level) * nearScale > pixelError)
  {
    --level;
  }
  if (leaf || level == node.MaxLevel ||
    tree.LeastLeafExtent(static_cast<std::size_t>(index)) * farScale > pixelError)
  {
    items.push_back({ index, level });
    return;
  }
  const std::size_t first = items.size();
  for (int c = firstChild; c < firstChild + node.ChildCount; ++c)
  {
    Select(tree, c, p, pixelError, items);
  }
  // Children that all kept the parent's level are drawn as the parent (fewer, larger draws).
  bool same = items.size() - first == static_cast<std::size_t>(node.ChildCount);
  for (std::size_t i = first; same && i < items.size(); ++i)
  {
    same = items[i].Level == level;
  }
  if (same)
  {
    items.resize(first);
    items.push_back({ index, level });
  }
}

} // namespace

bool LodNodeHalves(const int cells[3], int halves[3])
{
  bool any = false;
  for (int a = 0; a < 3; ++a)
  {
    halves[a] = cells[a] >= 4 && cells[a] % 2 == 0 ? 2 : 1;
    any = any || halves[a] == 2;
  }
  return any;
}

int LodNodeMaxLevel(const int cells[3], int gridLevel)
{
  int level = 0;
  while (level < gridLevel && cells[0] % (2 << level) == 0 && cells[1] % (2 << level) == 0 &&
    cells[2] % (2 << level) == 0)
  {
    ++level;
  }
  return level;
}

LodTree LodTreeOfBlocks(const std::vector<LodBlock>& roots, int gridLevel, const char* what)
{
  constexpr int largestCoordinate = std::numeric_limits<std::uint16_t>::max();
  std::size_t nodes = roots.size(), inners = 0;
  for (const LodBlock& root : roots)
  {
    for (int a = 0; a < 3; ++a)
    {
      if (root.Origin[a] < 0 || root.Cells[a] < 1 ||
        root.Origin[a] > largestCoordinate - root.Cells[a])
      {
        throw Error(std::string(what) + ": level of detail: a block of " +
          std::to_string(root.Cells[a]) + " cells at " + std::to_string(root.Origin[a]) +
          " passes the octree's 16-bit cell coordinates (grids up to 32767 particles per axis)");
      }
    }
    std::size_t subtreeNodes = 0, subtreeInners = 0;
    CountSubtree(root.Cells.data(), subtreeNodes, subtreeInners);
    nodes += subtreeNodes - 1;
    inners += subtreeInners;
  }
  if (nodes > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
  {
    throw Error(std::string(what) + ": level of detail: " + std::to_string(nodes) +
      " octree nodes pass the 32-bit node indices");
  }
  LodTree tree;
  tree.MaxLevel = gridLevel;
  tree.Nodes.reserve(nodes);
  tree.Inners.reserve(inners);
  tree.SubtreeEnd.reserve(roots.size());
  for (const LodBlock& root : roots)
  {
    tree.Nodes.push_back(MakeNode(root.Origin.data(), root.Cells.data(), gridLevel));
  }
  tree.RootCount = tree.Nodes.size();
  // Each root's subtree in turn, breadth first within it: the nodes appended while it is
  // split are its own.
  for (std::size_t r = 0; r < tree.RootCount; ++r)
  {
    const std::size_t first = tree.Nodes.size();
    Split(tree, r, gridLevel);
    for (std::size_t n = first; n < tree.Nodes.size(); ++n)
    {
      Split(tree, n, gridLevel);
    }
    tree.SubtreeEnd.push_back(static_cast<std::uint32_t>(tree.Nodes.size()));
  }
  return tree;
}

void SetLodNodeMeasures(LodTree& tree, std::size_t node, const glm::dvec3& lo, const glm::dvec3& hi,
  const std::array<double, MaxLodLevels + 1>& extent)
{
  LodNode& n = tree.Nodes[node];
  for (int a = 0; a < 3; ++a)
  {
    n.Lo[a] = LodFloatAtMost(lo[a]);
    n.Hi[a] = LodFloatAtLeast(hi[a]);
  }
  n.LevelOneExtent = n.MaxLevel >= 1 ? LodFloatAtLeast(extent[1]) : 0.0f;
  // Levels 2 and up: inner nodes only (a node allowing them halves, LodNodeHalves).
  for (int l = 2; l <= n.MaxLevel; ++l)
  {
    tree.Inners[static_cast<std::size_t>(n.Inner)].CoarserExtent[l - 2] =
      LodFloatAtLeast(extent[l]);
  }
}

void SetLodLeastLeafExtents(LodTree& tree)
{
  // Children come after their parent: from the last node backwards, children are done first.
  for (std::size_t n = tree.Nodes.size(); n-- > 0;)
  {
    const LodNode& node = tree.Nodes[n];
    if (node.Inner < 0)
    {
      continue;
    }
    LodInnerNode& inner = tree.Inners[static_cast<std::size_t>(node.Inner)];
    double least = std::numeric_limits<double>::infinity();
    for (int c = inner.FirstChild; c < inner.FirstChild + node.ChildCount; ++c)
    {
      least = std::min(least, tree.LeastLeafExtent(static_cast<std::size_t>(c)));
    }
    inner.LeastLeafExtent = static_cast<float>(least); // a float already
  }
}

double LodTree::CellExtent(std::size_t node, int level) const
{
  const LodNode& n = this->Nodes[node];
  return level == 1 ? n.LevelOneExtent
                    : this->Inners[static_cast<std::size_t>(n.Inner)].CoarserExtent[level - 2];
}

double LodTree::LeastLeafExtent(std::size_t node) const
{
  const LodNode& n = this->Nodes[node];
  if (n.Inner >= 0)
  {
    return this->Inners[static_cast<std::size_t>(n.Inner)].LeastLeafExtent;
  }
  return n.MaxLevel >= 1 ? n.LevelOneExtent : std::numeric_limits<double>::infinity();
}

float LodFloatAtMost(double x)
{
  float f = static_cast<float>(x);
  if (static_cast<double>(f) > x)
  {
    f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  }
  return f;
}

float LodFloatAtLeast(double x)
{
  float f = static_cast<float>(x);
  if (static_cast<double>(f) < x)
  {
    f = std::nextafter(f, std::numeric_limits<float>::infinity());
  }
  return f;
}

std::size_t LodTree::RootOf(std::size_t node) const
{
  if (node < this->RootCount)
  {
    return node;
  }
  return static_cast<std::size_t>(
    std::upper_bound(this->SubtreeEnd.begin(), this->SubtreeEnd.end(), node) -
    this->SubtreeEnd.begin());
}

std::size_t LodTree::HostBytes() const
{
  return this->Nodes.capacity() * sizeof(LodNode) + this->Inners.capacity() * sizeof(LodInnerNode) +
    this->SubtreeEnd.capacity() * sizeof(std::uint32_t);
}

int CoarsestLodLevel(const int dims[3], int maxLevels)
{
  int level = 0;
  while (level < maxLevels)
  {
    const int next = 2 << level;
    bool ok = true;
    for (int a = 0; a < 3; ++a)
    {
      ok = ok && dims[a] % next == 0 && dims[a] / next >= 2;
    }
    if (!ok)
    {
      break;
    }
    ++level;
  }
  return level;
}

LodTree BuildLodTree(const float* positions, const int dims[3], const double box[3], int rootCells)
{
  std::vector<LodBlock> roots;
  for (int i = 0; i < dims[0]; i += rootCells)
  {
    for (int j = 0; j < dims[1]; j += rootCells)
    {
      for (int k = 0; k < dims[2]; k += rootCells)
      {
        LodBlock root;
        root.Origin = { i, j, k };
        for (int a = 0; a < 3; ++a)
        {
          root.Cells[a] = std::min(rootCells, dims[a] - root.Origin[a]);
        }
        roots.push_back(root);
      }
    }
  }
  LodTree tree = LodTreeOfBlocks(roots, CoarsestLodLevel(dims, MaxLodLevels), "the particle grid");
  const ParticleGrid grid(positions, dims, box);
  StdThreadParallelFor(tree.RootCount,
    [&](std::size_t begin, std::size_t end)
    {
      for (std::size_t r = begin; r < end; ++r)
      {
        Measure(grid, tree, r);
      }
    });
  SetLodLeastLeafExtents(tree);
  return tree;
}

namespace
{

std::size_t NodeCells(const LodNode& node)
{
  return static_cast<std::size_t>(node.Cells[0]) * node.Cells[1] * node.Cells[2];
}

void AddFullResolutionItems(
  const LodTree& tree, int index, std::size_t cellLimit, std::vector<LodDrawItem>& items)
{
  const int firstChild = tree.FirstChild(static_cast<std::size_t>(index));
  const LodNode& node = tree.Nodes[static_cast<std::size_t>(index)];
  if (firstChild < 0 || NodeCells(node) <= cellLimit)
  {
    items.push_back({ index, 0 });
    return;
  }
  for (int c = firstChild; c < firstChild + node.ChildCount; ++c)
  {
    AddFullResolutionItems(tree, c, cellLimit, items);
  }
}

} // namespace

std::vector<LodDrawItem> FullResolutionItems(const LodTree& tree, std::size_t maxItems)
{
  std::size_t cells = 0;
  for (std::size_t r = 0; r < tree.RootCount; ++r)
  {
    cells += NodeCells(tree.Nodes[r]);
  }
  const std::size_t cellLimit =
    std::max(MinFullResolutionItemCells, cells / std::max<std::size_t>(maxItems, 1));
  std::vector<LodDrawItem> items;
  for (std::size_t r = 0; r < tree.RootCount; ++r)
  {
    AddFullResolutionItems(tree, static_cast<int>(r), cellLimit, items);
  }
  return items;
}

std::vector<LodDrawItem> SelectLod(
  const LodTree& tree, const LodProjection& projection, double pixelError)
{
  std::vector<LodDrawItem> items;
  for (std::size_t r = 0; r < tree.RootCount; ++r)
  {
    Select(tree, static_cast<int>(r), projection, pixelError, items);
  }
  return items;
}

} // namespace darksheet
