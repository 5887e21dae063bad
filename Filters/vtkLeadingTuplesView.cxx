#include "vtkLeadingTuplesView.h"

#include "vtkDataArray.h"
#include "vtkObjectFactory.h"

#include <map>
#include <mutex>

vtkStandardNewMacro(vtkLeadingTuplesView);

namespace
{

// The owners of the memory that views point into, by that memory's address. On the heap and
// never destroyed: a view may be released after static destruction.
struct HeldOwners
{
  std::mutex Mutex;
  std::multimap<void*, vtkSmartPointer<vtkDataArray>> ByMemory;
};

HeldOwners& TheHeldOwners()
{
  static auto* owners = new HeldOwners;
  return *owners;
}

// The views' free function: the view no longer uses `memory`, its owner may go.
void ReleaseOwner(void* memory)
{
  HeldOwners& owners = TheHeldOwners();
  std::lock_guard<std::mutex> lock(owners.Mutex);
  const auto owner = owners.ByMemory.find(memory);
  if (owner != owners.ByMemory.end())
  {
    owners.ByMemory.erase(owner);
  }
}

} // namespace

vtkSmartPointer<vtkDataArray> vtkLeadingTuplesView::Of(vtkDataArray* owner, vtkIdType tuples)
{
  auto view = vtkSmartPointer<vtkDataArray>::Take(owner->NewInstance());
  view->SetName(owner->GetName());
  view->SetNumberOfComponents(owner->GetNumberOfComponents());
  const vtkIdType values = tuples * owner->GetNumberOfComponents();
  if (!owner->HasStandardMemoryLayout() || values == 0)
  {
    view->SetNumberOfTuples(tuples);
    for (vtkIdType t = 0; t < tuples; ++t)
    {
      view->SetTuple(t, t, owner);
    }
    return view;
  }
  void* memory = owner->GetVoidPointer(0);
  {
    HeldOwners& owners = TheHeldOwners();
    std::lock_guard<std::mutex> lock(owners.Mutex);
    owners.ByMemory.emplace(memory, owner);
  }
  view->SetVoidArray(memory, values, /*save=*/0, vtkAbstractArray::VTK_DATA_ARRAY_USER_DEFINED);
  view->SetArrayFreeFunction(ReleaseOwner);
  return view;
}

std::size_t vtkLeadingTuplesView::NumberOfHeldOwners()
{
  HeldOwners& owners = TheHeldOwners();
  std::lock_guard<std::mutex> lock(owners.Mutex);
  return owners.ByMemory.size();
}

void vtkLeadingTuplesView::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
}
