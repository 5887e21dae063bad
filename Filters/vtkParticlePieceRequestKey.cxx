#include "vtkParticlePieceRequestKey.h"

#include "vtkAlgorithm.h"
#include "vtkDataObject.h"
#include "vtkExecutive.h"
#include "vtkInformation.h"
#include "vtkInformationExecutivePortKey.h"
#include "vtkStreamingDemandDrivenPipeline.h"

vtkParticlePieceRequestKey::vtkParticlePieceRequestKey(
  const char* name, const char* location, vtkInformationIntegerKey* dataKey)
  : vtkInformationIntegerRequestKey(name, location)
{
  this->DataKey = dataKey;
}

vtkAlgorithm* vtkParticlePieceRequestKey::ProducerOf(vtkInformation* info)
{
  vtkExecutive* executive = info ? vtkExecutive::PRODUCER()->GetExecutive(info) : nullptr;
  return executive ? executive->GetAlgorithm() : nullptr;
}

bool vtkParticlePieceRequestKey::PassesThrough(vtkAlgorithm* algorithm)
{
  // By name: DarkSheet's Filters module does not link ParaView's VTKExtensions.
  return algorithm && algorithm->IsA("vtkPVPostFilter");
}

bool vtkParticlePieceRequestKey::AsksNothing(vtkAlgorithm* algorithm)
{
  // The selection pipeline ParaView's displays keep on the port (vtkSISourceProxy's
  // SetupSelectionProxy) updates with every render, selection or not: it must not turn a
  // Phase Space Volume display's particle piece into tets.
  return algorithm && algorithm->IsA("vtkPVExtractSelection");
}

bool vtkParticlePieceRequestKey::NeedToExecute(vtkInformation* pipelineInfo, vtkInformation* dobjInfo)
{
  return pipelineInfo->Has(this) && pipelineInfo->Get(this) == 0 && dobjInfo &&
    dobjInfo->Has(this->DataKey) && dobjInfo->Get(this->DataKey) == 1;
}

void vtkParticlePieceRequestKey::StoreMetaData(
  vtkInformation*, vtkInformation* pipelineInfo, vtkInformation* dobjInfo)
{
  vtkAlgorithm* producer = ProducerOf(pipelineInfo);
  if (!producer || producer->GetNumberOfInputPorts() == 0)
  {
    return; // a source: its RequestData recorded what it made (or nothing)
  }
  vtkDataObject* input = PassesThrough(producer) && producer->GetNumberOfInputConnections(0) > 0
    ? producer->GetInputDataObject(0, 0)
    : nullptr;
  if (input && input->GetInformation()->Has(this->DataKey))
  {
    dobjInfo->CopyEntry(input->GetInformation(), this->DataKey);
  }
  else
  {
    dobjInfo->Remove(this->DataKey);
  }
}

void vtkParticlePieceRequestKey::CopyDefaultInformation(
  vtkInformation* request, vtkInformation* fromInfo, vtkInformation* toInfo)
{
  if (request->Has(vtkStreamingDemandDrivenPipeline::REQUEST_UPDATE_EXTENT()))
  {
    // fromInfo is a filter's output, toInfo its input. (A DarkSheet consumer's
    // RequestUpdateExtent, which runs after this, sets 1 on its input.)
    if (PassesThrough(ProducerOf(fromInfo)))
    {
      toInfo->CopyEntry(fromInfo, this);
    }
    else if (!AsksNothing(ProducerOf(fromInfo)))
    {
      toInfo->Set(this, 0);
    }
  }
  else if (request->Has(vtkDemandDrivenPipeline::REQUEST_INFORMATION()) && !toInfo->Has(this))
  {
    // fromInfo is a filter's input, toInfo its output: the key must be there so that the
    // filter's next request passes through CopyDefaultInformation above.
    toInfo->Set(this, PassesThrough(ProducerOf(toInfo)) ? fromInfo->Get(this) : 0);
  }
}
