// The reader end to end on the real GADGET-4 snapshots: one snapshot in three formats gives
// one mesh, and the mesh satisfies the tessellation's invariants.
#include "vtkCallbackCommand.h"
#include "vtkCellArray.h"
#include "vtkCellData.h"
#include "vtkCommand.h"
#include "vtkDataArray.h"
#include "vtkDataSetAttributes.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkInformation.h"
#include "vtkNBodySnapshotReader.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkSignedCharArray.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkTetra.h"
#include "vtkUnstructuredGrid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

namespace
{

const std::string DataDir = DARKSHEET_TEST_DATA_DIR "/gadget4-n32";

std::string Snapshot(const std::string& variant, int number)
{
  const std::string name = "snapshot_00" + std::to_string(number);
  return DataDir + "/" + variant + "/" + name + (variant == "hdf5" ? ".hdf5" : "");
}

double Field(vtkDataObject* data, const char* name, int index = 0)
{
  auto* a = vtkDataArray::SafeDownCast(data->GetFieldData()->GetAbstractArray(name));
  return a ? a->GetComponent(index, 0) : std::nan("");
}

struct MeshSums
{
  double SignedVolume = 0.0;
  double Mass = 0.0;
  double MaxExtent = 0.0;
};

MeshSums Sum(vtkUnstructuredGrid* mesh)
{
  MeshSums sums;
  auto* density = vtkFloatArray::SafeDownCast(mesh->GetCellData()->GetArray("Density"));
  auto* parity = vtkSignedCharArray::SafeDownCast(mesh->GetCellData()->GetArray("StreamParity"));
  vtkNew<vtkIdList> ids;
  for (vtkIdType c = 0; c < mesh->GetNumberOfCells(); ++c)
  {
    mesh->GetCellPoints(c, ids);
    double x[4][3];
    for (int v = 0; v < 4; ++v)
    {
      mesh->GetPoint(ids->GetId(v), x[v]);
    }
    double e[3][3];
    for (int v = 0; v < 3; ++v)
    {
      for (int a = 0; a < 3; ++a)
      {
        e[v][a] = x[v + 1][a] - x[0][a];
        sums.MaxExtent = std::max(sums.MaxExtent, std::abs(e[v][a]));
      }
    }
    const double volume = (e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) -
                            e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
                            e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0])) /
      6.0;
    sums.SignedVolume += volume;
    sums.Mass += density->GetValue(c) * std::abs(volume);
    EXPECT_EQ(parity->GetValue(c), volume < 0 ? -1 : 1);
  }
  return sums;
}

// Collects the text of every ErrorEvent an algorithm raises.
struct ErrorCatcher
{
  std::string Messages;
  vtkNew<vtkCallbackCommand> Callback;
  explicit ErrorCatcher(vtkObject* observed)
  {
    this->Callback->SetClientData(this);
    this->Callback->SetCallback([](vtkObject*, unsigned long, void* self, void* data)
      { static_cast<ErrorCatcher*>(self)->Messages += static_cast<const char*>(data); });
    observed->AddObserver(vtkCommand::ErrorEvent, this->Callback);
  }
};

vtkSmartPointer<vtkUnstructuredGrid> ReadMesh(const std::string& file)
{
  vtkNew<vtkNBodySnapshotReader> reader;
  reader->SetFileName(file.c_str());
  reader->Update();
  vtkSmartPointer<vtkUnstructuredGrid> mesh = reader->GetOutput();
  return mesh;
}

} // namespace

TEST(NBodySnapshotReader, RealSnapshotMeshInvariants)
{
  for (int snapshot = 0; snapshot < 4; ++snapshot)
  {
    vtkSmartPointer<vtkUnstructuredGrid> mesh = ReadMesh(Snapshot("hdf5", snapshot));
    ASSERT_EQ(mesh->GetNumberOfCells(), 6 * 32768);
    const double box = Field(mesh, "BoxSize");
    const double mass = Field(mesh, "ParticleMass");
    EXPECT_DOUBLE_EQ(box, 50000.0);
    EXPECT_NEAR(mass, 31.75450602, 1e-8);
    EXPECT_EQ(Field(mesh, "NumberOfLagrangianPoints"), 32768.0);
    EXPECT_EQ(Field(mesh, "LagrangianDimensions", 2), 32.0);
    const MeshSums sums = Sum(mesh);
    // Sum of signed volumes = box volume (degree-1 map of the torus), to float rounding.
    EXPECT_NEAR(sums.SignedVolume / (box * box * box), 1.0, 1e-5) << "snapshot " << snapshot;
    EXPECT_NEAR(sums.Mass / (32768 * mass), 1.0, 1e-5) << "snapshot " << snapshot;
    // Every tet whole: well under half a box in every direction.
    EXPECT_LT(sums.MaxExtent, 0.5 * box) << "snapshot " << snapshot;
  }
}

TEST(NBodySnapshotReader, ThreeFormatsGiveTheSameMesh)
{
  for (int snapshot = 0; snapshot < 4; ++snapshot)
  {
    vtkSmartPointer<vtkUnstructuredGrid> h5 = ReadMesh(Snapshot("hdf5", snapshot));
    for (const char* variant : { "format2", "format2_gadget2header" })
    {
      vtkSmartPointer<vtkUnstructuredGrid> f2 = ReadMesh(Snapshot(variant, snapshot));
      ASSERT_EQ(f2->GetNumberOfPoints(), h5->GetNumberOfPoints()) << variant;
      ASSERT_EQ(f2->GetNumberOfCells(), h5->GetNumberOfCells()) << variant;
      // Particles: the format-2 files are one float -> integer-grid -> float round trip away
      // (README: <= 1.53e-5 kpc/h). Periodic copies sit at x + 50000, where one float ulp is
      // 2^-8 = 0.0039, so the same tiny difference can round to one ulp there.
      double maxDiff[2] = { 0.0, 0.0 };
      for (vtkIdType p = 0; p < h5->GetNumberOfPoints(); ++p)
      {
        const double* a = h5->GetPoint(p);
        double b[3];
        f2->GetPoint(p, b);
        for (int d = 0; d < 3; ++d)
        {
          double& m = maxDiff[p < 32768 ? 0 : 1];
          m = std::max(m, std::abs(a[d] - b[d]));
        }
      }
      EXPECT_LT(maxDiff[0], 2e-5) << variant << " snapshot " << snapshot;
      EXPECT_LE(maxDiff[1], 0.0039063) << variant << " snapshot " << snapshot;
      vtkDataArray* ca = h5->GetCells()->GetConnectivityArray();
      vtkDataArray* cb = f2->GetCells()->GetConnectivityArray();
      vtkIdType differing = 0;
      for (vtkIdType i = 0; i < ca->GetNumberOfValues(); ++i)
      {
        differing += ca->GetComponent(i, 0) != cb->GetComponent(i, 0);
      }
      EXPECT_EQ(differing, 0) << variant << " snapshot " << snapshot;
      auto* ia = h5->GetPointData()->GetArray("ParticleID");
      auto* ib = f2->GetPointData()->GetArray("ParticleID");
      for (vtkIdType p = 0; p < h5->GetNumberOfPoints(); p += 97)
      {
        EXPECT_EQ(ia->GetComponent(p, 0), ib->GetComponent(p, 0));
      }
    }
  }
}

TEST(NBodySnapshotReader, LagrangianOrderAndFieldData)
{
  vtkNew<vtkNBodySnapshotReader> reader;
  reader->SetFileName(Snapshot("hdf5", 3).c_str());
  reader->Update();
  vtkUnstructuredGrid* mesh = reader->GetOutput();
  vtkPolyData* particles = reader->GetParticlesOutput();
  EXPECT_EQ(particles->GetNumberOfPoints(), 32768);
  EXPECT_EQ(particles->GetNumberOfVerts(), 32768);
  vtkDataArray* ids = mesh->GetPointData()->GetArray("ParticleID");
  for (vtkIdType p = 0; p < 32768; ++p)
  {
    ASSERT_EQ(ids->GetComponent(p, 0), p + 1); // N-GenIC: ID = Lagrangian index + 1
  }
  EXPECT_NEAR(Field(mesh, "ScaleFactor"), 1.0, 1e-12);
  EXPECT_NEAR(Field(mesh, "Redshift"), 0.0, 1e-12);
  vtkInformation* info = reader->GetOutputInformation(0);
  ASSERT_TRUE(info->Has(vtkStreamingDemandDrivenPipeline::TIME_STEPS()));
  EXPECT_NEAR(info->Get(vtkStreamingDemandDrivenPipeline::TIME_STEPS())[0], 1.0, 1e-12);
  ASSERT_NE(mesh->GetFieldData()->GetAbstractArray("DensityUnit"), nullptr);
  // 32-bit connectivity where it fits.
  EXPECT_FALSE(mesh->GetCells()->IsStorage64Bit());
}

TEST(NBodySnapshotReader, BadInputGivesEmptyOutputAndNoCrash)
{
  const auto dir = std::filesystem::path(DARKSHEET_TEST_OUTPUT_DIR) / "bad-input";
  std::filesystem::create_directories(dir);
  std::ifstream in(Snapshot("format2", 0), std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto expectCleanFailure = [](const std::filesystem::path& file, const std::string& what)
  {
    vtkNew<vtkNBodySnapshotReader> reader;
    ErrorCatcher errors(reader);
    reader->SetFileName(file.string().c_str());
    reader->Update();
    EXPECT_EQ(reader->GetOutput()->GetNumberOfCells(), 0) << what;
    EXPECT_EQ(reader->GetParticlesOutput()->GetNumberOfPoints(), 0) << what;
    EXPECT_NE(errors.Messages.find(file.filename().string()), std::string::npos)
      << what << ": the error must name the file, got: " << errors.Messages;
    return errors.Messages;
  };
  for (std::size_t cut : { std::size_t(0), std::size_t(100), bytes.size() / 2, bytes.size() - 4 })
  {
    const auto file = dir / ("truncated_" + std::to_string(cut));
    std::ofstream(file, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(cut));
    expectCleanFailure(file, "truncated at " + std::to_string(cut));
  }
  // Duplicate ID: the ID block is the last block; overwrite particle 1's ID with particle 0's.
  {
    std::string dup = bytes;
    const std::size_t idPayload = dup.size() - 4 - 4 * 32768;
    std::copy_n(dup.data() + idPayload, 4, dup.data() + idPayload + 4);
    const auto file = dir / "duplicate_id";
    std::ofstream(file, std::ios::binary)
      .write(dup.data(), static_cast<std::streamsize>(dup.size()));
    const std::string message = expectCleanFailure(file, "duplicate ID");
    EXPECT_NE(message.find("duplicate particle ID"), std::string::npos) << message;
  }
  // A NaN position: the POS block follows HEAD (288 bytes with the 192-byte header) and
  // its label record (16 bytes) and size marker (4 bytes).
  {
    std::string nan = bytes;
    const float value = std::nanf("");
    std::memcpy(nan.data() + 192 + 8 + 16 + 16 + 4 + 4, &value, 4);
    const auto file = dir / "nan_position";
    std::ofstream(file, std::ios::binary)
      .write(nan.data(), static_cast<std::streamsize>(nan.size()));
    const std::string message = expectCleanFailure(file, "NaN position");
    EXPECT_NE(message.find("non-finite"), std::string::npos) << message;
  }
  // Valid file, but a non-cubic grid requested explicitly.
  {
    vtkNew<vtkNBodySnapshotReader> reader;
    ErrorCatcher errors(reader);
    reader->SetFileName(Snapshot("hdf5", 0).c_str());
    reader->SetLagrangianDimensions(32, 32, 33);
    reader->Update();
    EXPECT_EQ(reader->GetOutput()->GetNumberOfCells(), 0);
    EXPECT_NE(errors.Messages.find("32 x 32 x 33"), std::string::npos) << errors.Messages;
  }
}

namespace
{

// Each tet of a mesh as its 4 particle IDs (sorted), with its density's bits and parity.
std::map<std::array<vtkTypeUInt64, 4>, std::pair<float, int>> TetsByParticleID(
  vtkUnstructuredGrid* mesh, int& heldTwice)
{
  std::map<std::array<vtkTypeUInt64, 4>, std::pair<float, int>> tets;
  vtkDataArray* ids = mesh->GetPointData()->GetArray("ParticleID");
  auto* density = vtkFloatArray::SafeDownCast(mesh->GetCellData()->GetArray("Density"));
  auto* parity = vtkSignedCharArray::SafeDownCast(mesh->GetCellData()->GetArray("StreamParity"));
  vtkNew<vtkIdList> points;
  for (vtkIdType c = 0; c < mesh->GetNumberOfCells(); ++c)
  {
    mesh->GetCellPoints(c, points);
    std::array<vtkTypeUInt64, 4> key;
    for (int v = 0; v < 4; ++v)
    {
      key[v] = static_cast<vtkTypeUInt64>(ids->GetComponent(points->GetId(v), 0));
    }
    std::sort(key.begin(), key.end());
    heldTwice += tets.count(key) ? 1 : 0;
    tets[key] = { density->GetValue(c), parity->GetValue(c) };
  }
  return tets;
}

} // namespace

// Piece requests in one process (no MPI): each piece is cut from the whole snapshot; the
// union of the pieces is the serial mesh, pieces past the grid's 32 planes are empty, and
// the ghost flags mark exactly the points of planes the piece does not own.
TEST(NBodySnapshotReader, PiecesInOneProcessTileTheSerialMesh)
{
  int heldTwice = 0;
  vtkSmartPointer<vtkUnstructuredGrid> serial = ReadMesh(Snapshot("hdf5", 1));
  const auto expected = TetsByParticleID(serial, heldTwice);
  ASSERT_EQ(heldTwice, 0);
  ASSERT_EQ(serial->GetPointData()->GetArray(vtkDataSetAttributes::GhostArrayName()), nullptr)
    << "one piece is the serial mesh, without a ghost array";
  for (int pieces : { 2, 3, 5, 40 })
  {
    vtkNew<vtkNBodySnapshotReader> reader;
    reader->SetFileName(Snapshot("hdf5", 1).c_str());
    std::map<std::array<vtkTypeUInt64, 4>, std::pair<float, int>> found;
    vtkIdType particles = 0;
    for (int piece = 0; piece < pieces; ++piece)
    {
      reader->UpdatePiece(piece, pieces, 0);
      vtkUnstructuredGrid* mesh = reader->GetOutput();
      auto* block = vtkDataArray::SafeDownCast(
        mesh->GetFieldData()->GetAbstractArray("LagrangianBlock"));
      ASSERT_NE(block, nullptr);
      const int i0 = piece * 32 / pieces, i1 = (piece + 1) * 32 / pieces;
      EXPECT_EQ(block->GetComponent(0, 0), i0);
      EXPECT_EQ(block->GetComponent(1, 0), i1);
      EXPECT_EQ(block->GetComponent(3, 0), 32);
      EXPECT_EQ(Field(mesh, "NumberOfLagrangianPoints"), 32768.0) << "the global count";
      EXPECT_EQ(mesh->GetNumberOfCells(), 6 * 1024 * (i1 - i0));
      EXPECT_EQ(reader->GetParticlesOutput()->GetNumberOfPoints(), 1024 * (i1 - i0));
      particles += reader->GetParticlesOutput()->GetNumberOfPoints();
      vtkDataArray* ghosts =
        mesh->GetPointData()->GetArray(vtkDataSetAttributes::GhostArrayName());
      ASSERT_NE(ghosts, nullptr);
      vtkDataArray* ids = mesh->GetPointData()->GetArray("ParticleID");
      for (vtkIdType p = 0; p < mesh->GetNumberOfPoints(); ++p)
      {
        const int plane = static_cast<int>((ids->GetComponent(p, 0) - 1) / 1024);
        const bool owned = plane >= i0 && plane < i1;
        ASSERT_EQ(ghosts->GetComponent(p, 0), owned ? 0 : vtkDataSetAttributes::DUPLICATEPOINT)
          << pieces << " pieces, piece " << piece << ", point " << p;
      }
      const auto tets = TetsByParticleID(mesh, heldTwice);
      for (const auto& tet : tets)
      {
        heldTwice += found.count(tet.first) ? 1 : 0;
        found.insert(tet);
      }
    }
    EXPECT_EQ(heldTwice, 0) << pieces << " pieces";
    EXPECT_EQ(particles, 32768) << pieces << " pieces";
    ASSERT_EQ(found.size(), expected.size()) << pieces << " pieces";
    EXPECT_TRUE(found == expected) << pieces << " pieces: tets, densities or parities differ";
  }
}
