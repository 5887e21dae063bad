// DarkSheet GL engine: see LagrangianBoxTable.h.
#include "LagrangianBoxTable.h"

#include "Core/Common/Error.h"
#include "Core/Mesh/LagrangianGrid.h"
#include "Core/Mesh/PhaseSpaceMesh.h"

#include <glm/common.hpp>

#include <cmath>
#include <string>

namespace darksheet
{
namespace
{

[[noreturn]] void Fail(const std::string& what)
{
  throw Error("Lagrangian box set: " + what);
}

std::string BoxName(std::size_t box)
{
  return "box " + std::to_string(box);
}

void CheckSet(const LagrangianBoxSet& set)
{
  for (int a = 0; a < 3; ++a)
  {
    if (set.Grid.Dims[a] < 1)
    {
      Fail("the Lagrangian grid has no points along axis " + std::to_string(a));
    }
    if (!(set.BoxSize[a] > 0.0) || !std::isfinite(set.BoxSize[a]))
    {
      Fail("the periodic box size must be positive along every axis");
    }
  }
  if (!(set.TetMass > 0.0) || !std::isfinite(set.TetMass))
  {
    Fail("the tet mass must be positive (constant particle masses only)");
  }
  const std::size_t boxes = set.Boxes.size();
  if (set.FirstPoint.size() != boxes + 1 || set.FirstTet.size() != boxes + 1)
  {
    Fail("FirstPoint and FirstTet need one entry per box and one more (" +
      std::to_string(boxes + 1) + "), have " + std::to_string(set.FirstPoint.size()) + " and " +
      std::to_string(set.FirstTet.size()));
  }
  if (set.FirstPoint[0] != 0 || set.FirstTet[0] != 0)
  {
    Fail("FirstPoint and FirstTet must start at 0");
  }
  for (std::size_t b = 0; b < boxes; ++b)
  {
    const LagrangianBox& box = set.Boxes[b];
    for (int a = 0; a < 3; ++a)
    {
      if (box.Cells[a] < 1 || box.Cells[a] > set.Grid.Dims[a] || box.CellOrigin[a] < 0 ||
        box.CellOrigin[a] >= set.Grid.Dims[a])
      {
        Fail(BoxName(b) + " has origin " + std::to_string(box.CellOrigin[a]) + " and " +
          std::to_string(box.Cells[a]) + " cells along axis " + std::to_string(a) +
          ", outside the grid of " + std::to_string(set.Grid.Dims[a]));
      }
    }
    if (set.FirstPoint[b + 1] != set.FirstPoint[b] + box.PointCount() ||
      set.FirstTet[b + 1] != set.FirstTet[b] + TetsPerCell * box.CellCount())
    {
      Fail(BoxName(b) + "'s FirstPoint / FirstTet entries do not follow from its " +
        std::to_string(box.PointCount()) + " points and " +
        std::to_string(TetsPerCell * box.CellCount()) + " tets");
    }
  }
  if (set.Points.size() != 3 * set.FirstPoint.back())
  {
    Fail("the boxes hold " + std::to_string(set.FirstPoint.back()) + " points, Points has " +
      std::to_string(set.Points.size()) + " floats (need 3 per point)");
  }
}

/// The bounds of the unwrapped corners of every cell of box `b`: each cell's corners
/// unwrapped next to its base point by the serial mesh's rule (PeriodicShift, the shifted
/// coordinate rounded to float), as the shaders build them.
void CellBounds(const LagrangianBoxSet& set, std::size_t b, glm::dvec3& lo, glm::dvec3& hi)
{
  const LagrangianBox& box = set.Boxes[b];
  const float* points = set.Points.data() + 3 * set.FirstPoint[b];
  const int ny = box.Cells[1] + 1, nz = box.Cells[2] + 1;
  const auto at = [points, ny, nz](int i, int j, int k)
  { return points + 3 * ((static_cast<std::size_t>(i) * ny + j) * nz + k); };
  double spacing[3];
  for (int a = 0; a < 3; ++a)
  {
    spacing[a] = set.BoxSize[a] / set.Grid.Dims[a];
  }
  lo = glm::dvec3(1e300);
  hi = glm::dvec3(-1e300);
  for (int i = 0; i < box.Cells[0]; ++i)
  {
    for (int j = 0; j < box.Cells[1]; ++j)
    {
      for (int k = 0; k < box.Cells[2]; ++k)
      {
        const float* base = at(i, j, k);
        for (int c = 0; c < 8; ++c)
        {
          const int d[3] = { c & 1, (c >> 1) & 1, (c >> 2) & 1 };
          const float* corner = at(i + d[0], j + d[1], k + d[2]);
          for (int a = 0; a < 3; ++a)
          {
            double x = corner[a];
            const double shift = PeriodicShift(base[a] + d[a] * spacing[a], x, set.BoxSize[a]);
            if (shift != 0.0)
            {
              x = static_cast<float>(x + shift * set.BoxSize[a]);
            }
            lo[a] = std::min(lo[a], x);
            hi[a] = std::max(hi[a], x);
          }
        }
      }
    }
  }
}

} // namespace

BoxTable MakeBoxTable(const LagrangianBoxSet& boxes)
{
  CheckSet(boxes);
  BoxTable table;
  table.Boxes.resize(boxes.Boxes.size());
  table.Points = boxes.FirstPoint.back();
  table.Tets = boxes.FirstTet.back();
  table.Lo = glm::dvec3(1e300);
  table.Hi = glm::dvec3(-1e300);
  for (std::size_t b = 0; b < boxes.Boxes.size(); ++b)
  {
    BoxTableEntry& entry = table.Boxes[b];
    entry.CellOrigin = boxes.Boxes[b].CellOrigin;
    entry.Cells = boxes.Boxes[b].Cells;
    entry.FirstPoint = boxes.FirstPoint[b];
    entry.FirstTet = boxes.FirstTet[b];
    CellBounds(boxes, b, entry.Lo, entry.Hi);
    table.Lo = glm::min(table.Lo, entry.Lo);
    table.Hi = glm::max(table.Hi, entry.Hi);
  }
  if (table.Boxes.empty())
  {
    table.Lo = table.Hi = glm::dvec3(0.0);
  }
  return table;
}

} // namespace darksheet
