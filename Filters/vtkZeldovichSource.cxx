#include "vtkZeldovichSource.h"

#include "vtkExecutive.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkObjectFactory.h"
#include "vtkPhaseSpaceMeshBuilder.h"
#include "vtkPolyData.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkUnstructuredGrid.h"

#include "Core/Common/Error.h"
#include "Core/ICs/ZeldovichGenerator.h"

#include <algorithm>
#include <sstream>

vtkStandardNewMacro(vtkZeldovichSource);

vtkZeldovichSource::vtkZeldovichSource()
{
  this->SetNumberOfInputPorts(0);
  this->SetNumberOfOutputPorts(2);
}

int vtkZeldovichSource::FillOutputPortInformation(int port, vtkInformation* info)
{
  if (port == 1)
  {
    info->Set(vtkDataObject::DATA_TYPE_NAME(), "vtkPolyData");
    return 1;
  }
  return this->Superclass::FillOutputPortInformation(port, info);
}

vtkPolyData* vtkZeldovichSource::GetParticlesOutput()
{
  return vtkPolyData::SafeDownCast(this->GetOutputDataObject(1));
}

int vtkZeldovichSource::RequestInformation(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  for (int port = 0; port < outputVector->GetNumberOfInformationObjects(); ++port)
  {
    outputVector->GetInformationObject(port)->Set(vtkAlgorithm::CAN_HANDLE_PIECE_REQUEST(), 1);
  }
  vtkPhaseSpaceMeshBuilder::AnnounceRequest(outputVector->GetInformationObject(0));
  return 1;
}

int vtkZeldovichSource::RequestData(
  vtkInformation* request, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkUnstructuredGrid* mesh = vtkUnstructuredGrid::GetData(outputVector, 0);
  vtkPolyData* particlesOut = vtkPolyData::GetData(outputVector, 1);
  const int port = request->Has(vtkExecutive::FROM_OUTPUT_PORT())
    ? request->Get(vtkExecutive::FROM_OUTPUT_PORT())
    : 0;
  vtkInformation* outInfo = outputVector->GetInformationObject(std::max(port, 0));
  const int pieces =
    std::max(1, outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES()));
  const int piece = std::min(
    std::max(0, outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_PIECE_NUMBER())), pieces - 1);
  try
  {
    darksheet::ParticleSet particles;
    if (this->Mode == Pancake)
    {
      darksheet::PancakeParameters p;
      p.GridSize = this->GridSize;
      p.BoxSize = this->BoxSize;
      p.Amplitude = this->PancakeAmplitude;
      particles = darksheet::GeneratePancake(p);
    }
    else
    {
      darksheet::ZeldovichParameters p;
      p.GridSize = this->GridSize;
      p.BoxSize = this->BoxSize;
      p.Seed = static_cast<std::uint64_t>(static_cast<std::uint32_t>(this->Seed));
      p.ScaleFactor = 1.0 / (1.0 + this->Redshift);
      p.Sigma8 = this->Sigma8;
      p.SpectralIndex = this->SpectralIndex;
      p.OmegaMatter = this->OmegaMatter;
      p.OmegaBaryon = this->OmegaBaryon;
      p.HubbleParam = this->HubbleParam;
      particles = darksheet::GenerateZeldovich(p);
    }
    this->UpdateProgress(0.4);
    const auto kind =
      vtkPhaseSpaceMeshBuilder::KindToBuild(this->BuildMesh, outputVector->GetInformationObject(0));
    vtkPhaseSpaceMeshBuilder::Build(particles, { 0, 0, 0 }, "Zel'dovich source", mesh,
      particlesOut, [this](double f) { this->UpdateProgress(0.4 + 0.6 * f); }, piece, pieces,
      kind);
    vtkPhaseSpaceMeshBuilder::RecordKind(this->BuildMesh, kind, mesh);
  }
  catch (const darksheet::Error& e)
  {
    mesh->Initialize();
    mesh->GetInformation()->Remove(vtkPhaseSpaceMeshBuilder::AUTOMATIC_MESH_KIND());
    particlesOut->Initialize();
    vtkErrorMacro(<< e.what());
    return 0;
  }
  return 1;
}

void vtkZeldovichSource::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Mode: " << (this->Mode == Pancake ? "Pancake" : "CosmicWeb") << "\n";
  os << indent << "GridSize: " << this->GridSize << "\n";
  os << indent << "BoxSize: " << this->BoxSize << "\n";
  os << indent << "Seed: " << this->Seed << "\n";
  os << indent << "Redshift: " << this->Redshift << "\n";
  os << indent << "Sigma8: " << this->Sigma8 << " SpectralIndex: " << this->SpectralIndex
     << " OmegaMatter: " << this->OmegaMatter << " OmegaBaryon: " << this->OmegaBaryon
     << " HubbleParam: " << this->HubbleParam << "\n";
  os << indent << "PancakeAmplitude: " << this->PancakeAmplitude << "\n";
  os << indent << "BuildMesh: " << this->BuildMesh << "\n";
}
