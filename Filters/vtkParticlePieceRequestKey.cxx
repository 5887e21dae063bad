#include "vtkParticlePieceRequestKey.h"

#include "vtkAlgorithm.h"
#include "vtkCollection.h"
#include "vtkDataObject.h"
#include "vtkExecutive.h"
#include "vtkInformation.h"
#include "vtkInformationExecutivePortKey.h"
#include "vtkInformationObjectBaseKey.h"
#include "vtkNew.h"
#include "vtkSmartPointer.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkWeakReference.h"

namespace
{
/// On a port's pipeline information: weak references (vtkWeakReference in a vtkCollection,
/// both VTK's own classes: the values outlive the plugin at exit) to the algorithms whose
/// update requests have passed through this key from that port. Not vtkExecutive::CONSUMERS:
/// its entries dangle once a consumer is deleted without being disconnected (ParaView's
/// Delete), and a dangling one cannot be recognised.
vtkInformationObjectBaseKey* REQUESTERS()
{
  // VTK's key classes register themselves with vtkCommonInformationKeyManager.
  static auto* key =
    new vtkInformationObjectBaseKey("PARTICLE_PIECE_REQUESTERS", "vtkParticlePieceRequestKey");
  return key;
}

void AddRequester(vtkInformation* portInfo, vtkAlgorithm* requester)
{
  auto* list = vtkCollection::SafeDownCast(portInfo->Get(REQUESTERS()));
  if (!list)
  {
    vtkNew<vtkCollection> created;
    portInfo->Set(REQUESTERS(), created);
    list = created;
  }
  for (int i = list->GetNumberOfItems() - 1; i >= 0; --i)
  {
    vtkObject* known = static_cast<vtkWeakReference*>(list->GetItemAsObject(i))->Get();
    if (known == requester)
    {
      return;
    }
    if (!known)
    {
      list->RemoveItem(i); // deleted since
    }
  }
  vtkNew<vtkWeakReference> reference;
  reference->Set(requester);
  list->AddItem(reference);
}

/// Whether `algorithm` (alive) still reads the port whose pipeline information is `portInfo`.
bool StillConsumes(vtkAlgorithm* algorithm, vtkInformation* portInfo)
{
  vtkExecutive* executive = algorithm->GetExecutive();
  for (int port = 0; port < algorithm->GetNumberOfInputPorts(); ++port)
  {
    for (int c = 0; c < algorithm->GetNumberOfInputConnections(port); ++c)
    {
      if (executive->GetInputInformation(port, c) == portInfo)
      {
        return true;
      }
    }
  }
  return false;
}
}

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

// By class name: DarkSheet's Filters module links neither ParaView's VTKExtensions nor its
// RemotingViews.
bool vtkParticlePieceRequestKey::PassesThrough(vtkAlgorithm* algorithm)
{
  return algorithm && algorithm->IsA("vtkPVPostFilter");
}

bool vtkParticlePieceRequestKey::WantsNothing(vtkAlgorithm* algorithm)
{
  // The selection extraction (vtkSISourceProxy::SetupSelectionProxy) updates with every
  // render of a display, selection or not.
  return algorithm && algorithm->IsA("vtkPVExtractSelection");
}

bool vtkParticlePieceRequestKey::ConsumersWantCells(vtkInformation* outInfo, int depth)
{
  auto* list = outInfo ? vtkCollection::SafeDownCast(outInfo->Get(REQUESTERS())) : nullptr;
  if (!list || depth > 16)
  {
    return false;
  }
  for (int i = 0; i < list->GetNumberOfItems(); ++i)
  {
    auto* consumer = vtkAlgorithm::SafeDownCast(
      static_cast<vtkWeakReference*>(list->GetItemAsObject(i))->Get());
    if (!consumer || !StillConsumes(consumer, outInfo))
    {
      continue;
    }
    if (!PassesThrough(consumer))
    {
      return true;
    }
    for (int o = 0; o < consumer->GetNumberOfOutputPorts(); ++o)
    {
      if (this->ConsumersWantCells(consumer->GetExecutive()->GetOutputInformation(o), depth + 1))
      {
        return true;
      }
    }
  }
  return false;
}

bool vtkParticlePieceRequestKey::NeedToExecute(vtkInformation* pipelineInfo, vtkInformation* dobjInfo)
{
  if (!dobjInfo || !dobjInfo->Has(this->DataKey))
  {
    return false;
  }
  const int wanted = this->ConsumersWantCells(pipelineInfo) ? 0 : 1;
  return dobjInfo->Get(this->DataKey) != wanted;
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
  if (request->Has(vtkDemandDrivenPipeline::REQUEST_INFORMATION()) && !toInfo->Has(this))
  {
    // fromInfo is a filter's input, toInfo its output: the key must be on every port so
    // that the executive asks NeedToExecute there and requests pass through below.
    toInfo->CopyEntry(fromInfo, this);
  }
  else if (request->Has(vtkStreamingDemandDrivenPipeline::REQUEST_UPDATE_EXTENT()))
  {
    // fromInfo is a filter's output, toInfo its input: the filter is one of toInfo's
    // consumers. Displays have no outputs and never come here; DarkSheet's consumers say
    // on their input port that a particle piece suffices.
    vtkAlgorithm* consumer = ProducerOf(fromInfo);
    vtkInformation* portInfo = nullptr;
    for (int port = 0; consumer && !portInfo && port < consumer->GetNumberOfInputPorts(); ++port)
    {
      for (int c = 0; c < consumer->GetNumberOfInputConnections(port); ++c)
      {
        if (consumer->GetExecutive()->GetInputInformation(port, c) == toInfo)
        {
          portInfo = consumer->GetInputPortInformation(port);
          break;
        }
      }
    }
    const bool suffices = portInfo && portInfo->Has(this) && portInfo->Get(this) == 1;
    if (consumer && !suffices && !WantsNothing(consumer))
    {
      AddRequester(toInfo, consumer);
    }
    if (!toInfo->Has(this))
    {
      toInfo->CopyEntry(fromInfo, this);
    }
  }
}
