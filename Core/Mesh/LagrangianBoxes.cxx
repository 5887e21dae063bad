#include "Core/Mesh/LagrangianBoxes.h"

#include "Core/Common/Error.h"
#include "Core/Mesh/PhaseSpaceMesh.h"
#include "Core/Mesh/TetMeshView.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <sstream>
#include <string>

namespace darksheet
{

namespace
{

/// Index of point (i, j, k) of a box with `cells` cells per axis (see the header).
std::size_t BoxPointIndex(const std::array<int, 3>& cells, int i, int j, int k)
{
  return (static_cast<std::size_t>(i) * (cells[1] + 1) + j) * (cells[2] + 1) + k;
}

/// The cell (i, j, k) of a box's local cell index (i * b + j) * c + k.
std::array<int, 3> BoxCell(const std::array<int, 3>& cells, std::size_t cell)
{
  const std::size_t bc = static_cast<std::size_t>(cells[1]) * cells[2];
  return { static_cast<int>(cell / bc), static_cast<int>((cell / cells[2]) % cells[1]),
    static_cast<int>(cell % cells[2]) };
}

/// The shift rule's inputs that do not change from tet to tet: the Lagrangian spacing per
/// axis and the box.
struct UnwrapRule
{
  double Spacing[3];
  double Box[3];

  explicit UnwrapRule(const LagrangianBoxSet& boxes)
  {
    for (int a = 0; a < 3; ++a)
    {
      this->Box[a] = boxes.BoxSize[a];
      this->Spacing[a] = boxes.BoxSize[a] / boxes.Grid.Dims[a];
    }
  }
  UnwrapRule(const double spacing[3], const double box[3])
  {
    for (int a = 0; a < 3; ++a)
    {
      this->Box[a] = box[a];
      this->Spacing[a] = spacing[a];
    }
  }

  /// The whole boxes (PeriodicShift) that bring `corner`, at Lagrangian offset bits
  /// `offset` (dx + 2 dy + 4 dz) from the cell's base corner, where that offset puts it.
  /// The expected coordinate is the base's float plus the spacing, added in double, as the
  /// serial mesh's CornerShift has it.
  void Shift(const float* base, const float* corner, int offset, double shift[3]) const
  {
    for (int a = 0; a < 3; ++a)
    {
      const double spacing = (offset >> a) & 1 ? this->Spacing[a] : 0.0;
      shift[a] = PeriodicShift(base[a] + spacing, corner[a], this->Box[a]);
    }
  }

  /// The corner unwrapped: unmoved (the particle itself) when no axis shifts, otherwise
  /// the serial mesh's periodic copy, every axis rounded from double as FillPoints does.
  void Unwrap(const float* base, const float* corner, int offset, float out[3]) const
  {
    double shift[3];
    this->Shift(base, corner, offset, shift);
    if (shift[0] == 0.0 && shift[1] == 0.0 && shift[2] == 0.0)
    {
      std::copy_n(corner, 3, out);
      return;
    }
    for (int a = 0; a < 3; ++a)
    {
      out[a] = static_cast<float>(corner[a] + shift[a] * this->Box[a]);
    }
  }
};

/// The xyz of corner `offset` (dx + 2 dy + 4 dz) of cell (i, j, k) of a box, as stored.
const float* RawCorner(const float* points, const std::array<int, 3>& cells,
  const std::array<int, 3>& cell, int offset)
{
  return points +
    3 * BoxPointIndex(cells, cell[0] + (offset & 1), cell[1] + ((offset >> 1) & 1),
          cell[2] + ((offset >> 2) & 1));
}

/// Calls visit(ijk, corners) for every cell of box `box`: the cell's (i, j, k) in the box
/// and the raw xyz of its 8 corners (by offset dx + 2 dy + 4 dz; corners[0] is the base).
template <typename Visit>
void ForEachBoxCell(const LagrangianBoxSet& boxes, std::size_t box, Visit&& visit)
{
  const LagrangianBox& b = boxes.Boxes[box];
  const float* points = boxes.Points.data() + 3 * boxes.FirstPoint[box];
  for (std::size_t cell = 0; cell < b.CellCount(); ++cell)
  {
    const std::array<int, 3> ijk = BoxCell(b.Cells, cell);
    const float* corners[8];
    for (int offset = 0; offset < 8; ++offset)
    {
      corners[offset] = RawCorner(points, b.Cells, ijk, offset);
    }
    visit(ijk, corners);
  }
}

/// The 8 corners of one cell (raw xyz by offset, as ForEachBoxCell gives them) unwrapped
/// around its base corner: the same floats CellTetCorners makes for each of its tets.
void UnwrapCell(const UnwrapRule& rule, const float* const corners[8], float unwrapped[8][3])
{
  for (int offset = 0; offset < 8; ++offset)
  {
    rule.Unwrap(corners[0], corners[offset], offset, unwrapped[offset]);
  }
}

/// Widens `bounds` (x0, x1, y0, y1, z0, z1) by the unwrapped corners of one cell.
void AddUnwrappedCell(
  const UnwrapRule& rule, const float* const corners[8], std::array<double, 6>& bounds)
{
  float unwrapped[8][3];
  UnwrapCell(rule, corners, unwrapped);
  for (const float* corner : unwrapped)
  {
    for (int a = 0; a < 3; ++a)
    {
      bounds[2 * a] = std::min(bounds[2 * a], static_cast<double>(corner[a]));
      bounds[2 * a + 1] = std::max(bounds[2 * a + 1], static_cast<double>(corner[a]));
    }
  }
}

/// The 4 unwrapped corners of split `split` of cell `cell` of box `box`.
void CellTetCorners(const LagrangianBoxSet& boxes, const UnwrapRule& rule, std::size_t box,
  std::size_t cell, int split, float corners[4][3])
{
  const std::array<int, 3>& cells = boxes.Boxes[box].Cells;
  const float* points = boxes.Points.data() + 3 * boxes.FirstPoint[box];
  const std::array<int, 3> ijk = BoxCell(cells, cell);
  const float* base = RawCorner(points, cells, ijk, 0);
  std::copy_n(base, 3, corners[0]);
  for (int v = 1; v < 4; ++v)
  {
    const int offset = TetCorners[split][v];
    rule.Unwrap(base, RawCorner(points, cells, ijk, offset), offset, corners[v]);
  }
}

/// PhaseSpaceTessellation::FillCells's density floor: MinimumRelativeTetVolume of the
/// whole grid's Lagrangian cell / 6, in its arithmetic.
double MinimumTetVolume(const LagrangianBoxSet& boxes)
{
  const double cellVolume = boxes.BoxSize[0] * boxes.BoxSize[1] * boxes.BoxSize[2] /
    static_cast<double>(boxes.Grid.NumberOfPoints());
  return MinimumRelativeTetVolume * cellVolume / TetsPerCell;
}

float DensityOfCorners(double tetMass, double minimumVolume, const float corners[4][3])
{
  const double volume = SignedTetVolume(corners[0], corners[1], corners[2], corners[3]);
  return static_cast<float>(tetMass / std::max(std::abs(volume), minimumVolume));
}

float DensityOfCorners(const LagrangianBoxSet& boxes, const float corners[4][3])
{
  return DensityOfCorners(boxes.TetMass, MinimumTetVolume(boxes), corners);
}

void CheckTetIndex(const LagrangianBoxSet& boxes, std::size_t tet)
{
  if (tet >= boxes.NumberOfTets())
  {
    throw Error("Lagrangian boxes: tet " + std::to_string(tet) + " out of range for " +
      std::to_string(boxes.NumberOfTets()) + " tets");
  }
}

/// The serial mesh's checks: a positive box and at least 2 grid points per axis, and an
/// x slab of the grid with a ghost plane unless it is the whole grid.
void CheckSlab(const LagrangianGrid& grid, const LagrangianBlock& block, const double boxSize[3])
{
  for (int a = 0; a < 3; ++a)
  {
    if (!(boxSize[a] > 0.0) || !std::isfinite(boxSize[a]) || grid.Dims[a] < 2)
    {
      throw Error("Lagrangian boxes: need a positive, finite box size and at least 2 grid "
                  "points per axis");
    }
  }
  const bool slab = block.CellBegin[1] == 0 && block.CellBegin[2] == 0 &&
    block.CellEnd[1] == grid.Dims[1] && block.CellEnd[2] == grid.Dims[2] &&
    block.CellBegin[0] >= 0 && block.CellEnd[0] <= grid.Dims[0] &&
    block.HasGhostPlane == (!block.Empty() && block.OwnedPlanes() < grid.Dims[0]);
  if (!slab)
  {
    throw Error("Lagrangian boxes: a block must be an x slab of the Lagrangian grid, with a "
                "ghost plane unless it is the whole grid");
  }
}

/// Throws, as the serial mesh does, when a corner of a box's cells lies more than a box
/// from where its Lagrangian offset puts it (positions not wrapped, or not finite): the
/// shift rule would not give the serial mesh's tets.
void CheckShifts(const LagrangianBoxSet& boxes, std::size_t box)
{
  const UnwrapRule rule(boxes);
  const LagrangianBox& b = boxes.Boxes[box];
  ForEachBoxCell(boxes, box,
    [&](const std::array<int, 3>& ijk, const float* const corners[8])
    {
      for (int offset = 0; offset < 8; ++offset)
      {
        double shift[3];
        rule.Shift(corners[0], corners[offset], offset, shift);
        for (int a = 0; a < 3; ++a)
        {
          if (!(shift[a] >= -1.0 && shift[a] <= 1.0))
          {
            std::ostringstream msg;
            msg << "Lagrangian boxes: the corners of Lagrangian cell ("
                << ijk[0] + b.CellOrigin[0] << ", " << ijk[1] + b.CellOrigin[1] << ", "
                << ijk[2] + b.CellOrigin[2]
                << ") are more than a box apart or not finite; positions are not wrapped "
                   "into the box";
            throw Error(msg.str());
          }
        }
      }
    });
}

// ---- Serialization: per box a tag, its origin and cells (int32 each), then its points. ----

constexpr std::uint32_t BoxTag = 0x584f424cu; // "LBOX" in little-endian bytes
constexpr std::size_t BoxHeaderBytes = sizeof(std::uint32_t) + 6 * sizeof(std::int32_t);

template <typename T>
void AppendBytes(std::vector<char>& out, const T* values, std::size_t count)
{
  const char* bytes = reinterpret_cast<const char*>(values);
  out.insert(out.end(), bytes, bytes + count * sizeof(T));
}

/// Reads one box header at `offset` and checks it against the receiving set's grid.
LagrangianBox ParseBoxHeader(
  const std::vector<char>& bytes, std::size_t offset, const LagrangianGrid& grid)
{
  auto fail = [&](const std::string& why)
  {
    throw Error("Lagrangian boxes: received box bytes do not parse at byte " +
      std::to_string(offset) + " of " + std::to_string(bytes.size()) + ": " + why);
  };
  if (bytes.size() - offset < BoxHeaderBytes)
  {
    fail("truncated box header");
  }
  std::uint32_t tag;
  std::int32_t fields[6];
  std::memcpy(&tag, bytes.data() + offset, sizeof(tag));
  std::memcpy(fields, bytes.data() + offset + sizeof(tag), sizeof(fields));
  if (tag != BoxTag)
  {
    fail("no box tag");
  }
  LagrangianBox box;
  for (int a = 0; a < 3; ++a)
  {
    box.CellOrigin[a] = fields[a];
    box.Cells[a] = fields[3 + a];
    if (box.CellOrigin[a] < 0 || box.CellOrigin[a] >= grid.Dims[a] || box.Cells[a] < 1 ||
      box.Cells[a] > grid.Dims[a])
    {
      fail("box origin or cells outside the " + std::to_string(grid.Dims[0]) + " x " +
        std::to_string(grid.Dims[1]) + " x " + std::to_string(grid.Dims[2]) + " grid");
    }
  }
  const std::size_t pointBytes = 3 * sizeof(float) * box.PointCount();
  if (bytes.size() - offset - BoxHeaderBytes < pointBytes)
  {
    fail("truncated box points");
  }
  return box;
}

} // namespace

void LagrangianBoxSet::Append(const LagrangianBox& box, const float* xyz)
{
  if (this->FirstPoint.empty())
  {
    this->FirstPoint.push_back(0);
    this->FirstTet.push_back(0);
  }
  this->Boxes.push_back(box);
  this->Points.insert(this->Points.end(), xyz, xyz + 3 * box.PointCount());
  this->FirstPoint.push_back(this->NumberOfPoints());
  this->FirstTet.push_back(this->FirstTet.back() + TetsPerCell * box.CellCount());
}

std::vector<LagrangianBox> CutIntoBoxes(
  const LagrangianGrid& grid, const LagrangianBlock& block, int edgeCells)
{
  if (edgeCells < 1)
  {
    throw Error("Lagrangian boxes: the box edge must be at least 1 cell, got " +
      std::to_string(edgeCells));
  }
  std::vector<LagrangianBox> boxes;
  if (block.Empty())
  {
    return boxes;
  }
  // Per axis the box starts and sizes: full edges, the last box the remainder.
  std::array<std::vector<std::array<int, 2>>, 3> spans;
  for (int a = 0; a < 3; ++a)
  {
    for (int begin = block.CellBegin[a]; begin < block.CellEnd[a]; begin += edgeCells)
    {
      spans[a].push_back({ begin % grid.Dims[a], std::min(edgeCells, block.CellEnd[a] - begin) });
    }
  }
  for (const auto& x : spans[0])
  {
    for (const auto& y : spans[1])
    {
      for (const auto& z : spans[2])
      {
        LagrangianBox box;
        box.CellOrigin = { x[0], y[0], z[0] };
        box.Cells = { x[1], y[1], z[1] };
        boxes.push_back(box);
      }
    }
  }
  return boxes;
}

LagrangianBoxSet BoxesOfBlock(const float* blockPositions, const LagrangianGrid& grid,
  const LagrangianBlock& block, const double boxSize[3], double particleMass, int edgeCells)
{
  CheckSlab(grid, block, boxSize);
  LagrangianBoxSet set;
  set.Grid = grid;
  set.BoxSize = { boxSize[0], boxSize[1], boxSize[2] };
  // FillCells sums its 4 vertex masses and divides by 4 * 6: the same here, so that the
  // densities match it bit for bit (4 m / 24 need not be m / 6 to the last bit).
  double vertexMasses = 0.0;
  for (int v = 0; v < 4; ++v)
  {
    vertexMasses += particleMass;
  }
  set.TetMass = vertexMasses / (4.0 * TetsPerCell);
  set.FirstPoint.push_back(0);
  set.FirstTet.push_back(0);

  const std::vector<LagrangianBox> boxes = CutIntoBoxes(grid, block, edgeCells);
  const int nx = grid.Dims[0], ny = grid.Dims[1], nz = grid.Dims[2];
  std::vector<float> xyz;
  for (const LagrangianBox& box : boxes)
  {
    xyz.resize(3 * box.PointCount());
    std::size_t point = 0;
    for (int i = 0; i <= box.Cells[0]; ++i)
    {
      // Block planes: owned planes from CellBegin, the ghost plane after them; the whole
      // grid's plane nx is its plane 0.
      const int plane = (box.CellOrigin[0] + i - block.CellBegin[0] + nx) % nx;
      for (int j = 0; j <= box.Cells[1]; ++j)
      {
        const int y = (box.CellOrigin[1] + j) % ny;
        for (int k = 0; k <= box.Cells[2]; ++k, ++point)
        {
          const int z = (box.CellOrigin[2] + k) % nz;
          const std::size_t local = (static_cast<std::size_t>(plane) * ny + y) * nz + z;
          std::copy_n(blockPositions + 3 * local, 3, &xyz[3 * point]);
        }
      }
    }
    set.Append(box, xyz.data());
    CheckShifts(set, set.Boxes.size() - 1);
  }
  return set;
}

std::size_t BoxOfTet(const LagrangianBoxSet& boxes, std::size_t tet)
{
  CheckTetIndex(boxes, tet);
  // The last box whose first tet is <= tet (boxes are never empty).
  return static_cast<std::size_t>(
    std::upper_bound(boxes.FirstTet.begin(), boxes.FirstTet.end(), tet) - boxes.FirstTet.begin() -
    1);
}

float BoxTetCornersAndDensity(
  const LagrangianBoxSet& boxes, std::size_t box, std::size_t boxTet, float corners[4][3])
{
  CellTetCorners(boxes, UnwrapRule(boxes), box, boxTet / TetsPerCell,
    static_cast<int>(boxTet % TetsPerCell), corners);
  return DensityOfCorners(boxes, corners);
}

void TetCornerPositions(const LagrangianBoxSet& boxes, std::size_t tet, float corners[4][3])
{
  const std::size_t box = BoxOfTet(boxes, tet);
  const std::size_t boxTet = tet - boxes.FirstTet[box];
  CellTetCorners(boxes, UnwrapRule(boxes), box, boxTet / TetsPerCell,
    static_cast<int>(boxTet % TetsPerCell), corners);
}

float TetDensity(const LagrangianBoxSet& boxes, std::size_t tet)
{
  float corners[4][3];
  TetCornerPositions(boxes, tet, corners);
  return DensityOfCorners(boxes, corners);
}

std::array<double, 6> UnwrappedBounds(const LagrangianBoxSet& boxes, std::size_t box)
{
  if (box >= boxes.Boxes.size())
  {
    throw Error("Lagrangian boxes: box " + std::to_string(box) + " out of range for " +
      std::to_string(boxes.Boxes.size()) + " boxes");
  }
  constexpr double inf = std::numeric_limits<double>::infinity();
  std::array<double, 6> bounds{ inf, -inf, inf, -inf, inf, -inf };
  const UnwrapRule rule(boxes);
  ForEachBoxCell(boxes, box, [&](const std::array<int, 3>&, const float* const corners[8])
    { AddUnwrappedCell(rule, corners, bounds); });
  return bounds;
}

BoxTetGeometry::BoxTetGeometry(const LagrangianBoxSet& boxes)
  : Boxes(&boxes)
  , MinimumVolume(MinimumTetVolume(boxes))
{
  const UnwrapRule rule(boxes);
  std::copy_n(rule.Spacing, 3, this->Spacing);
  std::copy_n(rule.Box, 3, this->Box);
}

std::size_t BoxTetGeometry::BoxOfTet(std::size_t tet, std::size_t hint) const
{
  const std::vector<std::size_t>& first = this->Boxes->FirstTet;
  for (std::size_t box = hint; box < hint + 2 && box + 1 < first.size(); ++box)
  {
    if (first[box] <= tet && tet < first[box + 1])
    {
      return box;
    }
  }
  return static_cast<std::size_t>(
    std::upper_bound(first.begin(), first.end(), tet) - first.begin() - 1);
}

float BoxTetGeometry::Tet(std::size_t box, std::size_t boxTet, float corners[4][3]) const
{
  CellTetCorners(*this->Boxes, UnwrapRule(this->Spacing, this->Box), box, boxTet / TetsPerCell,
    static_cast<int>(boxTet % TetsPerCell), corners);
  return DensityOfCorners(this->Boxes->TetMass, this->MinimumVolume, corners);
}

std::array<float, 2> TetDensityRange(const LagrangianBoxSet& boxes, const ParallelFor& parallelFor)
{
  constexpr float inf = std::numeric_limits<float>::infinity();
  std::array<float, 2> range{ inf, -inf };
  std::mutex merge;
  const UnwrapRule rule(boxes);
  const double minimumVolume = MinimumTetVolume(boxes);
  parallelFor(boxes.Boxes.size(),
    [&](std::size_t begin, std::size_t end)
    {
      float least = inf, greatest = -inf;
      for (std::size_t box = begin; box < end; ++box)
      {
        // Each cell's corners unwrapped once for its 6 tets.
        ForEachBoxCell(boxes, box,
          [&](const std::array<int, 3>&, const float* const raw[8])
          {
            float unwrapped[8][3];
            UnwrapCell(rule, raw, unwrapped);
            for (int split = 0; split < TetsPerCell; ++split)
            {
              float corners[4][3];
              for (int v = 0; v < 4; ++v)
              {
                std::copy_n(unwrapped[TetCorners[split][v]], 3, corners[v]);
              }
              const float density = DensityOfCorners(boxes.TetMass, minimumVolume, corners);
              least = std::min(least, density);
              greatest = std::max(greatest, density);
            }
          });
      }
      const std::lock_guard<std::mutex> lock(merge);
      range[0] = std::min(range[0], least);
      range[1] = std::max(range[1], greatest);
    });
  return range;
}

TetMeshView ViewOfBoxes(const LagrangianBoxSet& boxes)
{
  TetMeshView view;
  view.Boxes = &boxes;
  view.NumberOfTets = boxes.NumberOfTets();
  return view;
}

std::vector<std::array<double, 6>> UnwrappedPartBounds(
  const LagrangianBoxSet& boxes, std::size_t box, std::vector<std::size_t>* cellCounts)
{
  const std::array<double, 6> whole = UnwrappedBounds(boxes, box);
  bool split[3];
  for (int a = 0; a < 3; ++a)
  {
    split[a] = whole[2 * a + 1] - whole[2 * a] > 0.5 * boxes.BoxSize[a];
  }
  constexpr double inf = std::numeric_limits<double>::infinity();
  std::array<std::array<double, 6>, 8> parts;
  parts.fill({ inf, -inf, inf, -inf, inf, -inf });
  std::array<std::size_t, 8> cells{};
  const UnwrapRule rule(boxes);
  ForEachBoxCell(boxes, box,
    [&](const std::array<int, 3>&, const float* const corners[8])
    {
      int part = 0;
      for (int a = 0; a < 3; ++a)
      {
        part |= split[a] && corners[0][a] >= 0.5 * boxes.BoxSize[a] ? 1 << a : 0;
      }
      ++cells[part];
      AddUnwrappedCell(rule, corners, parts[part]);
    });
  std::vector<std::array<double, 6>> result;
  if (cellCounts)
  {
    cellCounts->clear();
  }
  for (int part = 0; part < 8; ++part)
  {
    if (cells[part] > 0)
    {
      result.push_back(parts[part]);
      if (cellCounts)
      {
        cellCounts->push_back(cells[part]);
      }
    }
  }
  return result;
}

void AppendSerializedBox(const LagrangianBoxSet& boxes, std::size_t box, std::vector<char>& out)
{
  if (box >= boxes.Boxes.size())
  {
    throw Error("Lagrangian boxes: box " + std::to_string(box) + " out of range for " +
      std::to_string(boxes.Boxes.size()) + " boxes");
  }
  const LagrangianBox& b = boxes.Boxes[box];
  const std::int32_t fields[6] = { b.CellOrigin[0], b.CellOrigin[1], b.CellOrigin[2], b.Cells[0],
    b.Cells[1], b.Cells[2] };
  AppendBytes(out, &BoxTag, 1);
  AppendBytes(out, fields, 6);
  AppendBytes(out, boxes.Points.data() + 3 * boxes.FirstPoint[box], 3 * b.PointCount());
}

void AppendDeserializedBoxes(const std::vector<char>& bytes, LagrangianBoxSet& boxes)
{
  // Every header is checked before anything is appended, so bad bytes leave the set as it
  // was.
  std::vector<std::pair<LagrangianBox, std::size_t>> parsed; // box, offset of its points
  std::size_t offset = 0;
  while (offset < bytes.size())
  {
    const LagrangianBox box = ParseBoxHeader(bytes, offset, boxes.Grid);
    parsed.emplace_back(box, offset + BoxHeaderBytes);
    offset += BoxHeaderBytes + 3 * sizeof(float) * box.PointCount();
  }
  std::vector<float> xyz;
  for (const auto& [box, pointsAt] : parsed)
  {
    xyz.resize(3 * box.PointCount());
    std::memcpy(xyz.data(), bytes.data() + pointsAt, xyz.size() * sizeof(float));
    boxes.Append(box, xyz.data());
  }
}

} // namespace darksheet
