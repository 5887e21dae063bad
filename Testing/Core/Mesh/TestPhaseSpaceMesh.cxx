// Mesh invariants of the Lagrangian tessellation on synthetic particle sets.
#include "Core/Common/Error.h"
#include "Core/Mesh/LagrangianGrid.h"
#include "Core/Mesh/PhaseSpaceMesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>

using namespace darksheet;

namespace
{

// A grid of n^3 particles displaced by up to `maxDisplacement` cell spacings (uniform
// random per axis), wrapped into the box, in a random file order with IDs by N-GenIC's rule.
ParticleSet MakeParticles(int n, double box, double maxDisplacement, unsigned seed)
{
  ParticleSet set;
  set.BoxSize[0] = set.BoxSize[1] = set.BoxSize[2] = box;
  set.ParticleMass = 2.5;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(-maxDisplacement, maxDisplacement);
  const double spacing = box / n;
  for (int i = 0; i < n; ++i)
  {
    for (int j = 0; j < n; ++j)
    {
      for (int k = 0; k < n; ++k)
      {
        glm::vec3 x;
        const int q[3] = { i, j, k };
        for (int a = 0; a < 3; ++a)
        {
          double v = (q[a] + (maxDisplacement > 0 ? uniform(rng) : 0.0)) * spacing;
          v = v - box * std::floor(v / box);
          x[a] = static_cast<float>(v >= box ? 0.0 : v);
        }
        set.Positions.push_back(x);
        set.Velocities.emplace_back(0.0f);
        set.IDs.push_back((static_cast<std::uint64_t>(i) * n + j) * n + k + 1);
      }
    }
  }
  // Shuffle into an arbitrary file order, as real snapshots are.
  std::vector<std::size_t> perm(set.Size());
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), rng);
  ParticleSet shuffled = set;
  for (std::size_t p = 0; p < perm.size(); ++p)
  {
    shuffled.Positions[p] = set.Positions[perm[p]];
    shuffled.IDs[p] = set.IDs[perm[p]];
  }
  return shuffled;
}

struct MeshSums
{
  double SignedVolume = 0.0;
  double Mass = 0.0;
  double MaxEdge = 0.0;
  std::size_t NegativeTets = 0;
};

MeshSums Sum(const PhaseSpaceMesh& mesh)
{
  MeshSums sums;
  const float* p = mesh.Points.data();
  for (std::size_t t = 0; t < mesh.Density.size(); ++t)
  {
    const std::uint32_t* c = &mesh.Connectivity[4 * t];
    const double v = SignedTetVolume(p + 3 * c[0], p + 3 * c[1], p + 3 * c[2], p + 3 * c[3]);
    sums.SignedVolume += v;
    sums.Mass += mesh.Density[t] * std::abs(v);
    sums.NegativeTets += v < 0 ? 1 : 0;
    EXPECT_EQ(mesh.Parity[t], v < 0 ? -1 : 1);
    for (int a = 0; a < 4; ++a)
    {
      for (int b = a + 1; b < 4; ++b)
      {
        for (int d = 0; d < 3; ++d)
        {
          sums.MaxEdge =
            std::max<double>(sums.MaxEdge, std::abs(p[3 * c[a] + d] - p[3 * c[b] + d]));
        }
      }
    }
  }
  return sums;
}

} // namespace

TEST(PhaseSpaceMesh, SplitIsPositivelyOrientedAndTilesTheCube)
{
  double total = 0.0;
  for (const auto& tet : TetCorners)
  {
    float x[4][3];
    for (int v = 0; v < 4; ++v)
    {
      x[v][0] = static_cast<float>(tet[v] & 1);
      x[v][1] = static_cast<float>((tet[v] >> 1) & 1);
      x[v][2] = static_cast<float>((tet[v] >> 2) & 1);
    }
    const double volume = SignedTetVolume(x[0], x[1], x[2], x[3]);
    EXPECT_DOUBLE_EQ(volume, 1.0 / 6.0);
    total += volume;
  }
  EXPECT_DOUBLE_EQ(total, 1.0);
}

TEST(PhaseSpaceMesh, UnperturbedGridHasMeanDensityEverywhere)
{
  const int n = 8;
  const double box = 1000.0;
  ParticleSet set = MakeParticles(n, box, 0.0, 1);
  const LagrangianGrid grid = SortIntoLagrangianOrder(set, { 0, 0, 0 }, "synthetic");
  const PhaseSpaceMesh mesh = BuildPhaseSpaceMesh(set, grid);
  ASSERT_EQ(mesh.Density.size(), 6u * n * n * n);
  const double meanDensity = set.ParticleMass * n * n * n / (box * box * box);
  for (float rho : mesh.Density)
  {
    EXPECT_NEAR(rho, meanDensity, 1e-6 * meanDensity);
  }
  const MeshSums sums = Sum(mesh);
  EXPECT_NEAR(sums.SignedVolume, box * box * box, 1e-9 * box * box * box);
  EXPECT_EQ(sums.NegativeTets, 0u);
  // The last layer of cubes wraps: corners at i = n are copies at x = box, so the mesh
  // covers [0, box]^3 exactly once. 3 n^2 + 3 n + 1 grid points lie on the far faces.
  EXPECT_EQ(mesh.CopySource.size(), static_cast<std::size_t>(3 * n * n + 3 * n + 1));
  EXPECT_NEAR(sums.MaxEdge, box / n, 1e-3);
}

TEST(PhaseSpaceMesh, PerturbedPeriodicGridConservesVolumeAndMass)
{
  for (double displacement : { 0.4, 2.5 })
  {
    const int n = 12;
    const double box = 50000.0;
    ParticleSet set = MakeParticles(n, box, displacement, 7);
    const LagrangianGrid grid = SortIntoLagrangianOrder(set, { 0, 0, 0 }, "synthetic");
    const PhaseSpaceMesh mesh = BuildPhaseSpaceMesh(set, grid);
    const MeshSums sums = Sum(mesh);
    const double boxVolume = box * box * box;
    // The map from the Lagrangian torus to the Eulerian torus has degree 1, so the signed
    // volumes add up to the box whatever the shell crossing; the rounding of float
    // coordinates of ~5e4 is the only error.
    EXPECT_NEAR(sums.SignedVolume / boxVolume, 1.0, 1e-6) << "displacement " << displacement;
    EXPECT_NEAR(sums.Mass / (set.ParticleMass * n * n * n), 1.0, 1e-5);
    // Every tet whole: no edge longer than the displacement allows (never box-spanning).
    EXPECT_LT(sums.MaxEdge, (1.0 + 2.0 * displacement) * box / n + 1e-3);
    if (displacement > 1.0)
    {
      EXPECT_GT(sums.NegativeTets, 0u) << "shell crossing should flip some tets";
    }
  }
}

TEST(PhaseSpaceMesh, PerParticleMassesAreConserved)
{
  const int n = 6;
  ParticleSet set = MakeParticles(n, 100.0, 0.3, 3);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> mass(0.5f, 2.0f);
  double total = 0.0;
  for (std::size_t p = 0; p < set.Size(); ++p)
  {
    set.Masses.push_back(mass(rng));
    total += set.Masses.back();
  }
  const LagrangianGrid grid = SortIntoLagrangianOrder(set, { 0, 0, 0 }, "synthetic");
  const PhaseSpaceMesh mesh = BuildPhaseSpaceMesh(set, grid);
  EXPECT_NEAR(Sum(mesh).Mass / total, 1.0, 1e-5);
}

TEST(LagrangianGrid, RejectsDuplicateMissingAndNonCubicIDs)
{
  ParticleSet set = MakeParticles(4, 10.0, 0.1, 2);
  ParticleSet duplicate = set;
  duplicate.IDs[5] = duplicate.IDs[6];
  try
  {
    SortIntoLagrangianOrder(duplicate, { 0, 0, 0 }, "dup.hdf5");
    FAIL() << "duplicate IDs accepted";
  }
  catch (const Error& e)
  {
    EXPECT_NE(std::string(e.what()).find("dup.hdf5"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("duplicate particle ID"), std::string::npos);
  }
  ParticleSet gap = set;
  gap.IDs[3] = 1000;
  EXPECT_THROW(SortIntoLagrangianOrder(gap, { 0, 0, 0 }, "gap"), Error);
  ParticleSet nonCubic = set;
  nonCubic.Positions.pop_back();
  nonCubic.Velocities.pop_back();
  nonCubic.IDs.pop_back();
  try
  {
    SortIntoLagrangianOrder(nonCubic, { 0, 0, 0 }, "cut");
    FAIL() << "non-cubic count accepted";
  }
  catch (const Error& e)
  {
    EXPECT_NE(std::string(e.what()).find("not a perfect cube"), std::string::npos);
  }
  ParticleSet nan = set;
  nan.Positions[2].y = std::nanf("");
  EXPECT_THROW(SortIntoLagrangianOrder(nan, { 0, 0, 0 }, "nan"), Error);
  // Explicit non-cubic dims work when their product matches.
  ParticleSet box = set;
  EXPECT_NO_THROW(SortIntoLagrangianOrder(box, { 8, 4, 2 }, "dims"));
  EXPECT_THROW(SortIntoLagrangianOrder(box, { 8, 4, 3 }, "dims"), Error);
}

TEST(LagrangianGrid, DetectsIdOffsetAndSortsByNGenICRule)
{
  ParticleSet set = MakeParticles(4, 10.0, 0.0, 9);
  for (auto& id : set.IDs)
  {
    id += 99; // IDs now start at 100
  }
  const LagrangianGrid grid = SortIntoLagrangianOrder(set, { 0, 0, 0 }, "offset");
  EXPECT_EQ(grid.IdOffset, 100u);
  for (std::size_t l = 0; l < set.Size(); ++l)
  {
    EXPECT_EQ(set.IDs[l], l + 100);
    const std::size_t i = l / 16, j = (l / 4) % 4, k = l % 4;
    EXPECT_FLOAT_EQ(set.Positions[l].x, i * 2.5f);
    EXPECT_FLOAT_EQ(set.Positions[l].y, j * 2.5f);
    EXPECT_FLOAT_EQ(set.Positions[l].z, k * 2.5f);
  }
}
