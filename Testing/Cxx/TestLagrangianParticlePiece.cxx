// BuildMesh off: output 0 is the Lagrangian particle piece. For the reader (three formats)
// and the Zel'dovich source, whole grid and pieces cut in one process, the particle piece
// has no cells and its points are exactly the first BlockParticleCount points of the tet
// piece (positions, velocities, IDs and ghost flags bit for bit), with the tet piece's
// field data less PeriodicCopySource, and the Particles output is the same in both modes.
#include "vtkAbstractArray.h"
#include "vtkCallbackCommand.h"
#include "vtkCommand.h"
#include "vtkDataArray.h"
#include "vtkDataSetAttributes.h"
#include "vtkFieldData.h"
#include "vtkLeadingTuplesView.h"
#include "vtkNBodySnapshotReader.h"
#include "vtkNBodySnapshotWriter.h"
#include "vtkNew.h"
#include "vtkPhaseSpaceMeshBuilder.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkSmartPointer.h"
#include "vtkStringArray.h"
#include "vtkUnstructuredGrid.h"
#include "vtkVariant.h"
#include "vtkZeldovichSource.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <tuple>
#include <vector>

namespace
{

const std::string DataDir = DARKSHEET_TEST_DATA_DIR "/gadget4-n32";

// The same piece in both modes, and the particles output of each.
struct BothModes
{
  vtkSmartPointer<vtkUnstructuredGrid> Tets, Particles;
  vtkSmartPointer<vtkPolyData> TetsPort1, ParticlesPort1;
};

template <typename Algorithm>
BothModes UpdateBoth(Algorithm* algorithm, int piece, int pieces)
{
  BothModes both;
  for (bool buildMesh : { true, false })
  {
    algorithm->SetBuildMesh(buildMesh);
    algorithm->UpdatePiece(piece, pieces, 0);
    vtkNew<vtkUnstructuredGrid> mesh;
    mesh->DeepCopy(algorithm->GetOutput());
    vtkNew<vtkPolyData> particles;
    particles->DeepCopy(algorithm->GetParticlesOutput());
    (buildMesh ? both.Tets : both.Particles) = mesh;
    (buildMesh ? both.TetsPort1 : both.ParticlesPort1) = particles;
  }
  return both;
}

// The first `count` tuples of two arrays of the same name hold the same bytes.
void ExpectSameLeadingTuples(
  vtkAbstractArray* expected, vtkAbstractArray* actual, vtkIdType count, const std::string& what)
{
  ASSERT_NE(expected, nullptr) << what;
  ASSERT_NE(actual, nullptr) << what;
  ASSERT_EQ(actual->GetDataType(), expected->GetDataType()) << what;
  ASSERT_EQ(actual->GetNumberOfComponents(), expected->GetNumberOfComponents()) << what;
  ASSERT_EQ(actual->GetNumberOfTuples(), count) << what;
  ASSERT_GE(expected->GetNumberOfTuples(), count) << what;
  const std::size_t bytes = static_cast<std::size_t>(count) * expected->GetNumberOfComponents() *
    expected->GetDataTypeSize();
  EXPECT_EQ(std::memcmp(actual->GetVoidPointer(0), expected->GetVoidPointer(0), bytes), 0)
    << what << ": not bit-identical";
}

void ExpectSameFieldValues(
  vtkAbstractArray* expected, vtkAbstractArray* actual, const std::string& what)
{
  ASSERT_NE(actual, nullptr) << what << " is missing";
  ASSERT_EQ(actual->GetNumberOfValues(), expected->GetNumberOfValues()) << what;
  ASSERT_EQ(actual->GetDataType(), expected->GetDataType()) << what;
  for (vtkIdType v = 0; v < expected->GetNumberOfValues(); ++v)
  {
    // As text, so that a NaN (a header without h) equals itself.
    EXPECT_EQ(actual->GetVariantValue(v).ToString(), expected->GetVariantValue(v).ToString())
      << what << "[" << v << "]";
  }
}

void CheckParticlePiece(const BothModes& both, const std::string& label)
{
  vtkUnstructuredGrid* tets = both.Tets;
  vtkUnstructuredGrid* piece = both.Particles;
  auto* block =
    vtkDataArray::SafeDownCast(tets->GetFieldData()->GetAbstractArray("LagrangianBlock"));
  auto* dims =
    vtkDataArray::SafeDownCast(tets->GetFieldData()->GetAbstractArray("LagrangianDimensions"));
  ASSERT_NE(block, nullptr) << label;
  ASSERT_NE(dims, nullptr) << label;
  const auto nx = static_cast<vtkIdType>(dims->GetComponent(0, 0));
  const auto plane = static_cast<vtkIdType>(dims->GetComponent(1, 0) * dims->GetComponent(2, 0));
  const auto i0 = static_cast<vtkIdType>(block->GetComponent(0, 0));
  const auto i1 = static_cast<vtkIdType>(block->GetComponent(1, 0));
  const bool whole = i0 == 0 && i1 == nx;
  // darksheet::BlockParticleCount: the owned planes and, for a non-empty slab, its ghost plane.
  const vtkIdType count = i1 > i0 ? (i1 - i0 + (whole ? 0 : 1)) * plane : 0;

  EXPECT_EQ(piece->GetNumberOfCells(), 0) << label;
  ASSERT_EQ(piece->GetNumberOfPoints(), count) << label;
  ASSERT_GE(tets->GetNumberOfPoints(), count) << label;
  if (count > 0)
  {
    ExpectSameLeadingTuples(
      tets->GetPoints()->GetData(), piece->GetPoints()->GetData(), count, label + " points");
  }
  for (const char* name : { "Velocity", "ParticleID" })
  {
    ExpectSameLeadingTuples(tets->GetPointData()->GetAbstractArray(name),
      piece->GetPointData()->GetAbstractArray(name), count, label + " " + name);
  }
  const char* ghostName = vtkDataSetAttributes::GhostArrayName();
  vtkAbstractArray* tetGhosts = tets->GetPointData()->GetAbstractArray(ghostName);
  EXPECT_EQ(tetGhosts == nullptr, whole) << label << ": a ghost array exactly on pieces";
  if (tetGhosts)
  {
    ExpectSameLeadingTuples(
      tetGhosts, piece->GetPointData()->GetAbstractArray(ghostName), count, label + " ghosts");
  }
  else
  {
    EXPECT_EQ(piece->GetPointData()->GetAbstractArray(ghostName), nullptr) << label;
  }

  vtkFieldData* expected = tets->GetFieldData();
  vtkFieldData* actual = piece->GetFieldData();
  EXPECT_EQ(actual->GetAbstractArray("PeriodicCopySource"), nullptr) << label;
  EXPECT_EQ(actual->GetNumberOfArrays(), expected->GetNumberOfArrays() - 1) << label;
  for (int a = 0; a < expected->GetNumberOfArrays(); ++a)
  {
    const std::string name = expected->GetArrayName(a);
    if (name != "PeriodicCopySource" && name != "PointOrder")
    {
      ExpectSameFieldValues(expected->GetAbstractArray(a), actual->GetAbstractArray(name.c_str()),
        label + " field " + name);
    }
  }
  auto* order = vtkStringArray::SafeDownCast(actual->GetAbstractArray("PointOrder"));
  ASSERT_NE(order, nullptr) << label;
  EXPECT_EQ(order->GetValue(0), vtkPhaseSpaceMeshBuilder::ParticlePiecePointOrder) << label;

  // The Particles output does not depend on BuildMesh.
  const vtkIdType owned = both.TetsPort1->GetNumberOfPoints();
  EXPECT_EQ(owned, i1 > i0 ? (i1 - i0) * plane : 0) << label;
  ASSERT_EQ(both.ParticlesPort1->GetNumberOfPoints(), owned) << label;
  if (owned > 0)
  {
    ExpectSameLeadingTuples(both.TetsPort1->GetPoints()->GetData(),
      both.ParticlesPort1->GetPoints()->GetData(), owned, label + " port 1 points");
  }
  for (const char* name : { "Velocity", "ParticleID" })
  {
    ExpectSameLeadingTuples(both.TetsPort1->GetPointData()->GetAbstractArray(name),
      both.ParticlesPort1->GetPointData()->GetAbstractArray(name), owned,
      label + " port 1 " + name);
  }
}

template <typename Algorithm>
void CheckEveryPieceCount(Algorithm* algorithm, const std::string& label)
{
  for (int pieces : { 1, 2, 3, 40 })
  {
    for (int piece = 0; piece < pieces; ++piece)
    {
      CheckParticlePiece(UpdateBoth(algorithm, piece, pieces),
        label + ", piece " + std::to_string(piece) + " of " + std::to_string(pieces));
    }
  }
}

} // namespace

TEST(LagrangianParticlePiece, ReaderGivesTheFirstPointsOfTheTetPiece)
{
  for (const std::string& file : { DataDir + "/hdf5/snapshot_002.hdf5",
         DataDir + "/format2/snapshot_001", DataDir + "/format2_gadget2header/snapshot_003" })
  {
    if (!std::filesystem::exists(file))
    {
      ADD_FAILURE() << file << " is missing";
      continue;
    }
    vtkNew<vtkNBodySnapshotReader> reader;
    reader->SetFileName(file.c_str());
    CheckEveryPieceCount(reader.Get(), file);
  }
}

TEST(LagrangianParticlePiece, ZeldovichSourceGivesTheFirstPointsOfTheTetPiece)
{
  for (int mode : { vtkZeldovichSource::CosmicWeb, vtkZeldovichSource::Pancake })
  {
    vtkNew<vtkZeldovichSource> source;
    source->SetGridSize(20);
    source->SetMode(mode);
    CheckEveryPieceCount(source.Get(), "Zel'dovich mode " + std::to_string(mode));
  }
}

// About 32 bytes per particle (float position and velocity, 64-bit ID; a ghost byte on
// pieces) against about 190 for the tets.
TEST(LagrangianParticlePiece, SmallerThanTheTetPiece)
{
  vtkNew<vtkZeldovichSource> source;
  source->SetGridSize(32);
  const BothModes serial = UpdateBoth(source.Get(), 0, 1);
  const double particles = 32768.0;
  const double pieceBytes = 1024.0 * serial.Particles->GetActualMemorySize() / particles;
  const double tetBytes = 1024.0 * serial.Tets->GetActualMemorySize() / particles;
  std::cout << "bytes per particle: particle piece " << pieceBytes << ", tet piece " << tetBytes
            << "\n";
  EXPECT_LT(pieceBytes, 34.0);
  EXPECT_GT(tetBytes, 5 * pieceBytes);
  // Serially the Particles output is the same particles: it shares the piece's arrays.
  source->SetBuildMesh(false);
  source->Update();
  vtkUnstructuredGrid* piece = source->GetOutput();
  vtkPolyData* owned = source->GetParticlesOutput();
  ASSERT_EQ(owned->GetNumberOfPoints(), 32768);
  EXPECT_EQ(owned->GetPoints()->GetData(), piece->GetPoints()->GetData());
  for (const char* name : { "Velocity", "ParticleID" })
  {
    EXPECT_EQ(owned->GetPointData()->GetArray(name), piece->GetPointData()->GetArray(name)) << name;
  }
}

// On a slab the Particles output views the first points of the particle piece: the same
// memory, alive as long as either output holds it.
TEST(LagrangianParticlePiece, ParticlesOutputViewsThePiece)
{
  vtkSmartPointer<vtkDataArray> viewed;
  std::vector<float> expected;
  {
    vtkNew<vtkZeldovichSource> source;
    source->SetGridSize(16);
    source->SetBuildMesh(false);
    source->UpdatePiece(1, 3, 0);
    vtkUnstructuredGrid* piece = source->GetOutput();
    vtkPolyData* owned = source->GetParticlesOutput();
    ASSERT_EQ(owned->GetNumberOfPoints(), 5 * 256); // planes 5..9 of 16
    ASSERT_EQ(piece->GetNumberOfPoints(), 6 * 256); // and the ghost plane
    for (const char* name : { "Velocity", "ParticleID" })
    {
      EXPECT_EQ(owned->GetPointData()->GetArray(name)->GetVoidPointer(0),
        piece->GetPointData()->GetArray(name)->GetVoidPointer(0))
        << name;
    }
    viewed = owned->GetPoints()->GetData();
    EXPECT_EQ(viewed->GetVoidPointer(0), piece->GetPoints()->GetData()->GetVoidPointer(0));
    auto* xyz = static_cast<float*>(viewed->GetVoidPointer(0));
    expected.assign(xyz, xyz + 3 * 5 * 256);
    // A second execution replaces both outputs: the old view keeps its memory.
    source->SetSeed(43);
    source->UpdatePiece(1, 3, 0);
  } // and the source and its outputs go
  ASSERT_EQ(viewed->GetNumberOfTuples(), 5 * 256);
  auto* xyz = static_cast<float*>(viewed->GetVoidPointer(0));
  EXPECT_TRUE(std::equal(expected.begin(), expected.end(), xyz));
  EXPECT_EQ(vtkLeadingTuplesView::NumberOfHeldOwners(), 1u) << "the one view left holds its owner";
  viewed = nullptr;
  EXPECT_EQ(vtkLeadingTuplesView::NumberOfHeldOwners(), 0u) << "every view gone, every owner freed";
}

TEST(LagrangianParticlePiece, BadInputGivesEmptyOutputs)
{
  const auto dir = std::filesystem::path(DARKSHEET_TEST_OUTPUT_DIR) / "particle-piece-bad-input";
  std::filesystem::create_directories(dir);
  std::ifstream in(DataDir + "/format2/snapshot_000", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 4 * 32768u);
  const std::string truncated = bytes.substr(0, bytes.size() / 2);
  std::string duplicate = bytes; // the ID block is last: particle 1 gets particle 0's ID
  const std::size_t ids = duplicate.size() - 4 - 4 * 32768;
  std::copy_n(duplicate.data() + ids, 4, duplicate.data() + ids + 4);
  for (const auto& [name, content, expected] :
    { std::make_tuple("truncated", truncated, "truncated"),
      std::make_tuple("duplicate_id", duplicate, "duplicate particle ID") })
  {
    const auto file = dir / name;
    std::ofstream(file, std::ios::binary)
      .write(content.data(), static_cast<std::streamsize>(content.size()));
    vtkNew<vtkNBodySnapshotReader> reader;
    std::string messages;
    vtkNew<vtkCallbackCommand> callback;
    callback->SetClientData(&messages);
    callback->SetCallback([](vtkObject*, unsigned long, void* text, void* data)
      { *static_cast<std::string*>(text) += static_cast<const char*>(data); });
    reader->AddObserver(vtkCommand::ErrorEvent, callback);
    reader->SetFileName(file.string().c_str());
    reader->SetBuildMesh(false);
    reader->Update();
    EXPECT_EQ(reader->GetOutput()->GetNumberOfPoints(), 0) << name;
    EXPECT_EQ(reader->GetOutput()->GetFieldData()->GetNumberOfArrays(), 0) << name;
    EXPECT_EQ(reader->GetParticlesOutput()->GetNumberOfPoints(), 0) << name;
    EXPECT_NE(messages.find(name), std::string::npos) << messages;
    EXPECT_NE(messages.find(expected), std::string::npos) << messages;
  }
}

// The writer writes a piece's own particles: not its ghost plane (nor, for the tets, the
// periodic copies). Read back on the slab's grid, they are the piece's first points.
TEST(LagrangianParticlePiece, WriterWritesTheOwnedParticles)
{
  const auto dir = std::filesystem::path(DARKSHEET_TEST_OUTPUT_DIR) / "particle-piece-writer";
  std::filesystem::create_directories(dir);
  vtkNew<vtkNBodySnapshotReader> reader;
  reader->SetFileName((DataDir + "/hdf5/snapshot_003.hdf5").c_str());
  for (int pieces : { 1, 3 })
  {
    for (bool buildMesh : { false, true })
    {
      const int piece = pieces - 1;
      reader->SetBuildMesh(buildMesh);
      reader->UpdatePiece(piece, pieces, 0);
      vtkUnstructuredGrid* input = reader->GetOutput();
      const int i0 = piece * 32 / pieces, i1 = (piece + 1) * 32 / pieces;
      const auto file =
        dir / ("piece" + std::to_string(pieces) + (buildMesh ? "-tets" : "-particles") + ".hdf5");
      vtkNew<vtkNBodySnapshotWriter> writer;
      writer->SetInputData(input);
      writer->SetFileName(file.string().c_str());
      writer->Write();
      vtkNew<vtkNBodySnapshotReader> back;
      back->SetFileName(file.string().c_str());
      back->SetLagrangianDimensions(i1 - i0, 32, 32);
      back->SetBuildMesh(false);
      back->Update();
      const vtkIdType owned = (i1 - i0) * 1024;
      const std::string label = file.filename().string();
      ASSERT_EQ(back->GetOutput()->GetNumberOfPoints(), owned) << label;
      ExpectSameLeadingTuples(input->GetPoints()->GetData(),
        back->GetOutput()->GetPoints()->GetData(), owned, label + " positions");
      ExpectSameLeadingTuples(input->GetPointData()->GetAbstractArray("ParticleID"),
        back->GetOutput()->GetPointData()->GetAbstractArray("ParticleID"), owned, label + " IDs");
    }
  }
}
