// The tessellation of Lagrangian blocks (x slabs with a ghost plane), as the pieces of a
// distributed read build it: for every piece count the union of the pieces' tets is the
// serial mesh (the same tets as sets of particle IDs, each once, with the same vertex
// coordinates, densities and parities), and one piece is the serial mesh bit for bit.
#include "Core/Common/Error.h"
#include "Core/Mesh/LagrangianBlock.h"
#include "Core/Mesh/LagrangianGrid.h"
#include "Core/Mesh/PhaseSpaceMesh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <numeric>
#include <random>

using namespace darksheet;

namespace
{

// A grid of nx x ny x nz particles displaced by up to `maxDisplacement` cell spacings, with
// a shear along x that carries whole planes across the periodic boundary, wrapped into the
// box, in a random file order, IDs by N-GenIC's rule with offset 1, optional masses.
ParticleSet MakeParticles(
  const std::array<int, 3>& dims, double box, double maxDisplacement, bool masses, unsigned seed)
{
  ParticleSet set;
  set.BoxSize[0] = set.BoxSize[1] = set.BoxSize[2] = box;
  set.ParticleMass = 2.5;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(-maxDisplacement, maxDisplacement);
  std::uniform_real_distribution<float> mass(1.0f, 4.0f);
  for (int i = 0; i < dims[0]; ++i)
  {
    for (int j = 0; j < dims[1]; ++j)
    {
      for (int k = 0; k < dims[2]; ++k)
      {
        glm::vec3 x;
        const int q[3] = { i, j, k };
        for (int a = 0; a < 3; ++a)
        {
          const double spacing = box / dims[a];
          double v = (q[a] + uniform(rng)) * spacing + (a == 0 ? 0.3 * box * j / dims[1] : 0.0);
          v = v - box * std::floor(v / box);
          x[a] = static_cast<float>(v >= box ? 0.0 : v);
        }
        set.Positions.push_back(x);
        set.Velocities.emplace_back(float(i), float(j), float(k));
        set.IDs.push_back((static_cast<std::uint64_t>(i) * dims[1] + j) * dims[2] + k + 1);
        if (masses)
        {
          set.Masses.push_back(mass(rng));
        }
      }
    }
  }
  std::vector<std::size_t> perm(set.Size());
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), rng);
  ParticleSet shuffled = set;
  for (std::size_t p = 0; p < perm.size(); ++p)
  {
    shuffled.Positions[p] = set.Positions[perm[p]];
    shuffled.Velocities[p] = set.Velocities[perm[p]];
    shuffled.IDs[p] = set.IDs[perm[p]];
    if (masses)
    {
      shuffled.Masses[p] = set.Masses[perm[p]];
    }
  }
  return shuffled;
}

struct TetRecord
{
  std::array<std::uint64_t, 4> OrderedIDs; // in connectivity order (orientation)
  std::array<float, 12> Corners;
  float Density;
  std::int8_t Parity;
  int Count = 0;
};

using TetKey = std::array<std::uint64_t, 4>; // the 4 particle IDs, sorted

// Adds a mesh's tets, keyed by their particles' IDs, to `tets`.
void CollectTets(const PhaseSpaceMesh& mesh, const std::vector<std::uint64_t>& particleIDs,
  std::map<TetKey, TetRecord>& tets)
{
  const std::size_t particles = particleIDs.size();
  for (std::size_t t = 0; t < mesh.Density.size(); ++t)
  {
    TetRecord record;
    for (int v = 0; v < 4; ++v)
    {
      const std::uint32_t point = mesh.Connectivity[4 * t + v];
      const std::uint32_t source = point < particles ? point : mesh.CopySource[point - particles];
      record.OrderedIDs[v] = particleIDs[source];
      std::copy_n(&mesh.Points[3 * point], 3, &record.Corners[3 * v]);
    }
    record.Density = mesh.Density[t];
    record.Parity = mesh.Parity[t];
    TetKey key = record.OrderedIDs;
    std::sort(key.begin(), key.end());
    TetRecord& slot = tets[key];
    const int count = slot.Count;
    slot = record;
    slot.Count = count + 1;
  }
}

void ExpectUnionOfBlocksIsSerialMesh(ParticleSet file, const std::array<int, 3>& dims)
{
  ParticleSet serial = file;
  const LagrangianGrid grid = SortIntoLagrangianOrder(serial, dims, "test");
  const PhaseSpaceMesh reference = BuildPhaseSpaceMesh(serial, grid);
  std::map<TetKey, TetRecord> expected;
  CollectTets(reference, serial.IDs, expected);
  ASSERT_EQ(expected.size(), reference.Density.size()) << "serial tets must be distinct";
  ASSERT_FALSE(reference.CopySource.empty()) << "the test needs periodic copies";
  std::size_t inverted = 0;
  for (const auto& [key, tet] : expected)
  {
    inverted += tet.Parity < 0;
  }
  ASSERT_GT(inverted, 0u) << "the test needs inverted tets";

  const int nx = grid.Dims[0];
  for (int pieces : { 1, 2, 3, 4, 5, nx, nx + 2 })
  {
    std::map<TetKey, TetRecord> found;
    std::size_t owned = 0;
    for (int piece = 0; piece < pieces; ++piece)
    {
      const LagrangianBlock block = SlabOfPiece(grid, piece, pieces);
      ParticleSet mine = ParticlesOfPiece(file, grid, piece, pieces, "test");
      ASSERT_EQ(mine.Size(), BlockParticleCount(grid, block)) << pieces << " pieces, " << piece;
      EXPECT_EQ(mine.ParticleMass, file.ParticleMass) << "the metadata comes along";
      EXPECT_EQ(mine.BoxSize[2], file.BoxSize[2]);
      EXPECT_EQ(mine.Masses.size(), file.Masses.empty() ? 0 : mine.Size());
      SortIntoBlockOrder(mine, grid, block, "test");
      const PhaseSpaceMesh mesh = BuildPhaseSpaceMesh(mine, grid, block);
      EXPECT_EQ(mesh.Density.size(), TetsPerCell * BlockCellCount(grid, block));
      // Owned particles first, in Lagrangian order: their IDs are those of the serial mesh.
      const std::size_t first =
        static_cast<std::size_t>(block.CellBegin[0]) * grid.Dims[1] * grid.Dims[2];
      for (std::size_t p = 0; p < BlockCellCount(grid, block); ++p)
      {
        ASSERT_EQ(mine.IDs[p], serial.IDs[first + p]);
        ASSERT_EQ(std::memcmp(&mine.Positions[p], &serial.Positions[first + p], 12), 0);
      }
      owned += BlockCellCount(grid, block);
      CollectTets(mesh, mine.IDs, found);
    }
    EXPECT_EQ(owned, grid.NumberOfPoints()) << pieces << " pieces own every particle once";
    ASSERT_EQ(found.size(), expected.size()) << pieces << " pieces";
    for (const auto& [key, tet] : found)
    {
      const auto match = expected.find(key);
      ASSERT_NE(match, expected.end()) << pieces << " pieces: a tet the serial mesh lacks";
      EXPECT_EQ(tet.Count, 1) << pieces << " pieces: a tet held by more than one piece";
      EXPECT_EQ(tet.OrderedIDs, match->second.OrderedIDs) << pieces << " pieces: orientation";
      EXPECT_EQ(tet.Corners, match->second.Corners) << pieces << " pieces: vertex coordinates";
      EXPECT_EQ(std::memcmp(&tet.Density, &match->second.Density, 4), 0)
        << pieces << " pieces: density " << tet.Density << " vs " << match->second.Density;
      EXPECT_EQ(tet.Parity, match->second.Parity) << pieces << " pieces";
    }
  }
}

} // namespace

TEST(LagrangianBlock, SlabsTileThePlanesAndGhostPlanesCloseThem)
{
  for (int nx : { 2, 3, 7, 32 })
  {
    for (int pieces = 1; pieces <= 40; ++pieces)
    {
      LagrangianGrid grid;
      grid.Dims = { nx, 3, 2 };
      std::vector<int> owner(nx, -1);
      for (int piece = 0; piece < pieces; ++piece)
      {
        const LagrangianBlock block = SlabOfPiece(grid, piece, pieces);
        EXPECT_EQ(block.CellBegin[1], 0);
        EXPECT_EQ(block.CellEnd[2], 2);
        EXPECT_EQ(block.HasGhostPlane, pieces > 1 && !block.Empty());
        for (int i = block.CellBegin[0]; i < block.CellEnd[0]; ++i)
        {
          EXPECT_EQ(owner[i], -1);
          owner[i] = piece;
          EXPECT_EQ(SlabOwner(i, nx, pieces), piece);
        }
        if (block.HasGhostPlane)
        {
          // Its ghost plane is sent to it by the plane's destinations, and to nobody else.
          const int ghost = block.CellEnd[0] % nx;
          EXPECT_EQ(DestinationsOfPlane(ghost, nx, pieces).GhostOwner, piece);
        }
      }
      for (int i = 0; i < nx; ++i)
      {
        ASSERT_NE(owner[i], -1) << "plane " << i << " owned by nobody";
        const PlaneDestinations to = DestinationsOfPlane(i, nx, pieces);
        EXPECT_EQ(to.Owner, owner[i]);
        const bool first = i == SlabOfPiece(grid, owner[i], pieces).CellBegin[0];
        EXPECT_EQ(to.GhostOwner, first && pieces > 1 ? owner[(i + nx - 1) % nx] : -1);
      }
    }
  }
  LagrangianGrid grid;
  grid.Dims = { 4, 4, 4 };
  EXPECT_THROW(SlabOfPiece(grid, 3, 3), Error);
  const LagrangianBlock whole = SlabOfPiece(grid, 0, 1);
  EXPECT_EQ(whole.CellBegin, WholeGridBlock(grid).CellBegin);
  EXPECT_EQ(whole.CellEnd, WholeGridBlock(grid).CellEnd);
  EXPECT_FALSE(whole.HasGhostPlane);
}

TEST(LagrangianBlock, LocalIndexIsTheLagrangianIndexOfTheWholeGrid)
{
  LagrangianGrid grid;
  grid.Dims = { 5, 3, 2 };
  const LagrangianBlock whole = WholeGridBlock(grid);
  for (std::uint64_t l = 0; l < grid.NumberOfPoints(); ++l)
  {
    EXPECT_EQ(BlockLocalIndex(grid, whole, l), l);
    EXPECT_EQ(BlockLagrangianIndex(grid, whole, l), l);
  }
  // The last of 2 slabs: planes 2..4 owned, plane 0 its ghost plane, plane 1 foreign.
  const LagrangianBlock last = SlabOfPiece(grid, 1, 2);
  ASSERT_EQ(last.CellBegin[0], 2);
  EXPECT_EQ(BlockLocalIndex(grid, last, 0), 3u * 6u);
  EXPECT_EQ(BlockLocalIndex(grid, last, 6), BlockParticleCount(grid, last));
  EXPECT_EQ(BlockLagrangianIndex(grid, last, 3 * 6 + 1), 1u);
}

TEST(BlockTessellation, UnionOfBlocksIsTheSerialMesh)
{
  ExpectUnionOfBlocksIsSerialMesh(MakeParticles({ 7, 7, 7 }, 100.0, 0.9, false, 1), { 0, 0, 0 });
}

TEST(BlockTessellation, UnionOfBlocksIsTheSerialMeshWithMassesOnANonCubicGrid)
{
  ExpectUnionOfBlocksIsSerialMesh(MakeParticles({ 6, 4, 3 }, 60.0, 0.8, true, 7), { 6, 4, 3 });
}

TEST(BlockTessellation, UnionOfBlocksIsTheSerialMeshOnTwoPlanes)
{
  // One plane and its ghost plane hold as many particles as the whole grid.
  ExpectUnionOfBlocksIsSerialMesh(MakeParticles({ 2, 5, 4 }, 50.0, 0.9, false, 11), { 2, 5, 4 });
}

TEST(BlockTessellation, OnePieceIsTheSerialMeshBitForBit)
{
  ParticleSet file = MakeParticles({ 6, 6, 6 }, 80.0, 0.9, true, 3);
  ParticleSet serial = file;
  const LagrangianGrid grid = SortIntoLagrangianOrder(serial, { 0, 0, 0 }, "test");
  const PhaseSpaceMesh reference = BuildPhaseSpaceMesh(serial, grid);
  ParticleSet piece = ParticlesOfPiece(file, grid, 0, 1, "test");
  SortIntoBlockOrder(piece, grid, SlabOfPiece(grid, 0, 1), "test");
  const PhaseSpaceMesh mesh = BuildPhaseSpaceMesh(piece, grid, SlabOfPiece(grid, 0, 1));
  EXPECT_EQ(piece.IDs, serial.IDs);
  EXPECT_EQ(mesh.Points, reference.Points);
  EXPECT_EQ(mesh.Connectivity, reference.Connectivity);
  EXPECT_EQ(mesh.Density, reference.Density);
  EXPECT_EQ(mesh.Parity, reference.Parity);
  EXPECT_EQ(mesh.CopySource, reference.CopySource);
}

TEST(BlockTessellation, EmptyBlockGivesAnEmptyMesh)
{
  ParticleSet file = MakeParticles({ 3, 3, 3 }, 30.0, 0.2, false, 5);
  ParticleSet serial = file;
  const LagrangianGrid grid = SortIntoLagrangianOrder(serial, { 0, 0, 0 }, "test");
  const LagrangianBlock block = SlabOfPiece(grid, 0, 5); // 5 pieces, 3 planes: piece 0 empty
  ASSERT_TRUE(block.Empty());
  ParticleSet none = ParticlesOfPiece(file, grid, 0, 5, "test");
  EXPECT_EQ(none.Size(), 0u);
  SortIntoBlockOrder(none, grid, block, "test");
  const PhaseSpaceMesh mesh = BuildPhaseSpaceMesh(none, grid, block);
  EXPECT_TRUE(mesh.Points.empty());
  EXPECT_TRUE(mesh.Density.empty());
}

TEST(BlockTessellation, BlockValidationNamesTheFaultyID)
{
  ParticleSet file = MakeParticles({ 4, 4, 4 }, 40.0, 0.2, false, 9);
  ParticleSet serial = file;
  const LagrangianGrid grid = SortIntoLagrangianOrder(serial, { 0, 0, 0 }, "snap");
  const LagrangianBlock block = SlabOfPiece(grid, 1, 2); // planes 2, 3 and ghost plane 0
  const ParticleSet mine = ParticlesOfPiece(file, grid, 1, 2, "test");
  auto messageOf = [&](ParticleSet set)
  {
    try
    {
      SortIntoBlockOrder(set, grid, block, "snap");
    }
    catch (const Error& e)
    {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(messageOf(mine), "");
  ParticleSet duplicate = mine;
  duplicate.IDs[1] = duplicate.IDs[0];
  EXPECT_NE(messageOf(duplicate).find("snap: duplicate particle ID"), std::string::npos);
  ParticleSet missing = mine;
  const std::uint64_t lost = missing.IDs.back();
  missing.Positions.pop_back();
  missing.Velocities.pop_back();
  missing.IDs.pop_back();
  const std::string missingMessage = messageOf(missing);
  EXPECT_NE(missingMessage.find("particle ID " + std::to_string(lost) + " is missing"),
    std::string::npos)
    << missingMessage;
  ParticleSet foreign = mine;
  foreign.IDs[0] = grid.IdOffset + 16; // plane 1: another piece's
  EXPECT_NE(messageOf(foreign).find("does not belong to Lagrangian planes 2 .. 3 and ghost plane 0"),
    std::string::npos)
    << messageOf(foreign);
  ParticleSet outside = mine;
  outside.IDs[0] = grid.IdOffset + 64;
  EXPECT_NE(messageOf(outside).find("lies outside the Lagrangian grid"), std::string::npos);
}
