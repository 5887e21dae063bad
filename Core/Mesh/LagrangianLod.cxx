#include "Core/Mesh/LagrangianLod.h"

#include "Core/Mesh/LagrangianGrid.h"

#include "Core/Common/Parallel.h"

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <cmath>

namespace darksheet
{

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

/// The largest l <= gridLevel with 2^l dividing every cell count.
int NodeMaxLevel(const int cells[3], int gridLevel)
{
  int level = 0;
  while (level < gridLevel && cells[0] % (2 << level) == 0 && cells[1] % (2 << level) == 0 &&
    cells[2] % (2 << level) == 0)
  {
    ++level;
  }
  return level;
}

/// Appends the children of nodes[index] (LodNodeHalves; no halvable axis: a leaf).
void Split(std::vector<LodNode>& nodes, std::size_t index, int gridLevel)
{
  const LodNode parent = nodes[index];
  int halves[3];
  if (!LodNodeHalves(parent.Cells, halves))
  {
    return;
  }
  nodes[index].FirstChild = static_cast<int>(nodes.size());
  nodes[index].ChildCount = halves[0] * halves[1] * halves[2];
  for (int x = 0; x < halves[0]; ++x)
  {
    for (int y = 0; y < halves[1]; ++y)
    {
      for (int z = 0; z < halves[2]; ++z)
      {
        LodNode child;
        const int part[3] = { x, y, z };
        for (int a = 0; a < 3; ++a)
        {
          child.Cells[a] = parent.Cells[a] / halves[a];
          child.Origin[a] = parent.Origin[a] + part[a] * child.Cells[a];
        }
        child.MaxLevel = NodeMaxLevel(child.Cells, gridLevel);
        nodes.push_back(child);
      }
    }
  }
}

/// Fills CellExtent, AABB and LeastLeafExtent of nodes[index] and its subtree, children first:
/// levels a child can take come from the children (same coarse cells), the others are
/// measured from the particles.
void Measure(const ParticleGrid& grid, std::vector<LodNode>& nodes, int index)
{
  LodNode& node = nodes[index];
  int fromChildren = -1; // levels <= this come from the children
  if (node.FirstChild >= 0)
  {
    fromChildren = MaxLodLevels;
    node.Lo = glm::dvec3(1e300);
    node.Hi = glm::dvec3(-1e300);
    node.LeastLeafExtent = 1e300;
    for (int c = node.FirstChild; c < node.FirstChild + node.ChildCount; ++c)
    {
      Measure(grid, nodes, c);
      const LodNode& child = nodes[c];
      fromChildren = std::min(fromChildren, child.MaxLevel);
      node.Lo = glm::min(node.Lo, child.Lo);
      node.Hi = glm::max(node.Hi, child.Hi);
      node.LeastLeafExtent = std::min(node.LeastLeafExtent, child.LeastLeafExtent);
    }
    for (int l = 0; l <= std::min(fromChildren, node.MaxLevel); ++l)
    {
      for (int c = node.FirstChild; c < node.FirstChild + node.ChildCount; ++c)
      {
        node.CellExtent[l] = std::max(node.CellExtent[l], nodes[c].CellExtent[l]);
      }
    }
  }
  else
  {
    node.Lo = glm::dvec3(1e300);
    node.Hi = glm::dvec3(-1e300);
  }
  for (int l = fromChildren + 1; l <= node.MaxLevel; ++l)
  {
    const LevelMeasure m = MeasureLevel(grid, node, l);
    node.CellExtent[l] = m.CellExtent;
    node.Lo = glm::min(node.Lo, m.Lo);
    node.Hi = glm::max(node.Hi, m.Hi);
  }
  if (node.FirstChild < 0)
  {
    node.LeastLeafExtent = node.MaxLevel >= 1 ? node.CellExtent[1] : 1e300;
  }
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
  const bool leaf = node.FirstChild < 0;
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
    for (int c = node.FirstChild; c < node.FirstChild + node.ChildCount; ++c)
    {
      Select(tree, c, p, pixelError, items);
    }
    return;
  }
  const double nearScale = p.Parallel ? p.PixelsPerUnit : p.PixelsPerUnit / nearest;
  const double farScale = p.Parallel ? p.PixelsPerUnit : p.PixelsPerUnit / farthest;
  int level = node.MaxLevel;
  while (level > 0 && node.CellExtent[level] * nearScale > pixelError)
  {
    --level;
  }
  if (leaf || level == node.MaxLevel || node.LeastLeafExtent * farScale > pixelError)
  {
    items.push_back({ index, level });
    return;
  }
  const std::size_t first = items.size();
  for (int c = node.FirstChild; c < node.FirstChild + node.ChildCount; ++c)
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
  LodTree tree;
  tree.MaxLevel = CoarsestLodLevel(dims, MaxLodLevels);
  for (int i = 0; i < dims[0]; i += rootCells)
  {
    for (int j = 0; j < dims[1]; j += rootCells)
    {
      for (int k = 0; k < dims[2]; k += rootCells)
      {
        LodNode root;
        const int origin[3] = { i, j, k };
        for (int a = 0; a < 3; ++a)
        {
          root.Origin[a] = origin[a];
          root.Cells[a] = std::min(rootCells, dims[a] - origin[a]);
        }
        root.MaxLevel = NodeMaxLevel(root.Cells, tree.MaxLevel);
        tree.Nodes.push_back(root);
      }
    }
  }
  tree.RootCount = tree.Nodes.size();
  for (std::size_t n = 0; n < tree.Nodes.size(); ++n)
  {
    Split(tree.Nodes, n, tree.MaxLevel);
  }
  const ParticleGrid grid(positions, dims, box);
  StdThreadParallelFor(tree.RootCount,
    [&](std::size_t begin, std::size_t end)
    {
      for (std::size_t r = begin; r < end; ++r)
      {
        Measure(grid, tree.Nodes, static_cast<int>(r));
      }
    });
  return tree;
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
