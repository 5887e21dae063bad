#include "vtkNBodySnapshotReader.h"

#include "vtkExecutive.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkLagrangianBlockExchange.h"
#include "vtkLogger.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"
#include "vtkPhaseSpaceMeshBuilder.h"
#include "vtkPolyData.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkUnstructuredGrid.h"

#include "Core/Common/Error.h"
#include "Core/IO/SnapshotIO.h"
#include "Core/Mesh/LagrangianBlock.h"
#include "Core/Mesh/LagrangianGrid.h"

#include <algorithm>
#include <limits>
#include <utility>

vtkStandardNewMacro(vtkNBodySnapshotReader);
vtkCxxSetObjectMacro(vtkNBodySnapshotReader, Controller, vtkMultiProcessController);

vtkNBodySnapshotReader::vtkNBodySnapshotReader()
{
  this->SetNumberOfInputPorts(0);
  this->SetNumberOfOutputPorts(2);
  this->SetController(vtkMultiProcessController::GetGlobalController());
}

vtkNBodySnapshotReader::~vtkNBodySnapshotReader()
{
  this->SetController(nullptr);
}

int vtkNBodySnapshotReader::FillOutputPortInformation(int port, vtkInformation* info)
{
  if (port == 1)
  {
    info->Set(vtkDataObject::DATA_TYPE_NAME(), "vtkPolyData");
    return 1;
  }
  return this->Superclass::FillOutputPortInformation(port, info);
}

vtkPolyData* vtkNBodySnapshotReader::GetParticlesOutput()
{
  return vtkPolyData::SafeDownCast(this->GetOutputDataObject(1));
}

int vtkNBodySnapshotReader::CanReadFile(const char* fileName)
{
  if (!fileName)
  {
    return 0;
  }
  try
  {
    return darksheet::DetectSnapshotFormat(fileName) != darksheet::SnapshotFormat::Unknown;
  }
  catch (const darksheet::Error&)
  {
    return 0;
  }
}

void vtkNBodySnapshotReader::SetFileName(const char* fileName)
{
  if (this->FileNames.size() == 1 && fileName && this->FileNames[0] == fileName)
  {
    return;
  }
  this->FileNames.clear();
  if (fileName && *fileName)
  {
    this->FileNames.emplace_back(fileName);
  }
  this->FileNamesTime.Modified();
  this->Modified();
}

const char* vtkNBodySnapshotReader::GetFileName() const
{
  return this->FileNames.empty() ? nullptr : this->FileNames[0].c_str();
}

void vtkNBodySnapshotReader::AddFileName(const char* fileName)
{
  if (fileName && *fileName)
  {
    this->FileNames.emplace_back(fileName);
    this->FileNamesTime.Modified();
    this->Modified();
  }
}

void vtkNBodySnapshotReader::RemoveAllFileNames()
{
  if (!this->FileNames.empty())
  {
    this->FileNames.clear();
    this->FileNamesTime.Modified();
    this->Modified();
  }
}

// Reads each file's header once per change of the file list and orders the files by
// scale factor, which is the time ParaView shows.
void vtkNBodySnapshotReader::UpdateScaleFactors()
{
  if (this->ScaleFactorsTime >= this->FileNamesTime.GetMTime() &&
    this->ScaleFactors.size() == this->FileNames.size())
  {
    return;
  }
  darksheet::ReadOptions options;
  options.ParticleType = this->ParticleType;
  std::vector<std::pair<double, std::string>> files;
  for (const std::string& name : this->FileNames)
  {
    files.emplace_back(darksheet::ReadSnapshotHeader(name, options).ScaleFactor, name);
  }
  std::stable_sort(
    files.begin(), files.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  this->ScaleFactors.clear();
  this->FileNames.clear();
  for (const auto& f : files)
  {
    this->ScaleFactors.push_back(f.first);
    this->FileNames.push_back(f.second);
  }
  this->ScaleFactorsTime = this->FileNamesTime.GetMTime();
}

std::size_t vtkNBodySnapshotReader::FileIndexForTime(double time) const
{
  // The last snapshot at or before the requested time (the first one before all).
  std::size_t index = 0;
  for (std::size_t i = 0; i < this->ScaleFactors.size(); ++i)
  {
    if (this->ScaleFactors[i] <= time * (1.0 + 1e-12))
    {
      index = i;
    }
  }
  return index;
}

int vtkNBodySnapshotReader::RequestInformation(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  if (this->FileNames.empty())
  {
    vtkErrorMacro("No snapshot file name set.");
    return 0;
  }
  try
  {
    this->UpdateScaleFactors();
  }
  catch (const darksheet::Error& e)
  {
    vtkErrorMacro(<< e.what());
    return 0;
  }
  const double range[2] = { this->ScaleFactors.front(), this->ScaleFactors.back() };
  for (int port = 0; port < outputVector->GetNumberOfInformationObjects(); ++port)
  {
    vtkInformation* info = outputVector->GetInformationObject(port);
    info->Set(vtkStreamingDemandDrivenPipeline::TIME_STEPS(), this->ScaleFactors.data(),
      static_cast<int>(this->ScaleFactors.size()));
    info->Set(vtkStreamingDemandDrivenPipeline::TIME_RANGE(), range, 2);
    info->Set(vtkAlgorithm::CAN_HANDLE_PIECE_REQUEST(), 1);
  }
  vtkPhaseSpaceMeshBuilder::AnnounceRequest(outputVector->GetInformationObject(0));
  return 1;
}

std::array<int, 3> vtkNBodySnapshotReader::Dimensions() const
{
  return { this->LagrangianDimensions[0], this->LagrangianDimensions[1],
    this->LagrangianDimensions[2] };
}

darksheet::ParticleSet vtkNBodySnapshotReader::ReadDistributedPiece(const std::string& fileName,
  const darksheet::ReadOptions& options, darksheet::LagrangianGrid& grid,
  darksheet::LagrangianBlock& block)
{
  const int piece = this->Controller->GetLocalProcessId();
  const int pieces = this->Controller->GetNumberOfProcesses();
  // Every collective below is reached by every process: a failure anywhere is raised on
  // all of them by RunAgreed, at the same step.
  vtkMultiProcessController* controller = this->Controller;
  darksheet::ParticleSet read;
  std::uint64_t total = 0, begin = 0, end = 0;
  vtkLagrangianBlockExchange::RunAgreed(controller, fileName,
    [&]
    {
      total = darksheet::ReadSnapshotParticleCount(fileName, options);
      begin = total * piece / pieces;
      end = total * (piece + 1) / pieces;
      read = darksheet::ReadSnapshotRange(fileName, options, begin, end - begin);
      darksheet::CheckFinitePositions(read, fileName);
    });
  const std::uint64_t smallest = vtkLagrangianBlockExchange::Minimum(controller,
    read.IDs.empty() ? std::numeric_limits<std::uint64_t>::max()
                     : *std::min_element(read.IDs.begin(), read.IDs.end()));
  vtkLagrangianBlockExchange::RunAgreed(controller, fileName,
    [&]
    {
      grid = darksheet::ChooseLagrangianGrid(total, smallest, this->Dimensions(), fileName);
      block = darksheet::SlabOfPiece(grid, piece, pieces);
    });
  darksheet::ParticleSet mine = vtkLagrangianBlockExchange::Exchange(controller, read, grid, fileName);
  vtkLog(TRACE,
    << fileName << ": piece " << piece << " of " << pieces << " read particles [" << begin << ", "
    << end << ") of " << total << " and holds " << mine.Size() << " for Lagrangian planes "
    << block.CellBegin[0] << " .. " << block.CellEnd[0] - 1
    << (block.HasGhostPlane ? " and its ghost plane" : ""));
  return mine;
}

int vtkNBodySnapshotReader::RequestData(
  vtkInformation* request, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkUnstructuredGrid* mesh = vtkUnstructuredGrid::GetData(outputVector, 0);
  vtkPolyData* particlesOut = vtkPolyData::GetData(outputVector, 1);
  if (this->ScaleFactors.size() != this->FileNames.size() || this->FileNames.empty())
  {
    vtkErrorMacro("No snapshot file name set.");
    return 0;
  }
  // The port whose update asked for this execution says the time and the piece.
  const int port = request->Has(vtkExecutive::FROM_OUTPUT_PORT())
    ? request->Get(vtkExecutive::FROM_OUTPUT_PORT())
    : 0;
  vtkInformation* outInfo = outputVector->GetInformationObject(std::max(port, 0));
  std::size_t fileIndex = 0;
  if (outInfo->Has(vtkStreamingDemandDrivenPipeline::UPDATE_TIME_STEP()))
  {
    fileIndex =
      this->FileIndexForTime(outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_TIME_STEP()));
  }
  const int pieces =
    std::max(1, outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES()));
  const int piece = std::min(
    std::max(0, outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_PIECE_NUMBER())), pieces - 1);
  const bool distributed = pieces > 1 && this->Controller &&
    this->Controller->GetNumberOfProcesses() == pieces &&
    this->Controller->GetLocalProcessId() == piece;
  this->CurrentFileName = this->FileNames[fileIndex];
  const std::string& fileName = this->CurrentFileName;
  try
  {
    darksheet::ReadOptions options;
    options.ParticleType = this->ParticleType;
    options.Progress = [this](double f) { this->UpdateProgress(0.5 * f); };
    const auto progress = [this](double f) { this->UpdateProgress(0.5 + 0.5 * f); };
    const auto kind =
      vtkPhaseSpaceMeshBuilder::KindToBuild(this->BuildMesh, outputVector->GetInformationObject(0));
    darksheet::ParticleSet particles;
    if (distributed)
    {
      darksheet::LagrangianGrid grid;
      darksheet::LagrangianBlock block;
      particles = this->ReadDistributedPiece(fileName, options, grid, block);
      vtkLagrangianBlockExchange::RunAgreed(this->Controller, fileName,
        [&]
        {
          vtkPhaseSpaceMeshBuilder::BuildBlock(
            particles, grid, block, fileName, mesh, particlesOut, progress, kind);
        });
    }
    else
    {
      // This process has (or is) every piece: read all, build the piece's block.
      particles = darksheet::ReadSnapshot(fileName, options);
      vtkPhaseSpaceMeshBuilder::Build(
        particles, this->Dimensions(), fileName, mesh, particlesOut, progress, piece, pieces, kind);
    }
    for (vtkDataObject* out :
      { static_cast<vtkDataObject*>(mesh), static_cast<vtkDataObject*>(particlesOut) })
    {
      out->GetInformation()->Set(vtkDataObject::DATA_TIME_STEP(), particles.ScaleFactor);
    }
    vtkPhaseSpaceMeshBuilder::RecordKind(this->BuildMesh, kind, mesh);
    vtkLog(TRACE, << fileName << ": output 0 is "
                  << (kind == vtkPhaseSpaceMeshBuilder::ParticlePiece ? "the particle piece"
                                                                      : "the tets"));
  }
  catch (const darksheet::Error& e)
  {
    mesh->Initialize();
    mesh->GetInformation()->Remove(vtkPhaseSpaceMeshBuilder::AUTOMATIC_MESH_KIND());
    particlesOut->Initialize();
    vtkErrorMacro(<< e.what());
    return 0;
  }
  catch (const std::bad_alloc&)
  {
    mesh->Initialize();
    mesh->GetInformation()->Remove(vtkPhaseSpaceMeshBuilder::AUTOMATIC_MESH_KIND());
    particlesOut->Initialize();
    vtkErrorMacro(<< fileName << ": out of memory while reading and meshing");
    return 0;
  }
  return 1;
}

void vtkNBodySnapshotReader::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  for (const std::string& name : this->FileNames)
  {
    os << indent << "FileName: " << name << "\n";
  }
  os << indent << "ParticleType: " << this->ParticleType << "\n";
  os << indent << "LagrangianDimensions: " << this->LagrangianDimensions[0] << " "
     << this->LagrangianDimensions[1] << " " << this->LagrangianDimensions[2] << "\n";
  os << indent << "BuildMesh: " << this->BuildMesh << "\n";
  os << indent << "Controller: " << this->Controller << "\n";
}
