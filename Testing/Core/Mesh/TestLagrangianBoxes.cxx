// Lagrangian boxes (Core/Mesh/LagrangianBoxes.h): the implicit tets of the boxes of the
// whole grid, of x slabs and of boxes that wrap around the periodic grid are the serial
// explicit mesh's tets bit for bit (corners and densities), each exactly once; the boxes
// conserve volume and mass; their bounds hold their tets; and they travel as bytes
// unchanged, with bad bytes rejected.
#include "Core/Common/Error.h"
#include "Core/ICs/ZeldovichGenerator.h"
#include "Core/IO/SnapshotIO.h"
#include "Core/Mesh/LagrangianBlock.h"
#include "Core/Mesh/LagrangianBoxes.h"
#include "Core/Mesh/LagrangianGrid.h"
#include "Core/Mesh/PhaseSpaceMesh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <string>
#include <vector>

using namespace darksheet;

namespace
{

/// Particles in Lagrangian order and their serial explicit mesh.
struct Serial
{
  std::string Name;
  ParticleSet Particles;
  LagrangianGrid Grid;
  PhaseSpaceMesh Mesh;
};

Serial MakeSerial(std::string name, ParticleSet particles)
{
  Serial s;
  s.Name = std::move(name);
  s.Particles = std::move(particles);
  s.Grid = SortIntoLagrangianOrder(s.Particles, { 0, 0, 0 }, s.Name);
  s.Mesh = BuildPhaseSpaceMesh(s.Particles, s.Grid);
  return s;
}

/// The z = 0 GADGET-4 snapshot: shell-crossed, with particles wrapped across the box.
const Serial& Snapshot()
{
  static const Serial s = MakeSerial("snapshot_003",
    ReadSnapshot(std::string(DARKSHEET_TEST_DATA_DIR) + "/gadget4-n32/hdf5/snapshot_003.hdf5"));
  return s;
}

const Serial& Zeldovich()
{
  static const Serial s = []
  {
    ZeldovichParameters parameters;
    parameters.GridSize = 24;
    parameters.BoxSize = 50000.0;
    parameters.Seed = 7;
    return MakeSerial("zeldovich", GenerateZeldovich(parameters));
  }();
  return s;
}

std::vector<const Serial*> Inputs()
{
  return { &Snapshot(), &Zeldovich() };
}

/// The particles of piece `piece` of `pieces` in block order, as a reader delivers them.
std::vector<float> BlockPositions(const Serial& s, const LagrangianBlock& block)
{
  std::vector<float> xyz(3 * BlockParticleCount(s.Grid, block));
  for (std::size_t local = 0; local < xyz.size() / 3; ++local)
  {
    const glm::vec3& x = s.Particles.Positions[BlockLagrangianIndex(s.Grid, block, local)];
    xyz[3 * local] = x.x;
    xyz[3 * local + 1] = x.y;
    xyz[3 * local + 2] = x.z;
  }
  return xyz;
}

LagrangianBoxSet BoxesOfPiece(const Serial& s, int piece, int pieces, int edge)
{
  const LagrangianBlock block = SlabOfPiece(s.Grid, piece, pieces);
  return BoxesOfBlock(BlockPositions(s, block).data(), s.Grid, block, s.Particles.BoxSize,
    s.Particles.ParticleMass, edge);
}

/// A box of any origin (it may wrap around the grid), its points gathered from the serial
/// particles.
void AppendGatheredBox(const Serial& s, const LagrangianBox& box, LagrangianBoxSet& set)
{
  std::vector<float> xyz;
  for (int i = 0; i <= box.Cells[0]; ++i)
  {
    for (int j = 0; j <= box.Cells[1]; ++j)
    {
      for (int k = 0; k <= box.Cells[2]; ++k)
      {
        const glm::vec3& x = s.Particles.Positions[s.Grid.Index(
          box.CellOrigin[0] + i, box.CellOrigin[1] + j, box.CellOrigin[2] + k)];
        xyz.insert(xyz.end(), { x.x, x.y, x.z });
      }
    }
  }
  set.Append(box, xyz.data());
}

/// The serial tet (6 * Lagrangian cell index + split) that tet `tet` of the set stands for.
std::size_t SerialTetOf(const LagrangianBoxSet& set, const LagrangianGrid& grid, std::size_t tet)
{
  const std::size_t box = BoxOfTet(set, tet);
  const LagrangianBox& b = set.Boxes[box];
  const std::size_t local = tet - set.FirstTet[box];
  const std::size_t cell = local / TetsPerCell;
  const int i = static_cast<int>(cell / (static_cast<std::size_t>(b.Cells[1]) * b.Cells[2]));
  const int j = static_cast<int>((cell / b.Cells[2]) % b.Cells[1]);
  const int k = static_cast<int>(cell % b.Cells[2]);
  return TetsPerCell *
    grid.Index(b.CellOrigin[0] + i, b.CellOrigin[1] + j, b.CellOrigin[2] + k) +
    local % TetsPerCell;
}

/// How the tets of box sets differ from the serial mesh: tets whose corners or density
/// differ in any bit, and serial tets held other than exactly once.
struct Mismatch
{
  std::size_t Tets = 0;
  std::size_t Coverage = 0;
};

Mismatch CompareWithSerial(const Serial& s, const std::vector<LagrangianBoxSet>& sets)
{
  const PhaseSpaceMesh& mesh = s.Mesh;
  std::vector<int> seen(mesh.Density.size(), 0);
  Mismatch mismatch;
  for (const LagrangianBoxSet& set : sets)
  {
    for (std::size_t tet = 0; tet < set.NumberOfTets(); ++tet)
    {
      const std::size_t serial = SerialTetOf(set, s.Grid, tet);
      if (serial >= seen.size())
      {
        ++mismatch.Coverage;
        continue;
      }
      ++seen[serial];
      float corners[4][3];
      TetCornerPositions(set, tet, corners);
      float expected[4][3];
      for (int v = 0; v < 4; ++v)
      {
        std::memcpy(expected[v], &mesh.Points[3 * mesh.Connectivity[4 * serial + v]], 12);
      }
      const float density = TetDensity(set, tet);
      mismatch.Tets += std::memcmp(corners, expected, sizeof(corners)) != 0 ||
        std::memcmp(&density, &mesh.Density[serial], 4) != 0;
    }
  }
  for (int count : seen)
  {
    mismatch.Coverage += count != 1;
  }
  return mismatch;
}

/// Every tet of `sets` matches its serial tet bit for bit (corners, density), and together
/// they hold every serial tet exactly once.
void ExpectSerialTetsOnce(
  const Serial& s, const std::vector<LagrangianBoxSet>& sets, const std::string& what)
{
  const Mismatch mismatch = CompareWithSerial(s, sets);
  EXPECT_EQ(mismatch.Tets, 0u) << s.Name << ", " << what << ": tets differ from the serial mesh";
  EXPECT_EQ(mismatch.Coverage, 0u) << s.Name << ", " << what
                                   << ": serial tets not held exactly once";
}

} // namespace

TEST(LagrangianBoxes, InputsHavePeriodicCopiesAndInvertedTets)
{
  // What the comparisons below rely on to mean anything.
  for (const Serial* s : Inputs())
  {
    EXPECT_GT(s->Mesh.CopySource.size(), 0u) << s->Name << " has particles across the box";
    std::size_t inverted = 0;
    for (std::int8_t parity : s->Mesh.Parity)
    {
      inverted += parity < 0;
    }
    EXPECT_GT(inverted, 0u) << s->Name << " is shell-crossed";
  }
}

TEST(LagrangianBoxes, CutIntoBoxesTilesTheBlock)
{
  LagrangianGrid grid;
  grid.Dims = { 10, 7, 6 };
  const LagrangianBlock slab = SlabOfPiece(grid, 1, 3); // planes 3 .. 5
  const std::vector<LagrangianBox> boxes = CutIntoBoxes(grid, slab, 4);
  // x: 3 cells; y: 4 + 3; z: 4 + 2; x outermost, then y, then z.
  ASSERT_EQ(boxes.size(), 4u);
  EXPECT_EQ(boxes[0].CellOrigin, (std::array<int, 3>{ 3, 0, 0 }));
  EXPECT_EQ(boxes[0].Cells, (std::array<int, 3>{ 3, 4, 4 }));
  EXPECT_EQ(boxes[1].CellOrigin, (std::array<int, 3>{ 3, 0, 4 }));
  EXPECT_EQ(boxes[1].Cells, (std::array<int, 3>{ 3, 4, 2 }));
  EXPECT_EQ(boxes[3].CellOrigin, (std::array<int, 3>{ 3, 4, 4 }));
  EXPECT_EQ(boxes[3].Cells, (std::array<int, 3>{ 3, 3, 2 }));
  std::size_t cells = 0;
  for (const LagrangianBox& box : boxes)
  {
    cells += box.CellCount();
  }
  EXPECT_EQ(cells, BlockCellCount(grid, slab));
  EXPECT_TRUE(CutIntoBoxes(grid, SlabOfPiece(grid, 0, 20), 4).empty()) << "an empty slab";
  EXPECT_THROW(CutIntoBoxes(grid, slab, 0), Error);
}

TEST(LagrangianBoxes, WholeGridBoxesAreTheSerialMeshBitForBit)
{
  for (const Serial* s : Inputs())
  {
    const int n = s->Grid.Dims[0];
    for (int edge : { 1, 5, 8, n, n + 3 })
    {
      ExpectSerialTetsOnce(
        *s, { BoxesOfPiece(*s, 0, 1, edge) }, "whole grid, edge " + std::to_string(edge));
    }
  }
}

TEST(LagrangianBoxes, SlabBoxesTogetherAreTheSerialMeshBitForBit)
{
  for (const Serial* s : Inputs())
  {
    for (int pieces : { 2, 3, 5 })
    {
      for (int edge : { 3, 7, 16 })
      {
        std::vector<LagrangianBoxSet> sets;
        for (int piece = 0; piece < pieces; ++piece)
        {
          sets.push_back(BoxesOfPiece(*s, piece, pieces, edge));
        }
        ExpectSerialTetsOnce(*s, sets,
          std::to_string(pieces) + " slabs, edge " + std::to_string(edge));
      }
    }
  }
}

TEST(LagrangianBoxes, TheComparisonCanFail)
{
  // The negative controls of ExpectSerialTetsOnce: a missing box, a moved particle.
  const Serial& s = Zeldovich();
  const LagrangianBoxSet whole = BoxesOfPiece(s, 0, 1, 8);
  LagrangianBoxSet missing = whole;
  missing.Boxes.pop_back();
  missing.FirstPoint.pop_back();
  missing.FirstTet.pop_back();
  const Mismatch ofMissing = CompareWithSerial(s, { missing });
  EXPECT_EQ(ofMissing.Tets, 0u);
  EXPECT_EQ(ofMissing.Coverage, TetsPerCell * whole.Boxes.back().CellCount());
  // One ulp in z of one particle: the tets around it (up to 24) differ.
  LagrangianBoxSet moved = whole;
  moved.Points[3 * 40 + 2] = std::nextafter(moved.Points[3 * 40 + 2], 0.0f);
  const Mismatch ofMoved = CompareWithSerial(s, { moved });
  EXPECT_GT(ofMoved.Tets, 0u);
  EXPECT_LE(ofMoved.Tets, 24u);
  EXPECT_EQ(ofMoved.Coverage, 0u);
}

TEST(LagrangianBoxes, BoxesWrappingAroundTheGridAreTheSerialMesh)
{
  for (const Serial* s : Inputs())
  {
    const std::array<int, 3> n = s->Grid.Dims;
    // Boxes whose cells run past n - 1 back to 0 on one, two and three axes, tiling the
    // grid: the grid cut at a shifted origin.
    const int edge = 7;
    const std::array<int, 3> start{ n[0] - 3, n[1] - 5, 2 };
    LagrangianBoxSet set;
    set.Grid = s->Grid;
    set.BoxSize = { s->Particles.BoxSize[0], s->Particles.BoxSize[1], s->Particles.BoxSize[2] };
    set.TetMass = BoxesOfPiece(*s, 0, 1, n[0]).TetMass;
    for (int x = 0; x < n[0]; x += edge)
    {
      for (int y = 0; y < n[1]; y += edge)
      {
        for (int z = 0; z < n[2]; z += edge)
        {
          LagrangianBox box;
          box.CellOrigin = { (start[0] + x) % n[0], (start[1] + y) % n[1], (start[2] + z) % n[2] };
          box.Cells = { std::min(edge, n[0] - x), std::min(edge, n[1] - y), std::min(edge, n[2] - z) };
          AppendGatheredBox(*s, box, set);
        }
      }
    }
    ExpectSerialTetsOnce(*s, { set }, "wrapping boxes");
  }
}

TEST(LagrangianBoxes, BoxTetGeometryGivesTheSameTetsWhateverTheHint)
{
  const Serial& s = Snapshot();
  const LagrangianBoxSet set = BoxesOfPiece(s, 1, 2, 5);
  const BoxTetGeometry geometry(set);
  const std::size_t boxes = set.Boxes.size();
  for (std::size_t tet = 0; tet < set.NumberOfTets(); tet += 7)
  {
    const std::size_t box = BoxOfTet(set, tet);
    for (const std::size_t hint : { std::size_t(0), box, box + 1, box == 0 ? 0 : box - 1,
           boxes - 1, boxes, boxes + 5 })
    {
      ASSERT_EQ(geometry.BoxOfTet(tet, hint), box) << "tet " << tet << ", hint " << hint;
    }
    float a[4][3], b[4][3];
    const float density = geometry.Tet(box, tet - set.FirstTet[box], a);
    TetCornerPositions(set, tet, b);
    ASSERT_EQ(std::memcmp(a, b, sizeof(a)), 0) << "tet " << tet;
    const float expected = TetDensity(set, tet);
    ASSERT_EQ(std::memcmp(&density, &expected, 4), 0) << "tet " << tet;
  }
}

TEST(LagrangianBoxes, VolumeAndMassAreConserved)
{
  for (const Serial* s : Inputs())
  {
    const double* box = s->Particles.BoxSize;
    const double volume = box[0] * box[1] * box[2];
    const double mass = s->Particles.ParticleMass * s->Grid.NumberOfPoints();
    for (int pieces : { 1, 3 })
    {
      double signedVolume = 0.0, tetMass = 0.0, densityMass = 0.0;
      for (int piece = 0; piece < pieces; ++piece)
      {
        const LagrangianBoxSet set = BoxesOfPiece(*s, piece, pieces, 5);
        for (std::size_t tet = 0; tet < set.NumberOfTets(); ++tet)
        {
          float c[4][3];
          TetCornerPositions(set, tet, c);
          const double v = SignedTetVolume(c[0], c[1], c[2], c[3]);
          signedVolume += v;
          tetMass += set.TetMass;
          densityMass += TetDensity(set, tet) * std::abs(v);
        }
      }
      // Exact up to the periodic copies, x + L rounded to float: faces on the box's
      // boundary cancel to about an ulp of L (2^-24 L) per unit area, 3 L^2 of them.
      EXPECT_NEAR(signedVolume, volume, 3 * std::ldexp(1.0, -24) * volume)
        << s->Name << ", " << pieces;
      EXPECT_NEAR(tetMass, mass, 1e-12 * mass) << s->Name << ", " << pieces;
      // The density is a float: m / |V| to 2^-24 relative, no floor reached.
      EXPECT_NEAR(densityMass, mass, 1e-6 * mass) << s->Name << ", " << pieces;
    }
  }
}

TEST(LagrangianBoxes, TetDensityRangeIsTheSerialDensityArraysRange)
{
  // A chunked executor, so that ranges of several chunks are merged.
  const ParallelFor inChunksOfThree =
    [](std::size_t count, const std::function<void(std::size_t, std::size_t)>& body)
  {
    for (std::size_t begin = 0; begin < count; begin += 3)
    {
      body(begin, std::min(count, begin + 3));
    }
  };
  for (const Serial* s : Inputs())
  {
    const auto serial = std::minmax_element(s->Mesh.Density.begin(), s->Mesh.Density.end());
    ASSERT_LT(*serial.first, *serial.second) << s->Name;
    for (int pieces : { 1, 3 })
    {
      std::array<float, 2> merged{ std::numeric_limits<float>::infinity(),
        -std::numeric_limits<float>::infinity() };
      for (int piece = 0; piece < pieces; ++piece)
      {
        const LagrangianBoxSet set = BoxesOfPiece(*s, piece, pieces, 5);
        const std::array<float, 2> range = TetDensityRange(set, inChunksOfThree);
        EXPECT_EQ(range, TetDensityRange(set)) << s->Name << ", piece " << piece;
        merged[0] = std::min(merged[0], range[0]);
        merged[1] = std::max(merged[1], range[1]);
      }
      EXPECT_EQ(merged[0], *serial.first) << s->Name << ", " << pieces << " pieces";
      EXPECT_EQ(merged[1], *serial.second) << s->Name << ", " << pieces << " pieces";
    }
  }
  const std::array<float, 2> none = TetDensityRange(LagrangianBoxSet{});
  EXPECT_GT(none[0], none[1]);
}

TEST(LagrangianBoxes, UnwrappedBoundsHoldEveryCorner)
{
  for (const Serial* s : Inputs())
  {
    const LagrangianBoxSet set = BoxesOfPiece(*s, 1, 3, 6);
    std::size_t outside = 0;
    std::vector<std::array<double, 6>> bounds;
    for (std::size_t box = 0; box < set.Boxes.size(); ++box)
    {
      bounds.push_back(UnwrappedBounds(set, box));
    }
    bool reachesPastTheBox = false;
    for (std::size_t tet = 0; tet < set.NumberOfTets(); ++tet)
    {
      const std::array<double, 6>& b = bounds[BoxOfTet(set, tet)];
      float c[4][3];
      TetCornerPositions(set, tet, c);
      for (int v = 0; v < 4; ++v)
      {
        for (int a = 0; a < 3; ++a)
        {
          outside += !(c[v][a] >= b[2 * a] && c[v][a] <= b[2 * a + 1]);
          reachesPastTheBox |= c[v][a] >= s->Particles.BoxSize[a];
        }
      }
    }
    EXPECT_EQ(outside, 0u) << s->Name;
    EXPECT_TRUE(reachesPastTheBox) << s->Name << ": the test needs unwrapped corners";
    EXPECT_THROW(UnwrappedBounds(set, set.Boxes.size()), Error);
  }
}

TEST(LagrangianBoxes, PartBoundsHoldEveryCornerAndStayTightAcrossTheBoundary)
{
  for (const Serial* s : Inputs())
  {
    const LagrangianBoxSet set = BoxesOfPiece(*s, 0, 1, 6);
    const double* box = s->Particles.BoxSize;
    std::size_t outside = 0, wideBounds = 0;
    double boundsVolume = 0.0, partsVolume = 0.0;
    auto volume = [&](const std::array<double, 6>& b)
    { return (b[1] - b[0]) * (b[3] - b[2]) * (b[5] - b[4]) / (box[0] * box[1] * box[2]); };
    for (std::size_t b = 0; b < set.Boxes.size(); ++b)
    {
      const std::array<double, 6> whole = UnwrappedBounds(set, b);
      std::vector<std::size_t> cells;
      const std::vector<std::array<double, 6>> parts = UnwrappedPartBounds(set, b, &cells);
      ASSERT_GE(parts.size(), 1u);
      ASSERT_LE(parts.size(), 8u);
      ASSERT_EQ(cells.size(), parts.size());
      std::size_t cellSum = 0;
      for (std::size_t count : cells)
      {
        EXPECT_GT(count, 0u);
        cellSum += count;
      }
      EXPECT_EQ(cellSum, set.Boxes[b].CellCount());
      boundsVolume += volume(whole);
      for (const std::array<double, 6>& part : parts)
      {
        partsVolume += volume(part);
        for (int a = 0; a < 6; a += 2)
        {
          EXPECT_GE(part[a], whole[a]);
          EXPECT_LE(part[a + 1], whole[a + 1]);
        }
      }
      for (int a = 0; a < 3; ++a)
      {
        wideBounds += whole[2 * a + 1] - whole[2 * a] > 0.5 * box[a];
      }
      for (std::size_t tet = set.FirstTet[b]; tet < set.FirstTet[b + 1]; ++tet)
      {
        float c[4][3];
        TetCornerPositions(set, tet, c);
        bool inside = false;
        for (const std::array<double, 6>& part : parts)
        {
          bool all = true;
          for (int v = 0; v < 4; ++v)
          {
            for (int a = 0; a < 3; ++a)
            {
              all = all && c[v][a] >= part[2 * a] && c[v][a] <= part[2 * a + 1];
            }
          }
          inside = inside || all;
        }
        outside += !inside;
      }
    }
    EXPECT_EQ(outside, 0u) << s->Name << ": every tet lies in one part";
    // Boxes straddling the periodic boundary make UnwrappedBounds span the box; the parts
    // do not, so they overlap far less.
    EXPECT_GT(wideBounds, 0u) << s->Name;
    EXPECT_LT(partsVolume, 0.5 * boundsVolume) << s->Name;
    std::printf("%s, edge 6: bounds volumes sum to %.2f boxes, part bounds to %.2f\n",
      s->Name.c_str(), boundsVolume, partsVolume);
  }
}

TEST(LagrangianBoxes, SerializedBoxesComeBackBitForBit)
{
  const Serial& s = Snapshot();
  const LagrangianBoxSet set = BoxesOfPiece(s, 2, 3, 5);
  std::vector<char> bytes;
  for (std::size_t box = 0; box < set.Boxes.size(); ++box)
  {
    AppendSerializedBox(set, box, bytes);
  }
  LagrangianBoxSet received;
  received.Grid = set.Grid;
  received.BoxSize = set.BoxSize;
  received.TetMass = set.TetMass;
  AppendDeserializedBoxes(bytes, received);
  ASSERT_EQ(received.Boxes.size(), set.Boxes.size());
  for (std::size_t box = 0; box < set.Boxes.size(); ++box)
  {
    EXPECT_EQ(received.Boxes[box].CellOrigin, set.Boxes[box].CellOrigin);
    EXPECT_EQ(received.Boxes[box].Cells, set.Boxes[box].Cells);
  }
  EXPECT_EQ(received.FirstPoint, set.FirstPoint);
  EXPECT_EQ(received.FirstTet, set.FirstTet);
  ASSERT_EQ(received.Points.size(), set.Points.size());
  EXPECT_EQ(std::memcmp(received.Points.data(), set.Points.data(), 4 * set.Points.size()), 0);

  // Appending to a set that has boxes keeps them and numbers the new ones after them.
  std::vector<char> one;
  AppendSerializedBox(set, 3, one);
  AppendDeserializedBoxes(one, received);
  ASSERT_EQ(received.Boxes.size(), set.Boxes.size() + 1);
  EXPECT_EQ(received.NumberOfTets(), set.NumberOfTets() + TetsPerCell * set.Boxes[3].CellCount());
  float a[4][3], b[4][3];
  TetCornerPositions(received, set.NumberOfTets() + 5, a);
  TetCornerPositions(set, set.FirstTet[3] + 5, b);
  EXPECT_EQ(std::memcmp(a, b, sizeof(a)), 0);
  EXPECT_THROW(AppendSerializedBox(set, set.Boxes.size(), one), Error);
}

TEST(LagrangianBoxes, BadBytesThrowAndLeaveTheSetAlone)
{
  const Serial& s = Zeldovich();
  const LagrangianBoxSet set = BoxesOfPiece(s, 0, 1, 2);
  std::vector<char> bytes;
  std::vector<std::size_t> boundaries{ 0 };
  for (std::size_t box = 0; box < 3; ++box)
  {
    AppendSerializedBox(set, box, bytes);
    boundaries.push_back(bytes.size());
  }
  auto attempt = [&](const std::vector<char>& input)
  {
    LagrangianBoxSet target;
    target.Grid = set.Grid;
    target.BoxSize = set.BoxSize;
    bool threw = false;
    try
    {
      AppendDeserializedBoxes(input, target);
    }
    catch (const Error& e)
    {
      threw = true;
      EXPECT_NE(std::string(e.what()).find("Lagrangian boxes"), std::string::npos) << e.what();
      EXPECT_TRUE(target.Boxes.empty() && target.Points.empty()) << "nothing appended";
    }
    return threw;
  };
  for (std::size_t length = 0; length < bytes.size(); ++length)
  {
    const std::vector<char> truncated(bytes.begin(), bytes.begin() + length);
    const bool boundary =
      std::find(boundaries.begin(), boundaries.end(), length) != boundaries.end();
    EXPECT_EQ(attempt(truncated), !boundary) << "truncated to " << length << " bytes";
  }
  std::vector<char> badTag = bytes;
  badTag[boundaries[1]] ^= 1;
  EXPECT_TRUE(attempt(badTag));
  std::vector<char> badCells = bytes;
  const std::int32_t tooMany = s.Grid.Dims[1] + 1;
  std::memcpy(&badCells[boundaries[2] + 4 + 4 * 4], &tooMany, 4);
  EXPECT_TRUE(attempt(badCells));
  std::vector<char> badOrigin = bytes;
  const std::int32_t negative = -1;
  std::memcpy(&badOrigin[4], &negative, 4);
  EXPECT_TRUE(attempt(badOrigin));
  LagrangianBoxSet noGrid; // a receiver that forgot the sender's grid
  EXPECT_THROW(AppendDeserializedBoxes(bytes, noGrid), Error);
}

TEST(LagrangianBoxes, BadInputThrowsAsTheSerialMeshDoes)
{
  const Serial& s = Zeldovich();
  const LagrangianBlock whole = WholeGridBlock(s.Grid);
  std::vector<float> xyz = BlockPositions(s, whole);
  const double* box = s.Particles.BoxSize;
  const double m = s.Particles.ParticleMass;
  EXPECT_THROW(BoxesOfBlock(xyz.data(), s.Grid, whole, box, m, 0), Error);
  const double noBox[3] = { box[0], 0.0, box[2] };
  EXPECT_THROW(BoxesOfBlock(xyz.data(), s.Grid, whole, noBox, m, 4), Error);
  LagrangianBlock notASlab = whole;
  notASlab.CellEnd[1] = 3;
  EXPECT_THROW(BoxesOfBlock(xyz.data(), s.Grid, notASlab, box, m, 4), Error);
  LagrangianBlock noGhost = SlabOfPiece(s.Grid, 0, 2);
  noGhost.HasGhostPlane = false;
  EXPECT_THROW(BoxesOfBlock(xyz.data(), s.Grid, noGhost, box, m, 4), Error);
  xyz[3 * 100 + 1] += static_cast<float>(1.7 * box[1]); // not wrapped into the box
  EXPECT_THROW(BoxesOfBlock(xyz.data(), s.Grid, whole, box, m, 4), Error);
  xyz[3 * 100 + 1] = std::nanf("");
  EXPECT_THROW(BoxesOfBlock(xyz.data(), s.Grid, whole, box, m, 4), Error);
  const LagrangianBoxSet empty = BoxesOfBlock(
    nullptr, s.Grid, SlabOfPiece(s.Grid, 0, 2 * s.Grid.Dims[0]), box, m, 4);
  EXPECT_EQ(empty.NumberOfTets(), 0u);
  EXPECT_EQ(empty.NumberOfPoints(), 0u);
  EXPECT_THROW(BoxOfTet(empty, 0), Error);
}
