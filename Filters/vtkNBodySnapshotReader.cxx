#include "vtkNBodySnapshotReader.h"

#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkObjectFactory.h"
#include "vtkPhaseSpaceMeshBuilder.h"
#include "vtkPolyData.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkUnstructuredGrid.h"

#include "Error.h"
#include "SnapshotIO.h"

vtkStandardNewMacro(vtkNBodySnapshotReader);

vtkNBodySnapshotReader::vtkNBodySnapshotReader()
{
  this->SetNumberOfInputPorts(0);
  this->SetNumberOfOutputPorts(2);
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

int vtkNBodySnapshotReader::RequestInformation(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  if (this->FileName.empty())
  {
    vtkErrorMacro("No snapshot file name set.");
    return 0;
  }
  // The scale factor is the snapshot's time, so a file series becomes a time series.
  // Reading the header alone is cheap; a full read would be wasted here.
  try
  {
    darksheet::ReadOptions options;
    options.ParticleType = this->ParticleType;
    this->ScaleFactorOfFile = darksheet::ReadSnapshotHeader(this->FileName, options).ScaleFactor;
  }
  catch (const darksheet::Error& e)
  {
    vtkErrorMacro(<< e.what());
    return 0;
  }
  for (int port = 0; port < 2; ++port)
  {
    vtkInformation* info = outputVector->GetInformationObject(port);
    double time = this->ScaleFactorOfFile;
    info->Set(vtkStreamingDemandDrivenPipeline::TIME_STEPS(), &time, 1);
    double range[2] = { time, time };
    info->Set(vtkStreamingDemandDrivenPipeline::TIME_RANGE(), range, 2);
  }
  return 1;
}

int vtkNBodySnapshotReader::RequestData(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkUnstructuredGrid* mesh = vtkUnstructuredGrid::GetData(outputVector, 0);
  vtkPolyData* particlesOut = vtkPolyData::GetData(outputVector, 1);
  try
  {
    darksheet::ReadOptions options;
    options.ParticleType = this->ParticleType;
    options.Progress = [this](double f) { this->UpdateProgress(0.5 * f); };
    darksheet::ParticleSet particles = darksheet::ReadSnapshot(this->FileName, options);
    const std::array<int, 3> dims{ this->LagrangianDimensions[0], this->LagrangianDimensions[1],
      this->LagrangianDimensions[2] };
    vtkPhaseSpaceMeshBuilder::Build(particles, dims, this->FileName,
      this->BuildMesh ? mesh : nullptr, particlesOut,
      [this](double f) { this->UpdateProgress(0.5 + 0.5 * f); });
    for (vtkDataObject* out : { static_cast<vtkDataObject*>(mesh), static_cast<vtkDataObject*>(particlesOut) })
    {
      out->GetInformation()->Set(vtkDataObject::DATA_TIME_STEP(), particles.ScaleFactor);
    }
  }
  catch (const darksheet::Error& e)
  {
    mesh->Initialize();
    particlesOut->Initialize();
    vtkErrorMacro(<< e.what());
    return 0;
  }
  catch (const std::bad_alloc&)
  {
    mesh->Initialize();
    particlesOut->Initialize();
    vtkErrorMacro(<< this->FileName << ": out of memory while reading and meshing");
    return 0;
  }
  return 1;
}

void vtkNBodySnapshotReader::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "FileName: " << this->FileName << "\n";
  os << indent << "ParticleType: " << this->ParticleType << "\n";
  os << indent << "LagrangianDimensions: " << this->LagrangianDimensions[0] << " "
     << this->LagrangianDimensions[1] << " " << this->LagrangianDimensions[2] << "\n";
  os << indent << "BuildMesh: " << this->BuildMesh << "\n";
}
