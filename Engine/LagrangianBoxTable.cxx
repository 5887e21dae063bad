// DarkSheet GL engine: see LagrangianBoxTable.h.
#include "LagrangianBoxTable.h"

#include "Core/Common/Error.h"
#include "Core/Mesh/PhaseSpaceMesh.h"

#include <glm/common.hpp>

#include <algorithm>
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
  const auto bad = std::find_if_not(
    set.Points.begin(), set.Points.end(), [](float x) { return std::isfinite(x); });
  if (bad != set.Points.end())
  {
    const std::size_t point = static_cast<std::size_t>(bad - set.Points.begin()) / 3;
    const std::size_t box = static_cast<std::size_t>(
      std::upper_bound(set.FirstPoint.begin(), set.FirstPoint.end(), point) -
      set.FirstPoint.begin() - 1);
    Fail(BoxName(box) + " has a position that is not finite (its point " +
      std::to_string(point - set.FirstPoint[box]) + ")");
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
    // The serial mesh's unwrapping of each cell's corners, as the shaders build them.
    const std::array<double, 6> bounds = UnwrappedBounds(boxes, b);
    entry.Lo = glm::dvec3(bounds[0], bounds[2], bounds[4]);
    entry.Hi = glm::dvec3(bounds[1], bounds[3], bounds[5]);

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
