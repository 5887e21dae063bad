// BuildMesh Automatic in a plain VTK pipeline: the reader (and the Zel'dovich source) make
// the Lagrangian particle piece until a consumer asks for cells, then execute again with
// the tets; a consumer that says a particle piece suffices takes whatever is there without
// making the source execute; BuildMesh On (the C++ default) and Off ignore the requests.
#include "vtkCallbackCommand.h"
#include "vtkCommand.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkNBodySnapshotReader.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPhaseSpaceMeshBuilder.h"
#include "vtkUnstructuredGrid.h"
#include "vtkUnstructuredGridAlgorithm.h"
#include "vtkZeldovichSource.h"

#include <gtest/gtest.h>

#include <string>

namespace
{

const std::string Snapshot = DARKSHEET_TEST_DATA_DIR "/gadget4-n32/hdf5/snapshot_003.hdf5";
constexpr vtkIdType Particles = 32 * 32 * 32;

/// A filter that knows nothing of DarkSheet (as Threshold): its output is its input.
class GenericConsumer : public vtkUnstructuredGridAlgorithm
{
public:
  static GenericConsumer* New();
  vtkTypeMacro(GenericConsumer, vtkUnstructuredGridAlgorithm);

protected:
  int RequestData(vtkInformation*, vtkInformationVector** in, vtkInformationVector* out) override
  {
    vtkUnstructuredGrid::GetData(out)->ShallowCopy(vtkUnstructuredGrid::GetData(in[0]));
    return 1;
  }
};
vtkStandardNewMacro(GenericConsumer);

/// A consumer that takes a particle piece, as DarkSheet's Phase Space consumers do.
class ParticleConsumer : public GenericConsumer
{
public:
  static ParticleConsumer* New();
  vtkTypeMacro(ParticleConsumer, GenericConsumer);

protected:
  int FillInputPortInformation(int port, vtkInformation* info) override
  {
    this->Superclass::FillInputPortInformation(port, info);
    vtkPhaseSpaceMeshBuilder::AcceptParticlePiece(info);
    return 1;
  }
};
vtkStandardNewMacro(ParticleConsumer);

/// Counts an algorithm's executions.
struct Executions
{
  int Count = 0;
  vtkNew<vtkCallbackCommand> Callback;
  explicit Executions(vtkAlgorithm* algorithm)
  {
    this->Callback->SetClientData(&this->Count);
    this->Callback->SetCallback(
      [](vtkObject*, unsigned long, void* count, void*) { ++*static_cast<int*>(count); });
    algorithm->AddObserver(vtkCommand::EndEvent, this->Callback);
  }
};

int MadeKind(vtkDataObject* data)
{
  vtkInformation* info = data->GetInformation();
  return info->Has(vtkPhaseSpaceMeshBuilder::AUTOMATIC_MESH_KIND())
    ? info->Get(vtkPhaseSpaceMeshBuilder::AUTOMATIC_MESH_KIND())
    : -1;
}

} // namespace

TEST(AutomaticMesh, CxxDefaultIsTheTetsAndTheModeIsClamped)
{
  vtkNew<vtkNBodySnapshotReader> reader;
  EXPECT_EQ(reader->GetBuildMesh(), vtkPhaseSpaceMeshBuilder::BuildMeshOn);
  reader->SetFileName(Snapshot.c_str());
  reader->Update();
  EXPECT_EQ(reader->GetOutput()->GetNumberOfCells(), 6 * Particles);
  EXPECT_EQ(MadeKind(reader->GetOutput()), -1) << "On records nothing: requests never apply";
  reader->SetBuildMesh(7);
  EXPECT_EQ(reader->GetBuildMesh(), vtkPhaseSpaceMeshBuilder::BuildMeshAutomatic);
  vtkNew<vtkZeldovichSource> source;
  EXPECT_EQ(source->GetBuildMesh(), vtkPhaseSpaceMeshBuilder::BuildMeshOn);
}

TEST(AutomaticMesh, ReaderMakesTetsOnlyForACellConsumer)
{
  vtkNew<vtkNBodySnapshotReader> reader;
  reader->SetFileName(Snapshot.c_str());
  reader->SetBuildMesh(vtkPhaseSpaceMeshBuilder::BuildMeshAutomatic);
  Executions executions(reader);

  // Nobody asked for cells: the particle piece.
  reader->Update();
  EXPECT_EQ(reader->GetOutput()->GetNumberOfCells(), 0);
  EXPECT_EQ(reader->GetOutput()->GetNumberOfPoints(), Particles);
  EXPECT_EQ(MadeKind(reader->GetOutput()), vtkPhaseSpaceMeshBuilder::ParticlePiece);
  EXPECT_EQ(executions.Count, 1);

  vtkNew<ParticleConsumer> volume;
  volume->SetInputConnection(reader->GetOutputPort(0));
  volume->Update();
  EXPECT_EQ(volume->GetOutput()->GetNumberOfCells(), 0);
  EXPECT_EQ(executions.Count, 1) << "a particle consumer re-reads nothing";

  vtkNew<GenericConsumer> threshold;
  threshold->SetInputConnection(reader->GetOutputPort(0));
  threshold->Update();
  EXPECT_EQ(threshold->GetOutput()->GetNumberOfCells(), 6 * Particles);
  EXPECT_EQ(MadeKind(reader->GetOutput()), vtkPhaseSpaceMeshBuilder::TetrahedralMesh);
  EXPECT_EQ(executions.Count, 2) << "a cell consumer makes the reader execute once";

  // The particle consumer takes the tets: no alternation between the two.
  volume->Modified();
  volume->Update();
  threshold->Modified();
  threshold->Update();
  EXPECT_EQ(volume->GetOutput()->GetNumberOfCells(), 6 * Particles);
  EXPECT_EQ(executions.Count, 2);

  // Without the cell consumer the reader's next update (nothing else changed) is the
  // particle piece, which its consumer gets when it next executes. (VTK re-executes a
  // consumer when something upstream was modified, not when a source re-executed.)
  threshold->RemoveAllInputConnections(0);
  reader->Update();
  EXPECT_EQ(reader->GetOutput()->GetNumberOfCells(), 0);
  EXPECT_EQ(executions.Count, 3);
  volume->Modified();
  volume->Update();
  EXPECT_EQ(volume->GetOutput()->GetNumberOfCells(), 0);
  EXPECT_EQ(executions.Count, 3) << "and stays so";
}

TEST(AutomaticMesh, OffAndOnIgnoreTheRequests)
{
  for (int mode : { vtkPhaseSpaceMeshBuilder::BuildMeshOff, vtkPhaseSpaceMeshBuilder::BuildMeshOn })
  {
    vtkNew<vtkNBodySnapshotReader> reader;
    reader->SetFileName(Snapshot.c_str());
    reader->SetBuildMesh(mode);
    Executions executions(reader);
    vtkNew<ParticleConsumer> volume;
    volume->SetInputConnection(reader->GetOutputPort(0));
    vtkNew<GenericConsumer> threshold;
    threshold->SetInputConnection(reader->GetOutputPort(0));
    for (int round = 0; round < 2; ++round)
    {
      volume->Modified();
      volume->Update();
      threshold->Modified();
      threshold->Update();
    }
    const vtkIdType cells = mode == vtkPhaseSpaceMeshBuilder::BuildMeshOn ? 6 * Particles : 0;
    EXPECT_EQ(threshold->GetOutput()->GetNumberOfCells(), cells) << "BuildMesh " << mode;
    EXPECT_EQ(volume->GetOutput()->GetNumberOfCells(), cells) << "BuildMesh " << mode;
    EXPECT_EQ(executions.Count, 1) << "BuildMesh " << mode << ": read once";
  }
}

TEST(AutomaticMesh, ZeldovichSourceToo)
{
  vtkNew<vtkZeldovichSource> source;
  source->SetGridSize(8);
  source->SetBuildMesh(vtkPhaseSpaceMeshBuilder::BuildMeshAutomatic);
  source->Update();
  EXPECT_EQ(source->GetOutput()->GetNumberOfCells(), 0);
  vtkNew<GenericConsumer> threshold;
  threshold->SetInputConnection(source->GetOutputPort(0));
  threshold->Update();
  EXPECT_EQ(threshold->GetOutput()->GetNumberOfCells(), 6 * 8 * 8 * 8);
}
