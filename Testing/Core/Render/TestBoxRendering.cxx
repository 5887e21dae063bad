// The exact renderer in box mode (TetMeshView::Boxes): a LagrangianBoxSet, whose tets are
// implicit, renders as the explicit mesh of the same tets does.
//  - Against an explicit "twin" holding the box set's tets in the box set's order: bit for
//    bit (same corners, densities and order, so the same arithmetic).
//  - Against the serial explicit mesh (tets in Lagrangian order): the per-pixel sums run
//    in another order, so the column density may differ by rounding; colours composite
//    sorted events and come out the same. The bound asserted is 1e-9 relative, and a box
//    set missing one box breaks it (the negative control).
//  - One box holding the whole grid has the serial tet order: bit for bit again.
//  - The union of 3 slabs' box sets, concatenated, renders as the whole grid does.
// For the z = 0 snapshot and a Zel'dovich 32^3 set, perspective and parallel cameras,
// EmissionAbsorption and ColumnDensity, with and without a RayBrick; invalid sets throw.
#include "Core/Common/Error.h"
#include "Core/ICs/ZeldovichGenerator.h"
#include "Core/IO/SnapshotIO.h"
#include "Core/Mesh/LagrangianBlock.h"
#include "Core/Mesh/LagrangianBoxes.h"
#include "Core/Mesh/LagrangianGrid.h"
#include "Core/Mesh/PhaseSpaceMesh.h"
#include "Core/Render/ReferenceRenderer.h"
#include "Core/Render/TransferFunctionPresets.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

using namespace darksheet;

namespace
{

constexpr double Inf = std::numeric_limits<double>::infinity();

struct Input
{
  std::string Name;
  ParticleSet Particles; ///< in Lagrangian order
  LagrangianGrid Grid;
  PhaseSpaceMesh Mesh; ///< serial, explicit
  TransferFunction Transfer;
  double Box = 0.0;
};

Input MakeInput(std::string name, ParticleSet particles)
{
  Input input;
  input.Name = std::move(name);
  input.Particles = std::move(particles);
  input.Grid = SortIntoLagrangianOrder(input.Particles, { 0, 0, 0 }, input.Name);
  input.Mesh = BuildPhaseSpaceMesh(input.Particles, input.Grid);
  input.Box = input.Particles.BoxSize[0];
  const double mean = input.Particles.ParticleMass * input.Grid.NumberOfPoints() /
    (input.Box * input.Box * input.Box);
  input.Transfer =
    SampleTransferFunctionPreset("cosmic-web", mean, input.Box / input.Grid.Dims[0]);
  return input;
}

const Input& Snapshot()
{
  static const Input input = MakeInput("snapshot_003",
    ReadSnapshot(std::string(DARKSHEET_TEST_DATA_DIR) + "/gadget4-n32/hdf5/snapshot_003.hdf5"));
  return input;
}

const Input& Zeldovich()
{
  static const Input input = []
  {
    ZeldovichParameters parameters;
    parameters.GridSize = 32;
    parameters.BoxSize = 100000.0;
    parameters.Seed = 11;
    return MakeInput("zeldovich-32", GenerateZeldovich(parameters));
  }();
  return input;
}

std::vector<const Input*> Inputs()
{
  return { &Snapshot(), &Zeldovich() };
}

std::vector<float> BlockPositions(const Input& input, const LagrangianBlock& block)
{
  std::vector<float> xyz(3 * BlockParticleCount(input.Grid, block));
  for (std::size_t local = 0; local < xyz.size() / 3; ++local)
  {
    const glm::vec3& x = input.Particles.Positions[BlockLagrangianIndex(input.Grid, block, local)];
    std::memcpy(&xyz[3 * local], &x, 12);
  }
  return xyz;
}

LagrangianBoxSet BoxesOfPiece(const Input& input, int piece, int pieces, int edge)
{
  const LagrangianBlock block = SlabOfPiece(input.Grid, piece, pieces);
  return BoxesOfBlock(BlockPositions(input, block).data(), input.Grid, block,
    input.Particles.BoxSize, input.Particles.ParticleMass, edge);
}

/// The boxes of `pieces` slabs concatenated into one set, as a rank holds what it received.
LagrangianBoxSet UnionOfSlabs(const Input& input, int pieces, int edge)
{
  LagrangianBoxSet all;
  for (int piece = 0; piece < pieces; ++piece)
  {
    const LagrangianBoxSet slab = BoxesOfPiece(input, piece, pieces, edge);
    if (piece == 0)
    {
      all.Grid = slab.Grid;
      all.BoxSize = slab.BoxSize;
      all.TetMass = slab.TetMass;
    }
    for (std::size_t box = 0; box < slab.Boxes.size(); ++box)
    {
      all.Append(slab.Boxes[box], slab.Points.data() + 3 * slab.FirstPoint[box]);
    }
  }
  return all;
}

/// The explicit mesh of the box set's tets in the set's order, 4 points of its own per tet.
PhaseSpaceMesh ExplicitTwin(const LagrangianBoxSet& set)
{
  PhaseSpaceMesh mesh;
  const std::size_t tets = set.NumberOfTets();
  mesh.Points.resize(12 * tets);
  mesh.Connectivity.resize(4 * tets);
  mesh.Density.resize(tets);
  for (std::size_t tet = 0; tet < tets; ++tet)
  {
    float corners[4][3];
    TetCornerPositions(set, tet, corners);
    std::memcpy(&mesh.Points[12 * tet], corners, sizeof(corners));
    for (int v = 0; v < 4; ++v)
    {
      mesh.Connectivity[4 * tet + v] = static_cast<std::uint32_t>(4 * tet + v);
    }
    mesh.Density[tet] = TetDensity(set, tet);
  }
  return mesh;
}

struct Case
{
  std::string Name;
  Camera View;
  RenderMode Mode;
  bool WithBrick;
};

/// Perspective and parallel, both modes, with and without a brick (not for the parallel
/// column density, which takes none).
std::vector<Case> Cases(double box)
{
  Camera perspective;
  perspective.Position = { 1.9 * box, 0.7 * box, 1.35 * box };
  perspective.FocalPoint = glm::dvec3(0.5 * box);
  perspective.ViewUp = { 0.0, 0.0, 1.0 };
  perspective.ViewAngleDegrees = 38.0;
  Camera parallel = perspective;
  parallel.Parallel = true;
  parallel.ParallelScale = 0.75 * box;
  std::vector<Case> cases;
  for (const bool isParallel : { false, true })
  {
    for (const RenderMode mode : { RenderMode::EmissionAbsorption, RenderMode::ColumnDensity })
    {
      for (const bool brick : { false, true })
      {
        if (isParallel && mode == RenderMode::ColumnDensity && brick)
        {
          continue;
        }
        cases.push_back({ std::string(isParallel ? "parallel" : "perspective") +
            (mode == RenderMode::ColumnDensity ? " column density" : " emission-absorption") +
            (brick ? " with brick" : ""),
          isParallel ? parallel : perspective, mode, brick });
      }
    }
  }
  return cases;
}

ReferenceImage Render(const TetMeshView& mesh, const Input& input, const Case& c)
{
  ReferenceRenderSettings settings;
  settings.Width = 80;
  settings.Height = 64;
  settings.Mode = c.Mode;
  settings.NumberOfThreads = 2;
  if (c.WithBrick)
  {
    // An inner brick with faces through the web, and an outer face (unbounded).
    settings.Brick.Enabled = true;
    settings.Brick.Min = { 0.35 * input.Box, -Inf, 0.2 * input.Box };
    settings.Brick.Max = { Inf, 0.68 * input.Box, 0.9 * input.Box };
  }
  return RenderReferenceExact(mesh, c.View, input.Transfer, settings);
}

bool BitIdentical(const ReferenceImage& a, const ReferenceImage& b)
{
  return a.Width == b.Width && a.Height == b.Height && a.Events == b.Events &&
    std::memcmp(a.RGBA.data(), b.RGBA.data(), a.RGBA.size() * sizeof(a.RGBA[0])) == 0 &&
    std::memcmp(a.ColumnDensity.data(), b.ColumnDensity.data(), a.ColumnDensity.size() * 8) == 0;
}

/// Largest differences, relative to the image's largest value of each quantity.
struct Difference
{
  double Colour = 0.0;
  double Column = 0.0;
  double Max() const { return std::max(this->Colour, this->Column); }
};

Difference Compare(const ReferenceImage& a, const ReferenceImage& b)
{
  double colourScale = 0.0, columnScale = 0.0, colour = 0.0, column = 0.0;
  for (std::size_t i = 0; i < a.RGBA.size(); ++i)
  {
    for (int c = 0; c < 4; ++c)
    {
      colourScale = std::max(colourScale, std::abs(a.RGBA[i][c]));
      colour = std::max(colour, std::abs(a.RGBA[i][c] - b.RGBA[i][c]));
    }
    columnScale = std::max(columnScale, std::abs(a.ColumnDensity[i]));
    column = std::max(column, std::abs(a.ColumnDensity[i] - b.ColumnDensity[i]));
  }
  Difference d;
  d.Colour = colourScale > 0.0 ? colour / colourScale : colour;
  d.Column = columnScale > 0.0 ? column / columnScale : column;
  return d;
}

constexpr double Bound = 1e-9;

} // namespace

TEST(BoxRendering, BoxSetRendersAsItsExplicitTwinBitForBit)
{
  for (const Input* input : Inputs())
  {
    const LagrangianBoxSet boxes = BoxesOfPiece(*input, 0, 1, 8);
    const PhaseSpaceMesh twin = ExplicitTwin(boxes);
    for (const Case& c : Cases(input->Box))
    {
      const ReferenceImage fromBoxes = Render(ViewOfBoxes(boxes), *input, c);
      const ReferenceImage fromTwin = Render(twin.View(), *input, c);
      EXPECT_GT(fromBoxes.Events, 0u) << input->Name << ", " << c.Name;
      EXPECT_TRUE(BitIdentical(fromBoxes, fromTwin)) << input->Name << ", " << c.Name;
    }
  }
}

TEST(BoxRendering, BoxSetRendersAsTheSerialMesh)
{
  for (const Input* input : Inputs())
  {
    const LagrangianBoxSet boxes = BoxesOfPiece(*input, 0, 1, 8);
    const LagrangianBoxSet missing = [&] // the negative control: one box fewer
    {
      LagrangianBoxSet set;
      set.Grid = boxes.Grid;
      set.BoxSize = boxes.BoxSize;
      set.TetMass = boxes.TetMass;
      for (std::size_t box = 0; box < boxes.Boxes.size(); ++box)
      {
        if (box != 37)
        {
          set.Append(boxes.Boxes[box], boxes.Points.data() + 3 * boxes.FirstPoint[box]);
        }
      }
      return set;
    }();
    for (const Case& c : Cases(input->Box))
    {
      const ReferenceImage serial = Render(input->Mesh.View(), *input, c);
      const ReferenceImage fromBoxes = Render(ViewOfBoxes(boxes), *input, c);
      const Difference d = Compare(serial, fromBoxes);
      std::printf("%s, %s: box render vs serial mesh: %s (colour %.3g, column %.3g relative)\n",
        input->Name.c_str(), c.Name.c_str(),
        BitIdentical(serial, fromBoxes) ? "bit-identical" : "differs", d.Colour, d.Column);
      EXPECT_LE(d.Max(), Bound) << input->Name << ", " << c.Name;
      EXPECT_EQ(serial.Events, fromBoxes.Events) << input->Name << ", " << c.Name;
      const Difference control = Compare(serial, Render(ViewOfBoxes(missing), *input, c));
      EXPECT_GT(control.Max(), 1e3 * Bound)
        << input->Name << ", " << c.Name << ": a missing box must show";
    }
  }
}

TEST(BoxRendering, OneBoxOfTheWholeGridRendersAsTheSerialMeshBitForBit)
{
  for (const Input* input : Inputs())
  {
    const LagrangianBoxSet one = BoxesOfPiece(*input, 0, 1, input->Grid.Dims[0]);
    ASSERT_EQ(one.Boxes.size(), 1u);
    for (const Case& c : Cases(input->Box))
    {
      EXPECT_TRUE(BitIdentical(
        Render(input->Mesh.View(), *input, c), Render(ViewOfBoxes(one), *input, c)))
        << input->Name << ", " << c.Name;
    }
  }
}

TEST(BoxRendering, UnionOfSlabBoxesRendersAsTheWholeGrid)
{
  for (const Input* input : Inputs())
  {
    const LagrangianBoxSet slabs = UnionOfSlabs(*input, 3, 6);
    const LagrangianBoxSet whole = BoxesOfPiece(*input, 0, 1, 6);
    ASSERT_EQ(slabs.NumberOfTets(), whole.NumberOfTets());
    const PhaseSpaceMesh twin = ExplicitTwin(slabs);
    for (const Case& c : Cases(input->Box))
    {
      const ReferenceImage fromSlabs = Render(ViewOfBoxes(slabs), *input, c);
      EXPECT_TRUE(BitIdentical(fromSlabs, Render(twin.View(), *input, c)))
        << input->Name << ", " << c.Name;
      const Difference d = Compare(Render(ViewOfBoxes(whole), *input, c), fromSlabs);
      EXPECT_LE(d.Max(), Bound) << input->Name << ", " << c.Name;
      EXPECT_LE(Compare(Render(input->Mesh.View(), *input, c), fromSlabs).Max(), Bound)
        << input->Name << ", " << c.Name;
    }
  }
}

TEST(BoxRendering, InvalidBoxSetsThrow)
{
  const Input& input = Zeldovich();
  const Case c = Cases(input.Box)[0];
  const LagrangianBoxSet boxes = BoxesOfPiece(input, 0, 2, 8);
  auto expectThrow = [&](const TetMeshView& view, const std::string& what)
  {
    try
    {
      Render(view, input, c);
      ADD_FAILURE() << what << ": no error";
    }
    catch (const Error& e)
    {
      EXPECT_NE(std::string(e.what()).find("Lagrangian box set"), std::string::npos) << e.what();
    }
  };
  TetMeshView wrongCount = ViewOfBoxes(boxes);
  wrongCount.NumberOfTets += 6;
  expectThrow(wrongCount, "tet count");
  TetMeshView withDensity = ViewOfBoxes(boxes);
  withDensity.Density = input.Mesh.Density.data();
  expectThrow(withDensity, "explicit arrays as well");
  LagrangianBoxSet shortPoints = boxes;
  shortPoints.Points.resize(shortPoints.Points.size() - 3);
  expectThrow(ViewOfBoxes(shortPoints), "points missing");
  LagrangianBoxSet badOffsets = boxes;
  badOffsets.FirstTet[3] += 6;
  expectThrow(ViewOfBoxes(badOffsets), "tet offsets");
  LagrangianBoxSet noBox = boxes;
  noBox.BoxSize[1] = 0.0;
  expectThrow(ViewOfBoxes(noBox), "box size");

  // An empty set renders an empty image.
  const LagrangianBoxSet empty;
  const ReferenceImage image = Render(ViewOfBoxes(empty), input, c);
  EXPECT_EQ(image.Events, 0u);
  for (const glm::dvec4& rgba : image.RGBA)
  {
    EXPECT_EQ(rgba, glm::dvec4(0.0));
  }
}
